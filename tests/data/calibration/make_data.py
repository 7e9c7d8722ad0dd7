#!/usr/bin/env python3
"""Regenerates the measured curves of the hidden-effect calibration tests
(tests/test_calibrate.cpp) with granlab itself:

    python3 tests/data/calibration/make_data.py build/granlab

Each data set is the declared model of model.json (model_soft.json for hertz_soft) with one change the calibration is not
told of, on another packing seed (11; the model fits on seed 5), at several cell
stresses. Its curves are written in the format of the laboratory files
(../shared/data/karlsruhe_fine_sand_TMD_drained_triaxial_curves.csv: test_id, eps_a_pct,
eps_v_pct with contraction positive, sigma_r_kPa, sigma_v_kPa; a record every 0.1 % of
axial strain) and its programme (test_id, sigma_r0_kPa, e0).
    control   the declared model itself, friction 0.45
    rolling   rolling resistance mu_r = 0.3 (friction 0.5)
    hertz     Hertz-Mindlin contacts (young 135 GPa, poisson 0.25; friction 0.5) over
              sigma3 = 50-400 kPa: kappa 1.6e4 to 4e3, falling as p^(-2/3), where the
              declared linear law's falls as 1/p
    platen    rough walls, friction 0.4 (platens and lateral walls alike; friction 0.5):
              its features move as rolling resistance's do (platen.json)
    shape     seed 004's P2 four-sphere clumps instead of spheres (friction 0.5)
    hertz_soft  Hertz-Mindlin contacts of soft grains (young 6 GPa; friction 0.5) over
              sigma3 = 25-1600 kPa: kappa 4e3 to 250, where the curves depend on the
              stiffness; the declared model fits kn with the friction, so that only the
              stiffness's pressure dependence tells Hertz apart (hertz_soft.json)
    hertz_seed12  the hertz set on packing seed 12: calibrated with rolling resistance and
              rough walls as the only candidates (hertz_seed12.json), the projection names
              rolling resistance, and both refits end back at the declared model
    membrane  the sigma3 boundary a flexible membrane instead of the two rigid lateral walls
              (friction 0.5): calibrated with rolling resistance, rough walls and the
              membrane as candidates (membrane.json)
    rolling_shape  two effects at once, rolling resistance mu_r = 0.3 and the shape set's
              clumps (friction 0.5): calibrated by hand with "rounds" (rolling_shape.json)
"""
import csv, json, os, subprocess, sys, tempfile

SETS = {
    "control": (lambda m: m["material"].update(friction=0.45), [100, 200, 300]),
    "rolling": (lambda m: m["material"].update(rolling_friction=0.3), [100, 200, 300]),
    "hertz": (lambda m: m.update(material={"model": "hertz_mindlin", "density": 2650, "young": 1.35e11,
                                           "poisson": 0.25, "friction": 0.5, "restitution": 0.8},
                                 wall_material={"model": "hertz_mindlin", "young": 1.35e11, "poisson": 0.25,
                                                "friction": 0.0, "restitution": 0.8}), [50, 100, 200, 400]),
    "platen": (lambda m: m["wall_material"].update(friction=0.4), [100, 200, 300]),
    # the P2 template of examples/calibration/karlsruhe.json (seed 004's four-sphere clump)
    "shape": (lambda m: m["specimen"].update(templates={"P2": {"spheres": [[0.425742, 0.0, 0.187372, 1.0], [-0.425742, 0.0, 0.187372, 1.0], [0.0, 0.377031, -0.187372, 1.0], [0.0, -0.377031, -0.187372, 1.0]]}}), [100, 200, 300]),
}
SETS["hertz_seed12"] = SETS["hertz"]
SETS["membrane"] = (lambda m: m["stages"][3].update(sigma3_boundary="membrane"), [100, 200, 300])
# soft grains over a wide sigma3 series: kappa 4e3 at 25 kPa to 250 at 1600 kPa, where the
# curves depend on the contacts' stiffness; the declared model fits kn (hertz_soft.json)
SETS["hertz_soft"] = (lambda m: m.update(material={"model": "hertz_mindlin", "density": 2650, "young": 6.0e9,
                                                   "poisson": 0.25, "friction": 0.5, "restitution": 0.8},
                                         wall_material={"model": "hertz_mindlin", "young": 2.0e11, "poisson": 0.25,
                                                        "friction": 0.0, "restitution": 0.8}), [25, 100, 200, 1600])
