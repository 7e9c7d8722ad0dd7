#include "checkpoint.hpp"

#include <chrono>

namespace granlab {

namespace {

// The plain fields of a stage's state, in one order for writing and reading (IO: a
// StateWriter with a const state, a StateReader with a mutable one).
template <class IO, class S>
void stage_fields(IO& io, S& st) {
  io.field(st.begun), io.field(st.n), io.field(st.saved_params), io.field(st.servo), io.field(st.speed_cap);
  io.field(st.sigma3), io.field(st.pressure_integral);
  io.field(st.next_frame), io.field(st.i_sum), io.field(st.i_count), io.field(st.rows), io.field(st.sig_sum);
  io.field(st.sig_count);
  auto& p = st.prepare;
  io.field(p.lo), io.field(p.hi), io.field(p.e_lo), io.field(p.e_hi), io.field(p.have_lo), io.field(p.have_hi);
  io.field(p.trials), io.field(p.best_e), io.field(p.best_mu), io.field(p.in_trial), io.field(p.purpose);
  io.field(p.mu), io.field(p.phase), io.field(p.phase_begun), io.field(p.k), io.field(p.saved), io.field(p.axes);
  io.field(p.f_lo), io.field(p.f_hi), io.field(p.kept);
}

// The fields, then the prepare stage's worlds where present (the membrane is the bench's).
void put_stage_state(StateWriter& out, const StageState& st) {
  stage_fields(out, st);
  for (const std::optional<World>* w : {&st.trial, &st.best}) {
    out.put(w->has_value());
    if (*w) (*w)->save(out);
  }
}

void get_stage_state(StateReader& in, StageState& st) {
  stage_fields(in, st);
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
  for (const std::optional<PressureMembrane>* m : {&b.membrane, &b.membrane2}) {
    out.put(m->has_value());
    if (*m) (*m)->save(out);
  }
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
  for (std::optional<PressureMembrane>* m : {&bench.membrane, &bench.membrane2})
    if (in.get<bool>()) m->emplace(PressureMembrane::load(in));
  in.get(bench.state.n);
  if (!in.done()) throw std::runtime_error("checkpoint: bytes left over");
  return run_from(bench, true);
}

}  // namespace granlab
