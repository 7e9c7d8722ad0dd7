// lab/stages.cpp -- the stages before shearing: prepare, compaction, relaxation,
// consolidation (lab/defs.hpp says what each does).
#include "stages.hpp"

#include "../analysis/micro_measures.hpp"
#include "servo.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace granlab {

namespace {

using StepHook = std::function<void(long)>;

// Walls in at `rate` until the wall stresses pass `stress` as `until` asks (defs.hpp),
// with the interparticle friction set to `friction` and the rolling friction to `rolling`
// meanwhile (restored after from `saved`, which keeps them; `resumed`: already set). False
// if the budget ran out.
bool compact_to(World& w, const WallBox& box, double stress, double rate, CompactionEnd until,
                std::optional<double> friction, std::optional<double> rolling, long max_steps, long& n,
                std::vector<ContactParams>& saved, bool resumed, const StepHook& after_step) {
  if (!resumed) {
    saved = w.pair_params;
    for (ContactParams& p : w.pair_params) {
      if (friction) p.friction = *friction;
      // only where the pair has rolling resistance: a pair without it has no rolling history
      if (rolling && p.rolling_friction > 0) p.rolling_friction = *rolling;
    }
  }
  bool reached = false;
  const bool every_axis = until == CompactionEnd::every_axis;
  for (;; ++n) {
    const Vec3 sig = wall_stresses(w, box);
    if ((every_axis ? sig.minCoeff() : sig.mean()) >= stress) {
      reached = true;
      break;
    }
    if (n >= max_steps) break;
    for (int k = 0; k < 3; ++k)
      set_axis_speed(w, box, k, every_axis && sig[k] >= stress ? 0.0 : wall_speed_for_rate(w, box, k, rate));
    w.step();
    if (after_step) after_step(n);
  }
  for (Wall& x : w.walls) x.velocity = 0;
  w.pair_params = saved;
  return reached;
}

// Servo on all six walls until every wall stress is within the tolerance of the stress
// and the unbalanced force index is below its threshold. False if the budget ran out.
// `axes`: the servo of each axis (set up here unless `resumed`). With membranes (the
// sigma3 faces', then the sigma2 faces'; null where none), their axes carry the stress
// as a cell pressure instead of a servo.
bool consolidate_to(World& w, const WallBox& box, const ConsolidationDef& c, const ServoDef& servo, double cap,
                    long& n, std::array<ServoAxis, 3>& axes, bool resumed, const StepHook& after_step,
                    const std::array<PressureMembrane*, 2>& membranes = {nullptr, nullptr}) {
  if (!resumed) {
    axes = {ServoAxis{0, c.alpha, c.beta}, ServoAxis{1, c.alpha, c.beta}, ServoAxis{2, c.alpha, c.beta}};
    for (ServoAxis& a : axes) a.dashpot_in_gain = servo.dashpot_in_gain, a.feed_forward = servo.feed_forward;
  }
  bool settled = false;
  for (;; ++n) {
    const Vec3 sig = wall_stresses(w, box);
    bool within = true;
    for (int k = 0; k < 3; ++k) within = within && std::abs(sig[k] / c.stress - 1) < c.tolerance;
    if (within && n % kUnbalancedCheckEvery == 0 && unbalanced_force_index(w) < c.max_unbalanced) {
      settled = true;
      break;
    }
    if (n >= c.max_steps) break;
    for (ServoAxis& a : axes)
      if (std::none_of(membranes.begin(), membranes.end(), [&](const PressureMembrane* m) { return m && m->axis() == a.axis; }))
        a.update(w, box, c.stress, cap);
    for (PressureMembrane* m : membranes)
      if (m) m->apply(w, box, c.stress);
    w.step();
    if (after_step) after_step(n);
  }
  for (Wall& x : w.walls) x.velocity = 0;
  return settled;
}

// After step k of a stage: its record, progress, and a pause point.
StepHook recorder(Bench& b) {
  return [&b](long k) {
    if (k % b.def.output.record_every == 0) b.record();
    b.progress(0, 0, k);
    b.pause(k + 1);
  };
}

}  // namespace

