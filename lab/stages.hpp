// lab/stages.hpp -- what a stage works on (the Bench), and one function per stage type.
//
// A stage loop reads: while (!done) { control the walls; world.step(); record; }. The
// Bench holds the run's state across stages: the world and its box, the reference box
// the strains are measured from, the last consolidation stress, the summary so far.
#pragma once

#include "run.hpp"

#include <chrono>

namespace granlab {

// The unbalanced force index costs a pass over the bodies: a stage that waits for it
// checks it every this many steps.
inline constexpr long kUnbalancedCheckEvery = 20;
// While consolidating, the servo moves the walls no faster than the rate at this
// inertial number at the target stress.
inline constexpr double kConsolidationCapInertial = 1e-3;
// The servo errors, b and the dilatancy are measured once the axial strain passes this
// (0.5 %): the first records of shearing hold the walls' start-up.
inline constexpr double kSettledStrain = 0.005;

class Bench {
 public:
  Bench(const RunDef& def, Specimen& sp, const RunCallbacks& cb);

  const RunDef& def;
  Specimen& sp;
  World& w;
  const WallBox& box;
  const RunCallbacks& cb;
  RunSummary sum;
  ReferenceBox ref;                 // the box the strains are measured from
  double rate_now = 0;              // 1/s, the imposed strain rate (recorded with I)
  int stage = 0;                    // index of the stage running
  double consolidation_stress = 0;  // Pa, of the last prepare or consolidation stage

  void record() const;  // a macro row of the state now
  // A progress report at most every half second.
  void progress(double eps_a, double fraction_done, long stage_steps);
  [[noreturn]] void fail(const std::string& why) const;
  // The strain rate of `rate` at stress p (Pa).
  double rate_at(const RateDef& rate, double p) const;
  // The consolidation servo's wall speed cap at stress p.
  double consolidation_cap(double p) const;

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point last_progress_, last_t_;
  uint64_t last_step_ = 0;
};

void run_stage(Bench& b, const PrepareDef& s);
void run_stage(Bench& b, const CompactionDef& s);
void run_stage(Bench& b, const RelaxationDef& s);
void run_stage(Bench& b, const ConsolidationDef& s);
void run_stage(Bench& b, const ShearDef& s);  // lab/shear.cpp

}  // namespace granlab
