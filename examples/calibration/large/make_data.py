#!/usr/bin/env python3
"""Makes the measured curves of the large hidden-effect sets (control.json, hertz.json,
hertz_ramp.json, control_1000.json, hertz_soft_1000.json, hertz_soft_216.json, membrane_1000.json)
with granlab:

    python3 examples/calibration/large/make_data.py build/granlab [SET ...]

Each set is model.json with one change the calibration is not told of, on packing seeds
11-18 (the calibrations fit on others). A laboratory specimen stands for the ensemble of
packings, so each test's curve is the mean of the eight packings' curves, each packing's
records interpolated linearly at the file's strains, and its e0 the mean of their void
ratios at the start of shearing. Written in the format of the laboratory files (test_id,
eps_a_pct, eps_v_pct with contraction positive, sigma_r_kPa, sigma_v_kPa) with a
programme (test_id, sigma_r0_kPa, e0). The packings of a test run in parallel, one per
core, as a `granlab run` sweep.
    control   the declared model itself, sheared at friction 0.45 (the truth to recover);
              100, 200, 300 kPa, every 0.1 % of axial strain from 0.1 % (the file's first
              point past zero, where the shearing's start is still a transient)
    hertz     Hertz-Mindlin contacts (grains young 1.35e11 Pa, poisson 0.25, restitution
              0.8; platens and walls young 2e11 Pa) sheared at friction 0.5; 50, 100, 200,
              400 kPa, every 0.02 % up to 0.4 %, where the contacts' stiffness shows (the
              strain to mobilise them is about 1 / kappa, 1e-4 here), then every 0.1 %
    control_1000  the control on model_1000.json (1,000 spheres): the ctest case that fits
              the friction within 10 % ("a control ... on 1,000 spheres")
    hertz_soft_1000  soft Hertz-Mindlin grains (young 6e9 Pa: kappa 4e3 at 25 kPa to 170 at
              1600 kPa, where the curves depend on the stiffness) on model_1000.json; 25,
              100, 200, 1600 kPa, on the hertz set's strains (hertz_soft_1000.json)
    hertz_soft_216  the soft Hertz-Mindlin grains on model_soft_216.json (216 spheres,
              recorded every 2 steps); 25, 100, 200, 1600 kPa, every 0.01 % up to 0.2 %
              (what shows there is the platens' full-speed start at I = 5e-3, a stress
              wave crossing the specimen, not the grains' elastic rise: CALIBRATION.md,
              session 37), then every 0.1 % (hertz_soft_216.json)
    membrane_1000  a flexible sigma3 membrane in place of the two lateral walls on
              model_1000.json, sheared at friction 0.5; 100, 200, 300 kPa on the control's
              strains (membrane_1000.json)
    hertz_ramp  the hertz set on model_ramp.json: the platens start from rest, their speed
              rising over 0.2 % of axial strain (the full-speed start's transient hides
              the first tenth of a percent)
"""
import csv, json, os, subprocess, sys, tempfile

SEEDS = list(range(11, 19))
HERTZ = {"model": "hertz_mindlin", "density": 2650, "young": 1.35e11, "poisson": 0.25, "friction": 0.5,
         "restitution": 0.8}
HERTZ_WALLS = {"model": "hertz_mindlin", "young": 2.0e11, "poisson": 0.25, "friction": 0.0, "restitution": 0.8}


def hertz_soft(m):
    m["material"] = dict(HERTZ, young=6.0e9)
    m["wall_material"] = dict(HERTZ_WALLS)


def control(m):
    m["stages"][2]["friction"] = 0.45


def membrane(m):
    m["stages"][2]["sigma3_boundary"] = "membrane"


def hertz(m):
    m["material"] = dict(HERTZ)
    m["wall_material"] = dict(HERTZ_WALLS)


# the model each set edits (model.json unless named here)
MODEL = {"hertz_ramp": "model_ramp.json", "control_1000": "model_1000.json", "hertz_soft_1000": "model_1000.json",
         "membrane_1000": "model_1000.json", "hertz_soft_216": "model_soft_216.json"}

SETS = {
    "control": (control, [100, 200, 300], [round(0.1 * k, 2) for k in range(1, 51)],
                "the shear stage's friction 0.45"),
    "hertz": (hertz, [50, 100, 200, 400],
              [round(0.02 * k, 2) for k in range(0, 21)] + [round(0.1 * k, 2) for k in range(5, 51)],
              "Hertz-Mindlin contacts, grains young 1.35e11 Pa, walls 2e11 Pa, poisson 0.25, restitution 0.8"),
}
SETS["hertz_ramp"] = SETS["hertz"]
SETS["control_1000"] = SETS["control"]
SETS["hertz_soft_1000"] = (hertz_soft, [25, 100, 200, 1600], SETS["hertz"][2],
                           "Hertz-Mindlin contacts of soft grains, young 6e9 Pa, walls 2e11 Pa, poisson 0.25, "
                           "restitution 0.8")
