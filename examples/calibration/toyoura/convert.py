#!/usr/bin/env python3
"""Write the Toyoura sand triaxial tests of ../shared/data in granlab's measured-curve format.

    python3 examples/calibration/toyoura/convert.py ../shared/data/toyoura_sand_drained_triaxial_grainlearning.csv

The source gives, per test, the cell pressure (MPa), eps_v (percent, contraction
positive), eps_z (axial strain, percent) and R = sigma1/sigma3. A drained triaxial test at
constant cell pressure has sigma_r = sigma3 and sigma_v = R sigma3, so the conversion is
exact; nothing is interpolated or smoothed. Writes toyoura_curves.csv and
toyoura_programme.csv beside this script: what a user does with a new data set before
`granlab calibrate` reads it.
"""
import csv
import os
import sys

E0 = 0.68  # the source's DEM scripts use e_0 = 0.68 for all three tests


def main(source):
    here = os.path.dirname(os.path.abspath(__file__))
    rows = []
    with open(source) as f:
        lines = [line for line in f if not line.startswith("#")]
    for r in csv.DictReader(lines):
        rows.append(r)
    tests = []
    for r in rows:
        tid = "TOY%g" % (1000 * float(r["sigma3_MPa"]))
        if tid not in tests:
            tests.append(tid)
    with open(os.path.join(here, "toyoura_curves.csv"), "w", newline="") as f:
        f.write("# source: ../shared/data/toyoura_sand_drained_triaxial_grainlearning.csv "
                "(GrainLearning, digitised; original laboratory not named), converted by convert.py\n")
        f.write("# conventions: compression positive; eps_v > 0 = contraction; sigma_r = cell pressure; "
                "sigma_v = R sigma_r\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["test_id", "eps_a_pct", "eps_v_pct", "sigma_r_kPa", "sigma_v_kPa"])
        for r in rows:
            s3 = 1000 * float(r["sigma3_MPa"])
            w.writerow(["TOY%g" % s3, r["eps_z_pct"], r["eps_v_pct"], "%g" % s3,
                        "%.6g" % (s3 * float(r["R_sigma1_over_sigma3"]))])
    with open(os.path.join(here, "toyoura_programme.csv"), "w", newline="") as f:
        f.write("# source: as toyoura_curves.csv; e0 = 0.68 for every test (the source's DEM set-up)\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["test_id", "sigma_r0_kPa", "e0"])
        for tid in tests:
            w.writerow([tid, tid[3:], E0])


if __name__ == "__main__":
    main(sys.argv[1])
