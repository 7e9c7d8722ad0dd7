// lab/stages.hpp -- what a stage works on (the Bench), and one function per stage type.
//
// A stage loop reads: while (!done) { control the walls; world.step(); record; }. The
// Bench holds the run's state across stages: the world and its box, the reference box
// the strains are measured from, the last consolidation stress, the summary so far.
#pragma once

#include "membrane.hpp"
#include "run.hpp"
#include "servo.hpp"

#include <array>
#include <chrono>
#include <optional>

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

// A prepare stage's bisection on the compaction friction and its trial in progress (a
// compaction, then a consolidation, of a copy of the loose specimen).
struct PrepareState {
  double lo = 0, hi = 0, e_lo = 0, e_hi = 0;  // the bracket, and the void ratios at the ends of the range
  bool have_lo = false, have_hi = false;
  double f_lo = 0, f_hi = 0;  // false position: the bracket ends' e less the target (Illinois-scaled)
  int kept = 0;               // false position: the end the last trial moved (-1 lo, +1 hi, 0 none)
  int trials = 2;
  double best_e = -1, best_mu = 0;  // the closest trial so far (StageState::best)
  bool in_trial = false;
  int purpose = 0;  // the trial is for: 0 the low end, 1 the high end, 2 the middle
  double mu = 0;    // its compaction friction
  int phase = 0;    // 0: compacting, 1: consolidating
  bool phase_begun = false;
  long k = 0;       // the next step of the phase
  std::vector<ContactParams> saved;  // the trial's pair parameters while compacting
  std::array<ServoAxis, 3> axes{ServoAxis{0}, ServoAxis{1}, ServoAxis{2}};
};

// Where the running stage is in its loop: what a checkpoint keeps of it besides the
// world (lab/checkpoint.hpp). A stage resumed from it skips its set-up.
struct StageState {
  bool begun = false;  // the stage's set-up is done
  long n = 0;          // the next step of the stage
  std::vector<ContactParams> saved_params;  // compaction: the pair parameters to restore after it
  std::array<ServoAxis, 3> servo{ServoAxis{0}, ServoAxis{1}, ServoAxis{2}};  // the axes a stage drives
  double speed_cap = 0;  // m/s, consolidation: the servo's cap, from the box at the stage's start
  // shear
  double sigma3 = 0;
  double pressure_integral = 0;  // Pa, constant volume on a membrane: the integral part of its pressure
  int next_frame = 1;
  double i_sum = 0;
  long i_count = 0;
  std::vector<MacroState> rows;  // the shearing's records
  Vec3 sig_sum = Vec3::Zero();   // wall stresses summed since the last record
  long sig_count = 0;
  // prepare
  PrepareState prepare;
  std::optional<World> trial, best;
};

// A checkpoint asked the run to stop (RunCallbacks::pause returned true).
struct RunInterrupted : std::runtime_error {
  using std::runtime_error::runtime_error;
};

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
  StageState state;                 // of the running stage
  std::optional<PressureMembrane> membrane;  // on the sigma3 faces, once laid on (kept to the end)
  std::optional<PressureMembrane> membrane2;  // on the sigma2 faces, laid on by a shear stage
  double seconds_before = 0;        // wall seconds of the sessions before a resume

  void record() const;  // a macro row of the state now
  // A progress report at most every half second.
  void progress(double eps_a, double fraction_done, long stage_steps);
  [[noreturn]] void fail(const std::string& why) const;
  // The strain rate of `rate` at stress p (Pa).
  double rate_at(const RateDef& rate, double p) const;
  // The consolidation servo's wall speed cap at stress p.
  double consolidation_cap(double p) const;
  // A pause point after a step (of the specimen, or of a prepare stage's trial): the
  // state is whole, with `next_step` the stage's next step. A checkpoint may be taken
  // here; throws RunInterrupted when the run is to stop.
  void pause(long next_step);
  // Wall seconds since this session's start.
  double elapsed() const { return std::chrono::duration<double>(Clock::now() - t_start_).count(); }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point t_start_, last_progress_, last_t_;
  uint64_t last_step_ = 0;
};

// The stages from bench.stage on (`resumed`: that stage from bench.state), then the summary.
RunSummary run_from(Bench& bench, bool resumed);

void run_stage(Bench& b, const PrepareDef& s);
void run_stage(Bench& b, const CompactionDef& s);
void run_stage(Bench& b, const RelaxationDef& s);
void run_stage(Bench& b, const ConsolidationDef& s);
void run_stage(Bench& b, const ShearDef& s);  // lab/shear.cpp

}  // namespace granlab