Bench::Bench(const RunDef& d, Specimen& s, const RunCallbacks& c)
    : def(d), sp(s), w(*s.world), box(s.box), cb(c), ref(reference_box(w, box)),
      t_start_(Clock::now()), last_progress_(t_start_), last_t_(t_start_), last_step_(w.step_count) {
  sum.d50 = sp.d50;
}

void Bench::record() const {
  if (cb.record) cb.record({stage, measure_macro(w, box, ref, sp.solid_volume, rate_now, sp.d50, def.material.density)});
}

void Bench::progress(double eps_a, double fraction_done, long stage_steps) {
  if (!cb.progress && !cb.tick) return;
  const auto now = Clock::now();
  if (std::chrono::duration<double>(now - last_progress_).count() < 0.5) return;
  last_progress_ = now;
  if (cb.tick) cb.tick();
  if (!cb.progress) return;
  Progress p;
  p.stage = stage_label(def.stages[stage]);
  p.eps_a = eps_a;
  const Vec3 sig = wall_stresses(w, box);
  p.sigma_ratio = sig[2] > 0 ? sig[0] / sig[2] : 0;
  p.steps_per_s = (w.step_count - last_step_) / std::chrono::duration<double>(now - last_t_).count();
  p.step = stage_steps;
  p.seconds_left = fraction_done > 0 && p.steps_per_s > 0 ? stage_steps * (1 / fraction_done - 1) / p.steps_per_s : -1;
  last_step_ = w.step_count;
  last_t_ = now;
  cb.progress(p);
}

void Bench::fail(const std::string& why) const {
  throw std::runtime_error("stage " + std::to_string(stage) + " (" + stage_label(def.stages[stage]) + "): " + why);
}

double Bench::rate_at(const RateDef& rate, double p) const {
  return rate.strain_rate > 0 ? rate.strain_rate
                              : rate.inertial_number / (sp.d50 * std::sqrt(def.material.density / p));
}

void Bench::pause(long next_step) {
  if (cb.pause && cb.pause(*this, next_step))
    throw RunInterrupted("stopped at step " + std::to_string(w.step_count) + " with a checkpoint");
}

double Bench::consolidation_cap(double p) const {
  return wall_speed_for_rate(w, box, 0, rate_at({0, kConsolidationCapInertial}, p));
}

void run_stage(Bench& b, const CompactionDef& s) {
  long n = b.state.n;
  b.rate_now = b.rate_at(s.rate, s.stress);
  const bool resumed = b.state.begun;
  b.state.begun = true;
  if (!compact_to(b.w, b.box, s.stress, b.rate_now, s.until, s.friction, s.rolling_friction, s.max_steps, n,
                  b.state.saved_params, resumed, recorder(b)))
    b.fail(s.until == CompactionEnd::every_axis ? "the wall stresses did not all reach the target within max_steps"
                                                : "the mean stress did not reach the target within max_steps");
  if (s.void_ratio) {
    const double e = void_ratio(b.w, b.box, b.sp.solid_volume);
    if (e < s.void_ratio->first || e > s.void_ratio->second) {
      char msg[256];
      std::snprintf(msg, sizeof msg, "reached e = %.4f, outside the requested [%.4f, %.4f] (lower the compaction friction for a denser specimen, raise it for a looser one)",
                    e, s.void_ratio->first, s.void_ratio->second);
      b.fail(msg);
    }
  }
  b.rate_now = 0;
}

