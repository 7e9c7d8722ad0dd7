#include "checkpoint.hpp"

#include <chrono>

namespace granlab {

namespace {

void put_stage_state(StateWriter& out, const StageState& st) {
  out.put(st.begun), out.put(st.n), out.put(st.saved_params), out.put(st.servo), out.put(st.speed_cap), out.put(st.sigma3);
  out.put(st.membrane.has_value());
  if (st.membrane) st.membrane->save(out);
  out.put(st.next_frame), out.put(st.i_sum), out.put(st.i_count), out.put(st.rows), out.put(st.sig_sum);
  out.put(st.sig_count);
  const PrepareState& p = st.prepare;
  out.put(p.lo), out.put(p.hi), out.put(p.e_lo), out.put(p.e_hi), out.put(p.have_lo), out.put(p.have_hi);
  out.put(p.trials), out.put(p.best_e), out.put(p.best_mu), out.put(p.in_trial), out.put(p.purpose), out.put(p.mu);
  out.put(p.phase), out.put(p.phase_begun), out.put(p.k), out.put(p.saved), out.put(p.axes);
  for (const std::optional<World>* w : {&st.trial, &st.best}) {
    out.put(w->has_value());
    if (*w) (*w)->save(out);
  }
}

void get_stage_state(StateReader& in, StageState& st) {
  in.get(st.begun), in.get(st.n), in.get(st.saved_params), in.get(st.servo), in.get(st.speed_cap), in.get(st.sigma3);
  if (in.get<bool>()) st.membrane.emplace(PressureMembrane::load(in));
  in.get(st.next_frame), in.get(st.i_sum), in.get(st.i_count), in.get(st.rows), in.get(st.sig_sum);
  in.get(st.sig_count);
  PrepareState& p = st.prepare;
  in.get(p.lo), in.get(p.hi), in.get(p.e_lo), in.get(p.e_hi), in.get(p.have_lo), in.get(p.have_hi);
  in.get(p.trials), in.get(p.best_e), in.get(p.best_mu), in.get(p.in_trial), in.get(p.purpose), in.get(p.mu);
  in.get(p.phase), in.get(p.phase_begun), in.get(p.k), in.get(p.saved), in.get(p.axes);
  for (std::optional<World>* w : {&st.trial, &st.best})
    if (in.get<bool>()) w->emplace().load(in);
}

}  // namespace

void save_run_state(StateWriter& out, const Bench& b, long next_step) {
  out.put(kCheckpointFormat);
  b.w.save(out);
  out.put(b.sp.box), out.put(b.sp.d50), out.put(b.sp.solid_volume);
  out.put(b.sum), out.put(b.ref), out.put(b.rate_now), out.put(b.stage), out.put(b.consolidation_stress);
  out.put(b.seconds_before + b.elapsed());
  put_stage_state(out, b.state);
  out.put(next_step);
}

RunSummary resume_stages(const RunDef& def, Specimen& sp, const RunCallbacks& cb, StateReader& in) {
  if (in.get<uint32_t>() != kCheckpointFormat) throw std::runtime_error("checkpoint: written by another build of granlab");
  sp.world = std::make_unique<World>();
  sp.world->load(in);
  in.get(sp.box), in.get(sp.d50), in.get(sp.solid_volume);
  Bench bench(def, sp, cb);
  in.get(bench.sum), in.get(bench.ref), in.get(bench.rate_now), in.get(bench.stage), in.get(bench.consolidation_stress);
  in.get(bench.seconds_before);
  get_stage_state(in, bench.state);
  in.get(bench.state.n);
  if (!in.done()) throw std::runtime_error("checkpoint: bytes left over");
  return run_from(bench, true);
}

}  // namespace granlab
