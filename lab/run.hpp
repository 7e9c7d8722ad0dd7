// lab/run.hpp -- the laboratory: one run of a specimen through its stages, from C++.
//
//   const RunDef def = ...;                 // lab/defs.hpp
//   Specimen sp = build_specimen(def);      // lab/specimen.hpp
//   RunSummary s = run_stages(def, sp, callbacks);
//
// Each stage reads as: while (!done) { control the walls; world.step(); record; }
// (lab/stages.hpp, lab/shear.hpp). Every stage writes macro records (analysis/macro.hpp);
// the shear stage also writes frames.
#pragma once

#include "../analysis/macro.hpp"
#include "defs.hpp"
#include "specimen.hpp"

#include <functional>
#include <limits>
#include <string>

namespace granlab {

struct MacroRow {
  int stage;
  MacroState state;
};

struct RunSummary {
  double e0 = 0;              // void ratio at the start of shearing
  double phi_max_deg = 0;     // max mobilised friction angle, asin(max sin_phi)
  double eps_a_at_peak = 0;
  double psi_max_deg = 0;     // max dilatancy angle, sin psi = D / (2 + D), D = d eps_v / d eps_1
  double final_void_ratio = 0;
  long steps = 0;
  double wall_seconds = 0;
  double inertial_number = 0;  // mean over shearing
  double kappa = 0;            // Kn / (p d50) at the shearing confinement, Kn the contacts' mean (mean_normal_stiffness)
  // The axial strain the platens impose while a compression wave crosses the specimen
  // once from the shear's start: rate L1 sqrt(rho / (kappa p)), with L1 the specimen's
  // length along X1 and the packing's wave speed taken as sqrt(kappa p / rho) (a chain of
  // grains of stiffness kappa p d50 and mass rho d50^3: an order of magnitude). At a rate
  // set by I it is (L1 / d50) I / sqrt(kappa). Over the first few of it the curve is the
  // start's stress wave, not the material's response; a start ramp (the shear's
  // ramp_strain, kept beside it) smooths it.
  double wave_transit_strain = 0;
  double shear_ramp_strain = 0;
  double mean_b = 0;           // measured, eps_a > 0.5 %
  // servo errors once eps_a > 0.5 %: of the records (each the mean wall stress over the
  // steps since the record before it), and the worst single step
  double max_sigma3_error = 0; // |sigma3 / target - 1|
  double max_b_error = 0;      // |b - b_target| (true triaxial)
  double max_sigma3_error_step = 0;
  double max_b_error_step = 0;
  bool servo_sigma3 = false;   // a servo held sigma3 while shearing (summary.json: null if not)
  bool servo_b = false;        // a servo held b (true triaxial; summary.json: null if not)
  // constant volume: max |eps_v| of the records once eps_a > 0.5 % (summary.json: null
  // on other paths; 0 to rounding between rigid walls, the servo's error on a membrane)
  double max_volume_error = 0;
  bool constant_volume = false;
  double d50 = 0;
  double prepared_void_ratio = 0;  // e reached by a prepare stage (0: none)
  double compaction_friction = 0;  // the compaction friction that reached it
  // the prepare stage's densest and loosest trials (the ends of its friction range), and
  // the relative density of the e reached between them (0, 0, NaN: the range not measured,
  // a void-ratio target met by the densest trial alone)
  double prepared_e_densest = 0, prepared_e_loosest = 0;
  double prepared_relative_density = std::numeric_limits<double>::quiet_NaN();
  World::Timers phases;            // s, the step's phases over the whole run (World::timers)
};

struct Progress {
  std::string stage;
  double eps_a = 0, sigma_ratio = 0, steps_per_s = 0, seconds_left = -1;
  long step = 0;
};

struct RunCallbacks {
  std::function<void(const MacroRow&)> record;
  std::function<void(const World&)> frame;
  std::function<void(const World&)> shear_start;  // the state shearing starts from
  std::function<void(const Progress&)> progress;
  // Called between steps about twice a second: where a run may change its OpenMP thread
  // count (results do not depend on it).
  std::function<void()> tick;
  // Called at every pause point (after each step, the run's state whole, `next_step` the
  // stage's next): may write a checkpoint (lab/checkpoint.hpp); true stops the run there
  // (run_stages throws RunInterrupted).
  std::function<bool(const class Bench&, long next_step)> pause;
  // Called as each stage starts (after its first record; not for a stage resumed from a
  // checkpoint): true stops the run there (RunInterrupted); a checkpoint taken then
  // starts that stage.
  std::function<bool(const class Bench&)> before_stage;
};

// Runs every stage, records macro rows and frames through the callbacks, returns the
// summary. Throws InstabilityError or std::runtime_error (a stage that cannot finish).
RunSummary run_stages(const RunDef& def, Specimen& sp, const RunCallbacks& cb);
// The same from a checkpoint (lab/checkpoint.hpp): `resume` holds the run's state; sp
// is filled from it. Bit-identical to the run never interrupted.
RunSummary resume_stages(const RunDef& def, Specimen& sp, const RunCallbacks& cb, class StateReader& resume);

}  // namespace granlab