// Bisection on the compaction friction: each trial compacts a copy of the loose specimen
// to the stress and consolidates it there to the stage's settle criteria (by default 1 %
// of the stress, unbalanced force index 0.02); the looser the more friction. The first two
// trials are the ends of the friction range, the specimen's densest and loosest packings
// at this rate: a relative-density target becomes a void ratio between them. The specimen
// itself stays the loose one until the end; the bisection and the trial in progress are
// in b.state (a checkpoint keeps them).
void run_stage(Bench& b, const PrepareDef& s) {
  StageState& st = b.state;
  PrepareState& p = st.prepare;
  b.rate_now = b.rate_at(s.rate, s.stress);
  const std::pair<double, double> range = s.friction.value_or(std::pair{0.0, b.def.material.friction});
  if (!st.begun) {
    st.begun = true;
    st.speed_cap = b.consolidation_cap(s.stress);
    p.lo = range.first, p.hi = range.second;
  }
  const bool by_dr = s.relative_density.has_value();
  // the target e: known from the start, or once both ends of the range are
  auto target = [&]() { return by_dr ? p.e_hi - *s.relative_density * (p.e_hi - p.e_lo) : s.void_ratio; };
  ConsolidationDef settle;
  settle.stress = s.stress;
  settle.tolerance = s.settle_tolerance;
  settle.max_unbalanced = s.settle_unbalanced;
  settle.max_steps = s.max_steps;
  const StepHook pause_here = [&b, &p](long k) {
    p.k = k + 1;
    b.pause(0);
  };
  // the trial p.mu, from where it stands; returns the void ratio it reaches (the trial's
  // world stays in st.trial)
  auto run_trial = [&]() {
    World& trial = *st.trial;
    if (p.phase == 0) {
      long k = p.k;
      const bool resumed = p.phase_begun;
      p.phase_begun = true;
      if (!compact_to(trial, b.box, s.stress, b.rate_now, s.until, p.mu, s.rolling_friction, s.max_steps, k, p.saved, resumed, pause_here))
        b.fail("a trial compaction did not reach the stress within max_steps");
      p.phase = 1, p.k = 0, p.phase_begun = false;
    }
    long k = p.k;
    const bool resumed = p.phase_begun;
    p.phase_begun = true;
    if (!consolidate_to(trial, b.box, settle, b.def.servo, st.speed_cap, k, p.axes, resumed, pause_here))
      b.fail("a trial consolidation did not settle within max_steps");
    return void_ratio(trial, b.box, b.sp.solid_volume);
  };
  // keeps the trial just run if it is the closest to the target so far (before the target
  // of a relative density is known, the first trial is kept)
  auto keep_if_closest = [&](double e, double mu) {
    const bool known = !by_dr || p.have_hi;
    if (p.best_e < 0 || (known && std::abs(e - target()) < std::abs(p.best_e - target()))) {
      p.best_e = e, p.best_mu = mu;
      st.best = std::move(st.trial);
    }
    p.in_trial = false;
    st.trial.reset();
  };
  // the middle trial's friction: the bracket's middle, or its false position kept off the
  // ends by 5 % of the bracket (so that the bracket always shrinks)
  auto next_friction = [&]() {
    if (s.search == PrepareSearch::bisection || !(p.f_hi > p.f_lo)) return 0.5 * (p.lo + p.hi);
    const double t = std::clamp(-p.f_lo / (p.f_hi - p.f_lo), 0.05, 0.95);
    return p.lo + t * (p.hi - p.lo);
  };
  auto start_trial = [&](int purpose, double mu) {
    p.in_trial = true, p.purpose = purpose, p.mu = mu;
    p.phase = 0, p.k = 0, p.phase_begun = false;
    st.trial = b.w;
  };
  for (;;) {
    if (p.in_trial) {
      const int purpose = p.purpose;
      const double mu = p.mu, e = run_trial();
      if (purpose == 0) p.e_lo = e, p.have_lo = true;
      if (purpose == 1) p.e_hi = e, p.have_hi = true, p.f_lo = p.e_lo - target(), p.f_hi = p.e_hi - target();
      if (purpose == 2) {
        const int moved = e < target() ? -1 : +1;
        (moved < 0 ? p.lo : p.hi) = mu;
        (moved < 0 ? p.f_lo : p.f_hi) = e - target();
        if (moved == p.kept) (moved < 0 ? p.f_hi : p.f_lo) *= 0.5;  // Illinois: the end that stays, nearer
        p.kept = moved;
        ++p.trials;
      }
      keep_if_closest(e, mu);
    } else if (!p.have_lo) {
      start_trial(0, p.lo);
    } else if (!p.have_hi) {
      if (!by_dr && std::abs(p.e_lo - s.void_ratio) <= s.tolerance)
        p.e_hi = p.e_lo, p.have_hi = true;
      else
        start_trial(1, p.hi);
    } else if (std::abs(p.best_e - target()) > s.tolerance && p.trials < s.trials && target() > p.e_lo &&
               target() < p.e_hi) {
      start_trial(2, next_friction());
    } else {
      break;
    }
  }
  const bool measured_hi = by_dr || p.e_hi != p.e_lo;  // the loosest end was run, not taken from the densest
  if (by_dr && !(p.e_hi > p.e_lo)) {
    char msg[320];
    std::snprintf(msg, sizeof msg, "Dr = %.3f has no range to lie in: compaction friction %.3g gives e = %.4f and %.3g gives e = %.4f (a wider friction range, or a rate slow enough for each compaction to end jammed)",
                  *s.relative_density, range.first, p.e_lo, range.second, p.e_hi);
    b.fail(msg);
  }
  if (std::abs(p.best_e - target()) > s.tolerance) {
    char msg[400];
    if (by_dr)
      std::snprintf(msg, sizeof msg, "Dr = %.3f (e0 = %.4f between the densest e = %.4f and the loosest e = %.4f of compaction friction %.3g..%.3g) is not reached within %.4f in e: the closest e = %.4f (friction %.4g) after %d trials",
                    *s.relative_density, target(), p.e_lo, p.e_hi, range.first, range.second, s.tolerance, p.best_e, p.best_mu, p.trials);
    else
      std::snprintf(msg, sizeof msg, "e0 = %.4f is not reached within %.4f: compaction friction %.3g..%.3g gives e = %.4f..%.4f, the closest e = %.4f (friction %.4g) after %d trials",
                    s.void_ratio, s.tolerance, range.first, range.second, p.e_lo, p.e_hi, p.best_e, p.best_mu, p.trials);
    b.fail(msg);
  }
  b.w = *st.best;
  b.sum.prepared_void_ratio = p.best_e;
  b.sum.compaction_friction = p.best_mu;
  if (measured_hi) {
    b.sum.prepared_e_densest = p.e_lo, b.sum.prepared_e_loosest = p.e_hi;
    b.sum.prepared_relative_density = (p.e_hi - p.best_e) / (p.e_hi - p.e_lo);
  }
  b.consolidation_stress = s.stress;
  b.rate_now = 0;
}

