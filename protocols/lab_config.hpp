// protocols/lab_config.hpp -- one laboratory run (a specimen and its stages), read from
// the campaign JSON into plain structs and validated once.
//
// {
//   "material":      { linear or hertz_mindlin material, see protocols/scene.hpp },
//   "wall_material": { ... } (default: the material with its friction),
//   "global_damping": {"model": "local", "coefficient": 0.2},
//   "time_step":     {"fraction": 0.33} | seconds,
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
//             "feed_forward": true},   // protocols/servo.hpp (also in consolidation)
//   "output": {"record_every": steps (200; while shearing a record's wall stresses are
//              their means over these steps), "frames": number of frames over shearing (20)}
// }
// Stages:
//   {"type": "prepare", "void_ratio": e0, "stress": p0, "tolerance": 0.01 (in e),
//    "friction": [lo, hi] (compaction friction range; [0, the material's]), "trials": 8,
//    "strain_rate" | "inertial_number"}: reaches e0 at p0 by bisection on the compaction
//    friction, each trial a compaction and consolidation of a copy of the loose specimen;
//    summary.json reports the e0 reached and the friction used; "rolling_friction" as in
//    compaction
//   {"type": "compaction", "stress": Pa, "strain_rate": 1/s | "inertial_number": I,
//    "friction": mu during compaction (the material's), "void_ratio": [lo, hi] (optional),
//    "rolling_friction": mu_r during compaction (the material's; it applies where the
//    material has rolling resistance, engine/material.hpp)}
//   {"type": "relaxation", "max_unbalanced": 0.01, "max_steps": N}
//   {"type": "consolidation", "stress": Pa, "tolerance": 0.005, "max_unbalanced": 0.01,
//    "alpha": 0.2, "beta": 0 (its servo), "max_steps": N}
//   {"type": "shear", "path": "true_triaxial" (with "b") | "triaxial_compression" |
//    "triaxial_extension" | "plane_strain" | "constant_volume" (with "plane_strain":
//    bool) | "lateral_stress" (with "sigma2", "sigma3"),
//    "strain_rate": 1/s | "inertial_number": I, "axial_strain": 0.2, "max_steps": N,
//    "sigma3_boundary": "walls" | "membrane", "membrane_cell": 0.5 (d50)}
// The shear stage holds sigma3 at the last consolidation stress unless "sigma3" is given:
// with its two rigid walls under the servo ("walls", the default), or as a cell pressure
// on a flexible membrane that replaces them ("membrane", protocols/membrane.hpp, with
// cells of membrane_cell d50), as in Lade's cubical apparatus; not at constant volume.
#pragma once

#include "../engine/world.hpp"
#include "json_reader.hpp"

#include <optional>
#include <string>
#include <vector>

namespace granlab {

struct TemplateShare {
  std::string name;
  double fraction = 1;  // number fraction
};

struct SpecimenDef {
  int particles = 0;
  std::vector<std::pair<std::string, ClumpTemplate>> templates;  // shape (unit of its own)
  std::vector<TemplateShare> mix;
  std::vector<std::pair<double, double>> grading;  // (d m, percent finer)
  double spacing = 1.05;
  Vec3 aspect = Vec3::Ones();  // side ratios X1 : X2 : X3
  uint64_t seed = 1;
};

enum class StageType { prepare, compaction, relaxation, consolidation, shear };
enum class ShearPath { true_triaxial, plane_strain, constant_volume, lateral_stress };

struct StageDef {
  StageType type = StageType::relaxation;
  std::string label;             // "compaction", "shear b=0.5", ...
  double stress = 0;             // Pa (compaction, consolidation)
  double strain_rate = 0;        // 1/s (0: from inertial_number)
  double inertial_number = 0;    // target I, used when strain_rate is 0
  std::optional<double> friction;         // compaction
  std::optional<double> rolling_friction; // compaction and prepare: mu_r meanwhile
  std::optional<std::pair<double, double>> void_ratio;  // compaction check
  double tolerance = 0.005;      // consolidation
  double servo_alpha = 0.2;      // consolidation servo: proportional factor (no overshoot on a step)
  double servo_beta = 0;         // consolidation servo: integral factor
  double max_unbalanced = 0.01;  // relaxation, consolidation
  long max_steps = 2000000;
  // shear
  ShearPath path = ShearPath::true_triaxial;
  double b = 0;
  bool plane_strain = false;     // constant volume with eps2 = 0
  std::optional<double> sigma2, sigma3;
  double axial_strain = 0.2;
  bool membrane = false;         // sigma3 through a pressure membrane instead of walls
  double membrane_cell = 0.5;    // d50, the membrane's cell size
  // prepare
  double target_void_ratio = 0;
  double void_ratio_tolerance = 0.01;
  std::pair<double, double> friction_range{0, 0};
  int trials = 8;
};

// Servo of the stress-controlled walls while shearing (protocols/servo.hpp); the
// consolidation stage has its own, gentler gains.
struct ServoDef {
  double alpha = 0.8;         // proportional relaxation factor (protocols/servo.hpp; stable below 1)
  double beta = 0.1;          // integral factor per step
  // lateral wall speed cap, in axial wall speeds (shearing); at 10 the walls, following
  // the grains, met the cap in the deepest stick-slip collapse of a b = 1 run (sigma3
  // 13 % low for a record); at 30 and 100 that run never reached it
  double speed_factor = 30;
  bool dashpot_in_gain = true;  // "gain": "springs_and_dashpots" | "springs" (PFC's form)
  bool feed_forward = true;     // walls move with the grains they touch (protocols/servo.hpp)
};

struct OutputDef {
  long record_every = 200;
  int frames = 20;
};

struct RunDef {
  Material material;
  Material wall_material;
  WorldSettings settings;        // damping, gravity 0
  double time_step_fraction = 0.33;  // used when time_step_seconds is 0
  double time_step_seconds = 0;
  SpecimenDef specimen;
  std::vector<StageDef> stages;
  ServoDef servo;
  OutputDef output;
};

// Reads and validates one run (a campaign with its sweep applied). ConfigError on any
// bad value, with its JSON path.
RunDef read_run(const Json& json);

}  // namespace granlab
