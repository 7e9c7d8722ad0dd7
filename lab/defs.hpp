// lab/defs.hpp -- one laboratory run as plain C++: the specimen, its stages and the
// controls. Every default is written here, once, in the structs; the JSON reader
// (app/config/run_config.hpp) falls back to these and to nothing else, so a RunDef built
// in code is the run a config with the same keys omitted describes.
//
// A run: build the loose specimen (SpecimenDef), then each stage in turn. The stages:
//   PrepareDef       reach a void ratio e0 at a stress by bisection on the compaction friction
//   CompactionDef    walls in at a strain rate until the mean wall stress reaches a target
//   RelaxationDef    walls still until the unbalanced force index falls below a threshold
//   ConsolidationDef servo on all six walls until each holds the stress
//   ShearDef         axial strain at a rate along a stress path (lab/shear.hpp)
#pragma once

#include "../engine/world.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace granlab {

struct TemplateShare {
  std::string name;
  double fraction = 1;  // number fraction
  bool operator==(const TemplateShare&) const = default;
};

struct SpecimenDef {
  int particles = 0;
  std::vector<std::pair<std::string, ClumpTemplate>> templates;  // shape (unit of its own)
  std::vector<TemplateShare> mix;                  // empty: all of the one template
  std::vector<std::pair<double, double>> grading;  // (d m, percent finer by mass)
  double spacing = 1.05;       // loose lattice spacing / largest bounding diameter
  Vec3 aspect = Vec3::Ones();  // side ratios X1 : X2 : X3
  uint64_t seed = 1;
  bool operator==(const SpecimenDef&) const = default;
};

// How fast a stage strains the specimen: a strain rate, or (when it is 0) the rate that
// keeps the inertial number I = rate d50 sqrt(rho / p) at the stage's stress.
struct RateDef {
  double strain_rate = 0;         // 1/s
  double inertial_number = 1e-3;  // used when strain_rate is 0
  bool operator==(const RateDef&) const = default;
};

inline constexpr long kStageMaxSteps = 2000000;

// When a compaction ends (every compaction: the stage's and each trial of a prepare
// stage). mean_stress: once the mean of the three wall stresses passes the stress, every
// axis closing at the rate meanwhile. every_axis: each axis closes at the rate while its
// own wall stress is under the stress and stands while it is over, and the compaction
// ends once all three are over it at once. By the mean a compaction can end early in two
// ways: a slab's thin axis jams first, a column a few grains long whose wall stress alone
// lifts the mean (the localising slab of spheres stopped at e 1.4 that way), or the mean
// crosses on the stress of grains still moving, which relaxes when the walls stop (the
// slab's P2 clumps: e 0.736 at the crossing, 0.695 once consolidated at full friction).
// By every axis a standing axis whose stress relaxes closes again, so the compaction goes
// on to a packing that holds the stress on all three (the same P2 slab: e 0.56).
enum class CompactionEnd { mean_stress, every_axis };

enum class PrepareSearch { bisection, false_position };

struct PrepareDef {
  // The target, one of the two: e0 itself, or a relative density Dr in [0, 1] of the
  // specimen's own range, e0 = e_loosest - Dr (e_loosest - e_densest), where e_densest
  // and e_loosest are this stage's trials at the ends of its friction range (the
  // frictionless and the most frictional compaction of the same loose specimen).
  double void_ratio = 0;                   // target e0
  std::optional<double> relative_density;  // target Dr (then void_ratio is unused)
  double stress = 0;      // Pa (required)
  double tolerance = 0.01;  // in e, for either target
  // compaction friction range of the bisection; empty: [0, the material's friction]
  std::optional<std::pair<double, double>> friction;
  int trials = 8;
  // How the next trial's friction is chosen inside the bracket: its middle (bisection), or
  // where the line through the bracket's two trials reaches the target e (false position,
  // the Illinois variant: an end kept twice has its distance from the target halved). e
  // rises steeply with a small compaction friction and flattens beyond (spheres at I =
  // 1e-3: e 0.818 at 0, 0.838 at 0.008, 0.908 at 0.5), where halving the friction takes
  // many trials to reach a dense target and false position a few.
  PrepareSearch search = PrepareSearch::bisection;
  std::optional<double> rolling_friction;  // mu_r meanwhile (the material's)
  CompactionEnd until = CompactionEnd::mean_stress;  // each trial's compaction
  // how still a trial must settle before its e is read: within settle_tolerance of the
  // stress on every wall, unbalanced force index below settle_unbalanced. A consolidation
  // stage after the preparation that asks for more compacts the specimen further (creep
  // of elongated clumps): give it its criteria here so that e0 is read as it is sheared.
  double settle_tolerance = 0.01, settle_unbalanced = 0.02;
  RateDef rate;
  long max_steps = kStageMaxSteps;
  bool operator==(const PrepareDef&) const = default;
};

