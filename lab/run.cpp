#include "run.hpp"

#include "stages.hpp"

namespace granlab {

RunSummary run_from(Bench& bench, bool resumed) {
  const RunDef& def = bench.def;
  for (; bench.stage < static_cast<int>(def.stages.size()); ++bench.stage) {
    const StageDef& stage = def.stages[bench.stage];
    if (!resumed) {
      bench.state = StageState{};
      // the shear stage records its first row after taking its new reference
      if (!std::holds_alternative<ShearDef>(stage)) bench.record();
      if (bench.cb.before_stage && bench.cb.before_stage(bench)) throw RunInterrupted("stopped before a stage");
    }
    resumed = false;
    std::visit([&](const auto& s) { run_stage(bench, s); }, stage);
    bench.record();
  }
  RunSummary& sum = bench.sum;
  sum.final_void_ratio = void_ratio(bench.w, bench.box, bench.sp.solid_volume);
  sum.steps = static_cast<long>(bench.w.step_count);
  sum.wall_seconds = bench.seconds_before + bench.elapsed();
  sum.phases = bench.w.timers;
  return sum;
}

RunSummary run_stages(const RunDef& def, Specimen& sp, const RunCallbacks& cb) {
  Bench bench(def, sp, cb);
  return run_from(bench, false);
}

}  // namespace granlab
