// app/config/run_config.hpp -- one laboratory run (a specimen and its stages), read from
// the campaign JSON into lab/defs.hpp and validated once. Every key is optional unless
// marked required; an omitted key takes the struct's default (written in lab/defs.hpp),
// which this comment repeats.
//
// {
//   "material":      { linear or hertz_mindlin material, see app/config/scene.hpp },
//   "wall_material": { ... } (default: the material with its friction),
//   "global_damping": {"model": "local" | "viscous" | "none", "coefficient": 0.2 (local;
//                      viscous: required, 1/s)},
//   "time_step":     {"fraction": 0.33} | seconds | {"seconds": dt, "above_critical": true},
//   "specimen": {
//     "particles": N,
//     "templates": { NAME: {"spheres": [[x, y, z, r], ...]} },  // shapes; any size
//     "mix": [ {"template": NAME, "fraction": f}, ... ],        // number fractions (sum 1)
//     "grading": [[d, percent_finer], ...],  // d: equivalent-volume diameter of a clump (m);
//                                            // sizes increasing, percent 0 -> 100, monotone
//     "spacing": 1.05,                       // loose box: lattice spacing / largest bounding diameter
//     "aspect": [1, 1, 1],                   // side ratios X1 : X2 : X3 of the box (a cube;
//                                            // [2, 1, 1]: a prism twice as tall as wide)
//     "seed": 1 },
//   "stages": [ stage, ... ],
//   "servo": {"alpha": 0.8, "beta": 0.1, "speed_factor": 30,
//             "gain": "springs_and_dashpots" | "springs",
//             "feed_forward": true},   // lab/servo.hpp (also in consolidation)
//   "output": {"checkpoint_every": {"seconds": 300} | {"steps": N} (a checkpoint of the
//              whole state, app/run_folder.hpp; and one at SIGTERM or SIGINT),
//              "record_every": steps (200; while shearing a record's wall stresses are
//              their means over these steps), "frames": number of frames over shearing (20)}
// }
// Stages:
//   {"type": "prepare", "void_ratio": e0 | "relative_density": Dr in [0, 1], "stress": p0,
//    "tolerance": 0.01 (in e), "friction": [lo, hi] (compaction friction range; [0, the
//    material's]), "trials": 8, "search": "bisection" | "false_position",
//    "strain_rate" | "inertial_number"}: reaches e0 at p0 by bisection (or false position)
//    on the compaction friction, each trial a compaction and consolidation of a copy of the
//    loose specimen; a Dr target is the e0 that far between the trials at lo (the
//    densest) and hi (the loosest); summary.json reports the e0 reached, the friction
//    used, and the range and Dr where both ends were run; "rolling_friction" as in
//    compaction; "settle": {"tolerance": 0.01, "max_unbalanced": 0.02}, the criteria a
//    trial's consolidation must meet before its e is read (those of a consolidation stage
//    that follows, so that e0 is read as it is sheared); "until" as in compaction, for
//    each trial
//   {"type": "compaction", "stress": Pa, "strain_rate": 1/s | "inertial_number": I,
//    "friction": mu during compaction (the material's), "void_ratio": [lo, hi] (optional),
//    "rolling_friction": mu_r during compaction (the material's; it applies where the
//    material has rolling resistance, engine/material.hpp), "until": "mean_stress" (the
//    mean wall stress passes the stress) | "every_axis" (each axis closes while its own
//    wall stress is under it, stands while over; ends when all three are over it at
//    once: neither a slab's thin axis nor the stress of moving grains ends it; lab/defs.hpp)}
//   {"type": "relaxation", "max_unbalanced": 0.01, "max_steps": N}
//   {"type": "consolidation", "stress": Pa, "tolerance": 0.005, "max_unbalanced": 0.01,
//    "alpha": 0.2, "beta": 0 (its servo), "max_steps": N, "sigma3_boundary" and
//    "sigma2_boundary": "walls" | "membrane" (a membrane laid on here stays to the end),
//    "membrane_cell": 0.5 (d50)}
//   {"type": "shear", "path": "true_triaxial" (with "b") | "triaxial_compression" |
//    "triaxial_extension" | "plane_strain" | "constant_volume" (with "plane_strain":
//    bool) | "lateral_stress" (with "sigma2", "sigma3"),
//    "strain_rate": 1/s | "inertial_number": I, "axial_strain": 0.2, "max_steps": N,
//    "sigma3_boundary": "walls" | "membrane", "sigma2_boundary": "walls" | "membrane"
//    (stress-controlled paths only), "membrane_cell": 0.5 (d50),
//    "volume_gain": 1, "volume_integral": 1e-2 (constant volume on a membrane),
//    "friction": mu of the grains while shearing (the material's; the walls keep theirs)}
// The shear stage holds sigma3 at the last consolidation stress unless "sigma3" is given:
// with its two rigid walls under the servo ("walls", the default), or as a cell pressure
// on a flexible membrane that replaces them ("membrane", lab/membrane.hpp, with
// cells of membrane_cell d50), as in Lade's cubical apparatus. At constant volume the
// membrane's pressure is servoed to hold the volume (lab/shear.hpp). "sigma2_boundary":
// "membrane" lays a second membrane on the X2 faces at the shear stage's start (or keeps
// the one a consolidation laid on), its pressure sigma2 (a flexible-boundary true
// triaxial cell: only the platens are rigid).
#pragma once

#pragma once

#include "../../lab/defs.hpp"
#include "json_reader.hpp"

namespace granlab {

// Reads and validates one run (a campaign with its sweep applied). ConfigError on any
// bad value, with its JSON path.
RunDef read_run(const Json& json);

}  // namespace granlab