struct CompactionDef {
  double stress = 0;  // Pa (required)
  RateDef rate;
  std::optional<double> friction;          // interparticle friction meanwhile (the material's)
  std::optional<double> rolling_friction;  // mu_r meanwhile (the material's, where it has one)
  std::optional<std::pair<double, double>> void_ratio;  // the e reached must lie within
  CompactionEnd until = CompactionEnd::mean_stress;
  long max_steps = kStageMaxSteps;
  bool operator==(const CompactionDef&) const = default;
};

struct RelaxationDef {
  double max_unbalanced = 0.01;
  long max_steps = kStageMaxSteps;
  bool operator==(const RelaxationDef&) const = default;
};

// What holds a lateral axis's stress: its two rigid walls under the servo, or a cell
// pressure on a flexible membrane that replaces them (lab/membrane.hpp).
enum class FaceBoundary { walls, membrane };

// The membrane (lab/membrane.hpp) on the sigma3 faces, laid on at a consolidation (the
// specimen beds into it under the cell pressure before shearing) or at the shear stage.
struct ConsolidationDef {
  double stress = 0;       // Pa (required)
  double tolerance = 0.005;  // |sigma_i / stress - 1| on every axis
  double max_unbalanced = 0.01;
  double alpha = 0.2;      // its servo: proportional factor (no overshoot on a step)
  double beta = 0;         // integral factor
  long max_steps = kStageMaxSteps;
  // membrane: the X3 walls give way to the membrane at `stress`, the others are servoed;
  // the shear stage after it keeps that membrane. sigma2_boundary: the X2 walls likewise
  // (a flexible-boundary cell consolidated on its membranes, so that the specimen beds
  // into them before it is sheared)
  FaceBoundary sigma3_boundary = FaceBoundary::walls;
  FaceBoundary sigma2_boundary = FaceBoundary::walls;
  double membrane_cell = 0.5;  // d50
  bool operator==(const ConsolidationDef&) const = default;
};

// triaxial_compression and triaxial_extension are the true triaxial path at b = 0 and 1.
enum class ShearPath { true_triaxial, triaxial_compression, triaxial_extension, plane_strain, constant_volume,
                       lateral_stress };
struct ShearDef {
  ShearPath path = ShearPath::true_triaxial;
  double b = 0;               // true_triaxial
  bool plane_strain = false;  // constant_volume with eps2 = 0
  std::optional<double> sigma2;  // lateral_stress (required there)
  std::optional<double> sigma3;  // Pa; empty: the last consolidation's stress
  RateDef rate;
  double axial_strain = 0.2;
  // the loading platens start from rest: their speed rises linearly in time to the rate's
  // over this much axial strain (0: at full speed from the first step, a velocity step
  // whose inertial transient overshoots the stress for the first tenths of a percent)
  double ramp_strain = 0;
  long max_steps = kStageMaxSteps;  // reaching it ends the shearing normally
  FaceBoundary sigma3_boundary = FaceBoundary::walls;
  // the X2 faces on a membrane too, whose pressure is the path's sigma2 (on the true
  // triaxial paths sigma3 + b (sigma1 - sigma3) from the platens' stress at each step;
  // lateral_stress: its sigma2): no face but the platens is then a rigid plane, so a band
  // may cross the sigma2 faces as well (a flexible-boundary true triaxial cell). Laid on
  // at the shear stage's start unless a consolidation laid it on.
  FaceBoundary sigma2_boundary = FaceBoundary::walls;
  double membrane_cell = 0.5;  // d50, the membranes' cell size
  // constant_volume with a membrane: its pressure is servoed to hold the volume
  // (lab/shear.hpp), p = K (err + beta sum of err), K = volume_gain kn_max / d50
  double volume_gain = 1.0;
  double volume_integral = 1e-2;  // beta, per step
  // the grains' friction while shearing (empty: the material's), the walls' unchanged: a
  // specimen prepared at one friction and sheared at another, as YADE's triaxial scripts
  // do; the preparation then does not depend on it (a calibration fitting it shares
  // each test's specimen between its evaluations)
  std::optional<double> friction;