void run_stage(Bench& b, const RelaxationDef& s) {
  for (Wall& x : b.w.walls) x.velocity = 0;
  const StepHook after_step = recorder(b);
  b.state.begun = true;
  for (long n = b.state.n;; ++n) {
    if (n % kUnbalancedCheckEvery == 0 && n > 0 && unbalanced_force_index(b.w) < s.max_unbalanced) break;
    if (n >= s.max_steps) b.fail("the unbalanced force index did not fall below the threshold within max_steps");
    b.w.step();
    after_step(n);
  }
}

void run_stage(Bench& b, const ConsolidationDef& s) {
  long n = b.state.n;
  const bool resumed = b.state.begun;
  if (!resumed) {
    b.state.speed_cap = b.consolidation_cap(s.stress);
    if (s.sigma3_boundary == FaceBoundary::membrane && !b.membrane) b.membrane.emplace(b.w, b.box, 2, s.membrane_cell * b.sp.d50);
    if (s.sigma2_boundary == FaceBoundary::membrane && !b.membrane2) b.membrane2.emplace(b.w, b.box, 1, s.membrane_cell * b.sp.d50);
  }
  b.state.begun = true;
  if (!consolidate_to(b.w, b.box, s, b.def.servo, b.state.speed_cap, n, b.state.servo, resumed, recorder(b),
                      {b.membrane ? &*b.membrane : nullptr, b.membrane2 ? &*b.membrane2 : nullptr}))
    b.fail("the wall stresses did not settle within the tolerance within max_steps");
  b.consolidation_stress = s.stress;
}

}  // namespace granlab