# two effects at once: rolling resistance and the P2 clumps (run by hand with "rounds",
# CALIBRATION.md session 29)
SETS["rolling_shape"] = (lambda m: (SETS["rolling"][0](m), SETS["shape"][0](m)), [100, 200, 300])
SEED = {"hertz_seed12": 12}  # every other set on packing seed 11
MODEL = {"hertz_soft": "model_soft.json"}  # every other set on model.json
DESCRIPTION = {"control": "friction 0.45", "rolling": "rolling_friction 0.3 (friction 0.5)",
               "hertz": "hertz_mindlin contacts, young 1.35e11 Pa, poisson 0.25, restitution 0.8 (friction 0.5)",
               "platen": "wall friction 0.4 (friction 0.5)",
               "shape": "P2 four-sphere clumps instead of spheres (friction 0.5)"}
DESCRIPTION["hertz_seed12"] = DESCRIPTION["hertz"]
DESCRIPTION["membrane"] = "a sigma3 membrane instead of the lateral walls (friction 0.5)"
DESCRIPTION["hertz_soft"] = "hertz_mindlin contacts, young 6e9 Pa, poisson 0.25, restitution 0.8 (friction 0.5)"
DESCRIPTION["rolling_shape"] = "rolling_friction 0.3 and P2 four-sphere clumps instead of spheres (friction 0.5)"


def main(granlab, only=None):
    here = os.path.dirname(os.path.abspath(__file__))
    for name, (edit, stresses) in SETS.items():
        if only and name not in only:
            continue
        with open(os.path.join(here, MODEL.get(name, "model.json"))) as f:
            model = json.load(f)
        curves = [["test_id", "eps_a_pct", "eps_v_pct", "sigma_r_kPa", "sigma_v_kPa"]]
        programme = [["test_id", "sigma_r0_kPa", "e0"]]
        with tempfile.TemporaryDirectory() as work:
            for kpa in stresses:
                run = json.loads(json.dumps(model))
                edit(run)
                run["specimen"]["seed"] = SEED.get(name, 11)
                for stage in run["stages"]:  # the compaction's and the consolidation's
                    if "stress" in stage:
                        stage["stress"] = kpa * 1e3
                cfg = os.path.join(work, "%s_%d.json" % (name, kpa))
                with open(cfg, "w") as f:
                    json.dump(run, f, indent=1)
                out = os.path.join(work, "out_%s_%d" % (name, kpa))
                subprocess.run([granlab, "run", cfg, "-o", out, "-q"], check=True)
                test = "%s_%dkPa" % (name, kpa)
                last = None
                with open(os.path.join(out, "run", "macro.csv")) as f:
                    for row in csv.DictReader(f):
                        if not row["stage"].startswith("shear"):
                            continue
                        e = 100 * float(row["eps1"])
                        if last is None or e >= last + 0.1:
                            curves.append([test, "%.4f" % e, "%.4f" % (-100 * float(row["eps_v"])),
                                           "%.3f" % (float(row["sigma3"]) / 1e3), "%.3f" % (float(row["sigma1"]) / 1e3)])
                            last = e
                with open(os.path.join(out, "run", "summary.json")) as f:
                    programme.append([test, str(kpa), "%.4f" % json.load(f)["e0"]])
        with open(os.path.join(here, name + ".csv"), "w") as f:
            f.write("# source: granlab, tests/data/calibration/make_data.py: %s with %s; packing seed %d\n" % (MODEL.get(name, "model.json"), DESCRIPTION[name], SEED.get(name, 11)))
            f.write("# conventions: as the Karlsruhe file: compression positive; eps_v > 0 = contraction; "
                    "sigma_r radial (sigma3), sigma_v axial (sigma1)\n")
            csv.writer(f, lineterminator="\n").writerows(curves)
        with open(os.path.join(here, name + "_programme.csv"), "w") as f:
            f.write("# programme of %s.csv (granlab-made; e0: the model's void ratio at the start of shearing)\n" % name)
            csv.writer(f, lineterminator="\n").writerows(programme)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