  // b held by the servo on the true triaxial paths
  double b_target() const {
    return path == ShearPath::triaxial_compression ? 0.0 : path == ShearPath::triaxial_extension ? 1.0 : b;
  }
  bool true_triaxial() const {
    return path == ShearPath::true_triaxial || path == ShearPath::triaxial_compression ||
           path == ShearPath::triaxial_extension;
  }
  bool operator==(const ShearDef&) const = default;
};

using StageDef = std::variant<PrepareDef, CompactionDef, RelaxationDef, ConsolidationDef, ShearDef>;

// The path's name as the config spells it ("true_triaxial", ...).
const char* shear_path_name(ShearPath p);
// "compaction", "shear true_triaxial b=0.5", ...: the stage column of macro.csv.
std::string stage_label(const StageDef& s);

// Servo of the stress-controlled walls while shearing (lab/servo.hpp); the consolidation
// stage has its own, gentler gains.
struct ServoDef {
  double alpha = 0.8;  // proportional relaxation factor (lab/servo.hpp; stable below 1)
  double beta = 0.1;   // integral factor per step
  // lateral wall speed cap, in axial wall speeds (shearing); at 10 the walls, following
  // the grains, met the cap in the deepest stick-slip collapse of a b = 1 run (sigma3
  // 13 % low for a record); at 30 and 100 that run never reached it
  double speed_factor = 30;
  bool dashpot_in_gain = true;  // false: PFC's gain (lab/servo.hpp)
  bool feed_forward = true;     // walls move with the grains they touch (lab/servo.hpp)
  bool operator==(const ServoDef&) const = default;
};

struct OutputDef {
  long record_every = 200;  // steps; while shearing a record's wall stresses are their means over these
  int frames = 20;          // frames over the shearing
  // a checkpoint every this many wall seconds, or (when > 0) steps, and at SIGTERM or
  // SIGINT (app/run_folder.hpp); it does not change the run's results
  double checkpoint_seconds = 300;
  long checkpoint_steps = 0;
  bool operator==(const OutputDef&) const = default;
};

// The time step: `seconds` when positive, else `fraction` of the critical step.
struct TimeStepDef {
  double fraction = 0.33;
  double seconds = 0;
  bool above_critical = false;  // a fixed step above the critical one is run, not refused
  // The step for a world whose critical step is `critical`; throws std::invalid_argument
  // for a fixed step above it unless above_critical.
  double resolve(double critical) const;
  bool operator==(const TimeStepDef&) const = default;
};

struct DampingDef {
  GlobalDamping model = GlobalDamping::local;
  double coefficient = 0.2;  // local: alpha in [0, 1); viscous: 1/s
  bool operator==(const DampingDef&) const = default;
};

struct RunDef {
  Material material;
  std::optional<Material> wall_material;  // empty: the material's, named "wall"
  DampingDef damping;
  TimeStepDef time_step;
  SpecimenDef specimen;
  std::vector<StageDef> stages;
  ServoDef servo;
  OutputDef output;

  Material walls() const;
  bool operator==(const RunDef&) const = default;
};

}  // namespace granlab
