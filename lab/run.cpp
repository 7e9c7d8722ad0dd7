#include "run.hpp"

#include "stages.hpp"

#include <chrono>

namespace granlab {

RunSummary run_stages(const RunDef& def, Specimen& sp, const RunCallbacks& cb) {
  const auto t_start = std::chrono::steady_clock::now();
  Bench bench(def, sp, cb);
  for (bench.stage = 0; bench.stage < static_cast<int>(def.stages.size()); ++bench.stage) {
    const StageDef& stage = def.stages[bench.stage];
    // the shear stage records its first row after taking its new reference
    if (!std::holds_alternative<ShearDef>(stage)) bench.record();
    std::visit([&](const auto& s) { run_stage(bench, s); }, stage);
    bench.record();
  }
  RunSummary& sum = bench.sum;
  sum.final_void_ratio = void_ratio(bench.w, sp.box, sp.solid_volume);
  sum.steps = static_cast<long>(bench.w.step_count);
  sum.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  sum.phases = bench.w.timers;
  return sum;
}

}  // namespace granlab