SETS["hertz_soft_216"] = (hertz_soft, [25, 100, 200, 1600],
                          [round(0.01 * k, 2) for k in range(0, 21)] + [round(0.1 * k, 2) for k in range(3, 51)],
                          SETS["hertz_soft_1000"][3])
SETS["membrane_1000"] = (membrane, [100, 200, 300], SETS["control"][2],
                         "a sigma3 membrane in place of the two lateral walls, friction 0.5")


def shear_records(macro):
    """(eps_a %, eps_v % contraction positive, sigma3 kPa, sigma1 kPa) of the shear stage."""
    rows = []
    with open(macro) as f:
        for row in csv.DictReader(f):
            if row["stage"].startswith("shear"):
                rows.append((100 * float(row["eps1"]), -100 * float(row["eps_v"]),
                             float(row["sigma3"]) / 1e3, float(row["sigma1"]) / 1e3))
    return rows


def at(rows, e):
    """The records linearly interpolated at axial strain e (%)."""
    for lo, hi in zip(rows, rows[1:]):
        if lo[0] <= e <= hi[0] and hi[0] > lo[0]:
            w = (e - lo[0]) / (hi[0] - lo[0])
            return [a + w * (b - a) for a, b in zip(lo[1:], hi[1:])]
    raise ValueError("axial strain %.2f %% outside the records (%.3f to %.3f)" % (e, rows[0][0], rows[-1][0]))


def make(granlab, here, name):
    model_file = MODEL.get(name, "model.json")
    with open(os.path.join(here, model_file)) as f:
        model = json.load(f)
    edit, stresses, grid, description = SETS[name]
    curves = [["test_id", "eps_a_pct", "eps_v_pct", "sigma_r_kPa", "sigma_v_kPa"]]
    programme = [["test_id", "sigma_r0_kPa", "e0"]]
    with tempfile.TemporaryDirectory() as work:
        for kpa in stresses:
            run = json.loads(json.dumps(model))
            edit(run)
            run["stages"][0]["stress"] = run["stages"][1]["stress"] = kpa * 1e3
            run["sweep"] = {"/specimen/seed": SEEDS}
            cfg = os.path.join(work, "%s_%d.json" % (name, kpa))
            with open(cfg, "w") as f:
                json.dump(run, f, indent=1)
            out = os.path.join(work, "out_%d" % kpa)
            subprocess.run([granlab, "run", cfg, "-o", out, "-q"], check=True)
            packings, e0 = [], []
            for seed in SEEDS:
                folder = os.path.join(out, "seed=%d" % seed)
                packings.append(shear_records(os.path.join(folder, "macro.csv")))
                with open(os.path.join(folder, "summary.json")) as f:
                    e0.append(json.load(f)["e0"])
            test = "%s_%dkPa" % (name, kpa)
            for e in grid:
                values = [at(rows, e) for rows in packings]
                mean = [sum(v[k] for v in values) / len(values) for k in range(3)]
                curves.append([test, "%.2f" % e, "%.4f" % mean[0], "%.3f" % mean[1], "%.3f" % mean[2]])
            programme.append([test, str(kpa), "%.4f" % (sum(e0) / len(e0))])
    with open(os.path.join(here, name + ".csv"), "w") as f:
        f.write("# source: granlab, examples/calibration/large/make_data.py: %s with %s; "
                "the mean curve of packing seeds %d-%d\n" % (model_file, description, SEEDS[0], SEEDS[-1]))
        f.write("# conventions: as the Karlsruhe file: compression positive; eps_v > 0 = contraction; "
                "sigma_r radial (sigma3), sigma_v axial (sigma1)\n")
        csv.writer(f, lineterminator="\n").writerows(curves)
    with open(os.path.join(here, name + "_programme.csv"), "w") as f:
        f.write("# programme of %s.csv (granlab-made; e0: the mean of the packings' void ratios "
                "at the start of shearing)\n" % name)
        csv.writer(f, lineterminator="\n").writerows(programme)


def main(granlab, only):
    here = os.path.dirname(os.path.abspath(__file__))
    for name in SETS:
        if not only or name in only:
            make(granlab, here, name)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
