#include "run.hpp"

#include "stages.hpp"

#include <stdexcept>
#include <string>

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

namespace {

// A membrane laid on at a consolidation stays to the end of the run (Bench::membrane):
// every stage after it must load the specimen through it.
void check_membrane_stages(const RunDef& def) {
  bool laid[2] = {false, false};  // the sigma3 faces' membrane, the sigma2 faces'
  for (size_t i = 0; i < def.stages.size(); ++i) {
    const auto* c = std::get_if<ConsolidationDef>(&def.stages[i]);
    const auto* sh = std::get_if<ShearDef>(&def.stages[i]);
    for (int k = 0; k < 2; ++k) {
      const FaceBoundary f = c ? (k == 0 ? c->sigma3_boundary : c->sigma2_boundary)
                               : sh ? (k == 0 ? sh->sigma3_boundary : sh->sigma2_boundary) : FaceBoundary::walls;
      const bool on = f == FaceBoundary::membrane;
      if (laid[k] && !on)
        throw std::invalid_argument("stage " + std::to_string(i) + " (" + stage_label(def.stages[i]) +
                                    ") follows a consolidation on a membrane: only a consolidation or a shear stage on the membrane may");
      laid[k] = laid[k] || (c && on);
    }
    if (sh && sh->sigma2_boundary == FaceBoundary::membrane && !sh->true_triaxial() && sh->path != ShearPath::lateral_stress)
      throw std::invalid_argument("stage " + std::to_string(i) + " (" + stage_label(def.stages[i]) +
                                  "): a membrane on the sigma2 faces needs a stress-controlled path");
  }
}

}  // namespace

RunSummary run_stages(const RunDef& def, Specimen& sp, const RunCallbacks& cb) {
  check_membrane_stages(def);
  Bench bench(def, sp, cb);
  return run_from(bench, false);
}

}  // namespace granlab
