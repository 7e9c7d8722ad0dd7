#include "lab.hpp"

#include "../analysis/hdf5_output.hpp"
#include "../analysis/micro_measures.hpp"
#include "../clumps/scale.hpp"
#include "membrane.hpp"
#include "output_folder.hpp"
#include "servo.hpp"
#include "specimen.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>

namespace granlab {

namespace fs = std::filesystem;

namespace {

// Grain sizes: the grading is percent finer BY MASS (a sieve curve); sizes are drawn by
// number, n(d) proportional to the mass density over d^3, on a fine grid of each segment.
class GradingSampler {
 public:
  explicit GradingSampler(const std::vector<std::pair<double, double>>& g) {
    for (size_t s = 0; s + 1 < g.size(); ++s) {
      const double d0 = g[s].first, d1 = g[s + 1].first;
      const double mass = (g[s + 1].second - g[s].second) / 100;
      const int k = 64;
      for (int i = 0; i < k; ++i) {
        const double d = d0 + (i + 0.5) * (d1 - d0) / k;
        sizes_.push_back(d);
        widths_.push_back((d1 - d0) / k);
        weights_.push_back(mass / k / (d * d * d));
      }
    }
    double total = 0;
    for (double& w : weights_) total += w;
    double acc = 0;
    for (double w : weights_) cdf_.push_back(acc += w / total);
    double half = 0;
    for (size_t s = 0; s + 1 < g.size(); ++s)
      if (g[s].second <= 50 && g[s + 1].second >= 50 && g[s + 1].second > g[s].second) {
        half = g[s].first + (50 - g[s].second) / (g[s + 1].second - g[s].second) * (g[s + 1].first - g[s].first);
        break;
      }
    d50_ = half;
  }
  double draw(Rng& rng) const {
    const double u = rng.uniform();
    const size_t i = std::lower_bound(cdf_.begin(), cdf_.end(), u) - cdf_.begin();
    const size_t j = std::min(i, sizes_.size() - 1);
    return sizes_[j] + (rng.uniform() - 0.5) * widths_[j];  // uniform within the bin
  }
  double d50() const { return d50_; }

 private:
  std::vector<double> sizes_, widths_, weights_, cdf_;
  double d50_ = 0;
};

using Clock = std::chrono::steady_clock;

// Walls in at `rate` until the mean wall stress passes `stress`, with the interparticle
// friction set to `friction` and the rolling friction to `rolling` meanwhile (restored
// after). False if the budget ran out.
bool compact_to(World& w, const WallBox& box, double stress, double rate, std::optional<double> friction,
                std::optional<double> rolling, long max_steps, long& n, const std::function<void(long)>& after_step) {
  const std::vector<ContactParams> saved = w.pair_params;
  for (ContactParams& p : w.pair_params) {
    if (friction) p.friction = *friction;
    // only where the pair has rolling resistance: a pair without it has no rolling history
    if (rolling && p.rolling_friction > 0) p.rolling_friction = *rolling;
  }
  bool reached = false;
  for (;; ++n) {
    if (wall_stresses(w, box).mean() >= stress) {
      reached = true;
      break;
    }
    if (n >= max_steps) break;
    for (int k = 0; k < 3; ++k) set_axis_speed(w, box, k, wall_speed_for_rate(w, box, k, rate));
    w.step();
    if (after_step) after_step(n);
  }
  for (Wall& x : w.walls) x.velocity = 0;
  w.pair_params = saved;
  return reached;
}

// Servo on all six walls until every wall stress is within `tol` of `stress` and the
// unbalanced force index is below `max_unbalanced`. False if the budget ran out.
bool consolidate_to(World& w, const WallBox& box, double stress, double cap, double alpha, double beta,
                    bool dashpot_in_gain, bool feed_forward, double tol, double max_unbalanced, long max_steps, long& n,
                    const std::function<void(long)>& after_step) {
  ServoAxis servo[3] = {{0, alpha, beta}, {1, alpha, beta}, {2, alpha, beta}};
  for (ServoAxis& a : servo) a.dashpot_in_gain = dashpot_in_gain, a.feed_forward = feed_forward;
  bool settled = false;
  for (;; ++n) {
    const Vec3 sig = wall_stresses(w, box);
    bool within = true;
    for (int k = 0; k < 3; ++k) within = within && std::abs(sig[k] / stress - 1) < tol;
    if (within && n % 20 == 0 && unbalanced_force_index(w) < max_unbalanced) {
      settled = true;
      break;
    }
    if (n >= max_steps) break;
    for (ServoAxis& a : servo) a.update(w, box, stress, cap);
    w.step();
    if (after_step) after_step(n);
  }
  for (Wall& x : w.walls) x.velocity = 0;
  return settled;
}

}  // namespace

Specimen build_specimen(const RunDef& def) {
  Specimen sp;
  sp.world = std::make_unique<World>();
  World& w = *sp.world;
  const int mat = w.add_material(def.material);
  const int wall = w.add_material(def.wall_material);
  const SpecimenDef& s = def.specimen;
  Rng rng(s.seed);
  const GradingSampler grading(s.grading);
  sp.d50 = grading.d50();
  LooseSpecimenDef loose;
  loose.bodies = s.particles;
  loose.material = mat;
  loose.wall_material = wall;
  loose.spacing_factor = s.spacing;
  loose.aspect = s.aspect;
  loose.seed = s.seed + 7919;
  for (int i = 0; i < s.particles; ++i) {
    double u = rng.uniform(), acc = 0;
    size_t pick = s.mix.size() - 1;
    for (size_t k = 0; k < s.mix.size(); ++k)
      if (u < (acc += s.mix[k].fraction)) {
        pick = k;
        break;
      }
    const ClumpTemplate* shape = nullptr;
    for (const auto& [name, t] : s.templates)
      if (name == s.mix[pick].name) shape = &t;
    const double d = grading.draw(rng);
    loose.body_templates.push_back(
        w.add_template(scale_template(*shape, d / shape->equivalent_diameter, shape->name)));
  }
  add_loose_specimen(w, loose);
  w.settings = def.settings;
  w.settings.dt = def.time_step_seconds > 0 ? def.time_step_seconds : w.critical_time_step(def.time_step_fraction);
  w.finalize();
  sp.box = find_wall_box(w);
  sp.solid_volume = solid_volume(w);
  return sp;
}

RunSummary run_stages(const RunDef& def, Specimen& sp, const RunCallbacks& cb) {
  World& w = *sp.world;
  const WallBox& box = sp.box;
  const double rho = def.material.density;
  ReferenceBox ref = reference_box(w, box);
  RunSummary sum;
  sum.d50 = sp.d50;
  const auto t_start = Clock::now();
  auto last_progress = Clock::now();
  double rate_now = 0;
  int stage_index = 0;
  auto record = [&]() {
    if (cb.record) cb.record({stage_index, measure_macro(w, box, ref, sp.solid_volume, rate_now, sp.d50, rho)});
  };
  auto rate_for = [&](const StageDef& s, double p) {
    return s.strain_rate > 0 ? s.strain_rate : s.inertial_number / (sp.d50 * std::sqrt(rho / p));
  };
  uint64_t last_step = w.step_count;
  Clock::time_point last_t = t_start;
  auto progress = [&](const StageDef& s, double eps_a, double fraction_done, long stage_steps) {
    if (!cb.progress) return;
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_progress).count() < 0.5) return;
    last_progress = now;
    Progress p;
    p.stage = s.label;
    p.eps_a = eps_a;
    const Vec3 sig = wall_stresses(w, box);
    p.sigma_ratio = sig[2] > 0 ? sig[0] / sig[2] : 0;
    p.steps_per_s = (w.step_count - last_step) / std::chrono::duration<double>(now - last_t).count();
    p.step = stage_steps;
    p.seconds_left = fraction_done > 0 && p.steps_per_s > 0 ? stage_steps * (1 / fraction_done - 1) / p.steps_per_s : -1;
    last_step = w.step_count;
    last_t = now;
    cb.progress(p);
  };
  auto fail = [&](const StageDef& s, const std::string& why) {
    throw std::runtime_error("stage " + std::to_string(stage_index) + " (" + s.label + "): " + why);
  };
  const double kn = w.max_contact_stiffness();
  double consolidation_stress = 0;
  const long every = def.output.record_every;

  for (stage_index = 0; stage_index < static_cast<int>(def.stages.size()); ++stage_index) {
    const StageDef& s = def.stages[stage_index];
    long n = 0;
    if (s.type != StageType::shear) record();  // the shear stage records after its new reference
    auto each_step = [&](long k) {
      if (k % every == 0) record();
      progress(s, 0, 0, k);
    };
    if (s.type == StageType::compaction) {
      rate_now = rate_for(s, s.stress);
      if (!compact_to(w, box, s.stress, rate_now, s.friction, s.rolling_friction, s.max_steps, n, each_step))
        fail(s, "the mean stress did not reach the target within max_steps");
      if (s.void_ratio) {
        const double e = void_ratio(w, box, sp.solid_volume);
        if (e < s.void_ratio->first || e > s.void_ratio->second) {
          char msg[256];
          std::snprintf(msg, sizeof msg, "reached e = %.4f, outside the requested [%.4f, %.4f] (lower the compaction friction for a denser specimen, raise it for a looser one)",
                        e, s.void_ratio->first, s.void_ratio->second);
          fail(s, msg);
        }
      }
      rate_now = 0;
    } else if (s.type == StageType::prepare) {
      // bisection on the compaction friction: each trial compacts a copy of the loose
      // specimen to the stress and consolidates it there; looser with more friction
      const World loose = w;
      rate_now = rate_for(s, s.stress);
      const double cap = wall_speed_for_rate(w, box, 0, 1e-3 / (sp.d50 * std::sqrt(rho / s.stress)));
      World trial, best;
      double best_e = -1, best_mu = 0;
      auto attempt = [&](double mu) {
        trial = loose;
        long k = 0;
        if (!compact_to(trial, box, s.stress, rate_now, mu, s.rolling_friction, s.max_steps, k, {}))
          fail(s, "a trial compaction did not reach the stress within max_steps");
        k = 0;
        if (!consolidate_to(trial, box, s.stress, cap, 0.2, 0, def.servo.dashpot_in_gain, def.servo.feed_forward, 0.01, 0.02, s.max_steps, k, {}))
          fail(s, "a trial consolidation did not settle within max_steps");
        const double e = void_ratio(trial, box, sp.solid_volume);
        if (best_e < 0 || std::abs(e - s.target_void_ratio) < std::abs(best_e - s.target_void_ratio)) {
          best_e = e, best_mu = mu;
          best = trial;
        }
        return e;
      };
      double lo = s.friction_range.first, hi = s.friction_range.second;
      const double e_lo = attempt(lo);
      const double e_hi = std::abs(e_lo - s.target_void_ratio) <= s.void_ratio_tolerance ? e_lo : attempt(hi);
      int trials = 2;
      while (std::abs(best_e - s.target_void_ratio) > s.void_ratio_tolerance && trials < s.trials &&
             s.target_void_ratio > e_lo && s.target_void_ratio < e_hi) {
        const double mid = 0.5 * (lo + hi);
        (attempt(mid) < s.target_void_ratio ? lo : hi) = mid;
        ++trials;
      }
      if (std::abs(best_e - s.target_void_ratio) > s.void_ratio_tolerance) {
        char msg[320];
        std::snprintf(msg, sizeof msg, "e0 = %.4f is not reached within %.4f: compaction friction %.3g..%.3g gives e = %.4f..%.4f, the closest e = %.4f (friction %.4g) after %d trials",
                      s.target_void_ratio, s.void_ratio_tolerance, s.friction_range.first, s.friction_range.second, e_lo, e_hi, best_e, best_mu, trials);
        fail(s, msg);
      }
      w = best;
      sum.prepared_void_ratio = best_e;
      sum.compaction_friction = best_mu;
      consolidation_stress = s.stress;
      rate_now = 0;
    } else if (s.type == StageType::relaxation) {
      for (Wall& x : w.walls) x.velocity = 0;
      for (;; ++n) {
        if (n % 20 == 0 && n > 0 && unbalanced_force_index(w) < s.max_unbalanced) break;
        if (n >= s.max_steps) fail(s, "the unbalanced force index did not fall below the threshold within max_steps");
        w.step();
        if (n % every == 0) record();
        progress(s, 0, 0, n);
      }
    } else if (s.type == StageType::consolidation) {
      const double cap = wall_speed_for_rate(w, box, 0, 1e-3 / (sp.d50 * std::sqrt(rho / s.stress)));
      if (!consolidate_to(w, box, s.stress, cap, s.servo_alpha, s.servo_beta, def.servo.dashpot_in_gain, def.servo.feed_forward, s.tolerance, s.max_unbalanced,
                          s.max_steps, n, each_step))
        fail(s, "the wall stresses did not settle within the tolerance within max_steps");
      consolidation_stress = s.stress;
    } else {
      const double sigma3 = s.sigma3 ? *s.sigma3 : consolidation_stress;
      if (!(sigma3 > 0)) fail(s, "needs a consolidation stage before it, or sigma3");
      rate_now = rate_for(s, sigma3);
      // a membrane replaces the sigma3 walls; laid on before the reference is taken (its
      // walls keep their positions, so the box and e0 are those of the consolidated specimen)
      std::optional<PressureMembrane> membrane;
      if (s.membrane) {
        membrane.emplace(w, box, 2, s.membrane_cell * sp.d50);
        membrane->apply(w, box, sigma3);
      }
      ref = reference_box(w, box);
      sum.e0 = void_ratio(w, box, sp.solid_volume);
      sum.kappa = kn / (sigma3 * sp.d50);
      for (Vec3& r : w.rotation_accum) r.setZero();
      record();
      if (cb.shear_start) cb.shear_start(w);
      if (cb.frame) cb.frame(w);
      // the servo errors are reported for the targets a servo holds: sigma3 on every path
      // but constant volume (whose lateral walls follow the volume), b on the true
      // triaxial path (its named cases b = 0 and 1 included)
      sum.servo_sigma3 = s.path != ShearPath::constant_volume;
      sum.servo_b = s.path == ShearPath::true_triaxial;
      const double v_axial = 0.5 * rate_now * ref.lengths[0];
      const double v_cap = def.servo.speed_factor * v_axial;
      ServoAxis servo2{1, def.servo.alpha, def.servo.beta}, servo3{2, def.servo.alpha, def.servo.beta};
      servo2.dashpot_in_gain = servo3.dashpot_in_gain = def.servo.dashpot_in_gain;
      servo2.feed_forward = servo3.feed_forward = def.servo.feed_forward;
      const int frames = def.output.frames;
      int next_frame = 1;
      double i_sum = 0;
      long i_count = 0;
      std::vector<MacroState> shear;
      auto hold_sigma3 = [&]() {
        if (membrane)
          membrane->apply(w, box, sigma3);
        else
          servo3.update(w, box, sigma3, v_cap);
      };
      Vec3 sig_sum = Vec3::Zero();  // wall stresses summed over the steps since the last record
      long sig_count = 0;
      for (;; ++n) {
        const Vec3 l = box_lengths(w, box);
        const double eps1 = (ref.lengths[0] - l[0]) / ref.lengths[0];
        if (eps1 >= s.axial_strain) break;
        if (n >= s.max_steps) break;  // a step budget is a normal end of shearing
        set_axis_speed(w, box, 0, v_axial);
        const Vec3 sig = wall_stresses(w, box);
        switch (s.path) {
          case ShearPath::true_triaxial:
            hold_sigma3();
            servo2.update(w, box, sigma3 + s.b * (sig[0] - sigma3), v_cap);
            break;
          case ShearPath::plane_strain:
            set_axis_speed(w, box, 1, 0);
            hold_sigma3();
            break;
          case ShearPath::lateral_stress:
            servo2.update(w, box, *s.sigma2, v_cap);
            hold_sigma3();
            break;
          case ShearPath::constant_volume: {
            // after this step L1' = L1 - 2 v dt; choose L2', L3' so that L1' L2' L3' = V0
            const double dt = w.settings.dt;
            const double l1n = l[0] - 2 * v_axial * dt;
            if (s.plane_strain) {
              set_axis_speed(w, box, 1, 0);
              const double l3n = ref.volume / (l1n * l[1]);
              set_axis_speed(w, box, 2, 0.5 * (l[2] - l3n) / dt);
            } else {
              const double f = std::sqrt(ref.volume / (l1n * ref.lengths[1] * ref.lengths[2]));
              set_axis_speed(w, box, 1, 0.5 * (l[1] - f * ref.lengths[1]) / dt);
              set_axis_speed(w, box, 2, 0.5 * (l[2] - f * ref.lengths[2]) / dt);
            }
            break;
          }
        }
        w.step();
        // a record's wall stresses are their means over the steps since the record before
        // it (about 0.04 % of axial strain in the examples), as a load cell averages over
        // its sampling time; a single step's reading holds the rattle of single contacts
        const Vec3 sig_step = wall_stresses(w, box);
        sig_sum += sig_step;
        ++sig_count;
        if (sum.servo_sigma3 && (ref.lengths[0] - box_lengths(w, box)[0]) / ref.lengths[0] > 0.005) {
          sum.max_sigma3_error_step = std::max(sum.max_sigma3_error_step, std::abs(sig_step[2] / sigma3 - 1));
          if (sum.servo_b && std::abs(sig_step[0] - sig_step[2]) > 0)
            sum.max_b_error_step = std::max(sum.max_b_error_step, std::abs(b_value(sig_step) - s.b));
        }
        if (n % every == 0) {
          MacroState m = measure_macro(w, box, ref, sp.solid_volume, rate_now, sp.d50, rho);
          set_wall_stresses(m, sig_sum / sig_count, rate_now, sp.d50, rho);
          sig_sum.setZero();
          sig_count = 0;
          if (cb.record) cb.record({stage_index, m});
          shear.push_back(m);
          i_sum += m.inertial_number;
          ++i_count;
          if (sum.servo_sigma3 && m.eps[0] > 0.005) {
            sum.max_sigma3_error = std::max(sum.max_sigma3_error, std::abs(m.sigma[2] / sigma3 - 1));
            if (sum.servo_b) sum.max_b_error = std::max(sum.max_b_error, std::abs(m.b - s.b));
          }
        }
        if (frames > 0 && eps1 >= s.axial_strain * next_frame / frames) {
          if (cb.frame) cb.frame(w);
          ++next_frame;
        }
        progress(s, eps1, eps1 / s.axial_strain, n);
      }
      for (Wall& x : w.walls) x.velocity = 0;
      MacroState last = measure_macro(w, box, ref, sp.solid_volume, rate_now, sp.d50, rho);
      if (sig_count > 0) set_wall_stresses(last, sig_sum / sig_count, rate_now, sp.d50, rho);
      shear.push_back(last);
      if (cb.frame && next_frame <= frames) cb.frame(w);
      // summary of the shearing
      double smax = -1, bsum = 0;
      long bn = 0;
      for (const MacroState& m : shear) {
        if (m.sin_phi > smax) smax = m.sin_phi, sum.eps_a_at_peak = m.eps[0];
        if (m.eps[0] > 0.005) bsum += m.b, ++bn;
      }
      sum.phi_max_deg = std::asin(std::clamp(smax, -1.0, 1.0)) * 180 / std::numbers::pi;
      sum.mean_b = bn ? bsum / bn : 0;
      double dmax = -1e9;
      for (size_t i = 0; i < shear.size(); ++i)
        for (size_t j = i + 1; j < shear.size(); ++j)
          if (shear[j].eps[0] - shear[i].eps[0] >= 0.005) {
            dmax = std::max(dmax, (shear[j].eps_v - shear[i].eps_v) / (shear[j].eps[0] - shear[i].eps[0]));
            break;
          }
      sum.psi_max_deg = dmax > -1e8 ? std::asin(std::clamp(dmax / (2 + dmax), -1.0, 1.0)) * 180 / std::numbers::pi : 0;
      sum.inertial_number = i_count ? i_sum / i_count : 0;
      rate_now = 0;
    }
    record();
  }
  sum.final_void_ratio = void_ratio(w, box, sp.solid_volume);
  sum.steps = static_cast<long>(w.step_count);
  sum.wall_seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  sum.phases = w.timers;
  return sum;
}

RunSummary run_to_folder(const RunDef& def, const Json& config, const std::string& dir,
                         const std::function<void(const Progress&)>& progress) {
  const fs::path final_dir = output_path(dir);
  const fs::path partial = begin_output(final_dir, "run");
  std::ofstream(partial / "config.json") << config.dump(2) << '\n';
  std::vector<std::vector<double>> rows;
  std::vector<int> stages;
  std::FILE* csv = std::fopen((partial / "macro.csv").c_str(), "w");
  if (!csv) throw std::runtime_error("cannot write " + (partial / "macro.csv").string());
  std::fputs("step,time,stage", csv);
  for (size_t c = 2; c < macro_columns().size(); ++c) std::fprintf(csv, ",%s", macro_columns()[c].c_str());
  std::fputc('\n', csv);
  RunSummary sum;
  try {
    ResultsFile h5((partial / "results.h5").string(), config.dump(), GRANLAB_VERSION);
    Specimen sp = build_specimen(def);
    RunCallbacks cb;
    cb.record = [&](const MacroRow& r) {
      const std::vector<double> v = macro_values(r.state);
      std::string label = def.stages[r.stage].label;
      std::replace(label.begin(), label.end(), ' ', '_');
      std::fprintf(csv, "%llu,%.10g,%s", static_cast<unsigned long long>(v[0]), v[1], label.c_str());
      for (size_t c = 2; c < v.size(); ++c) std::fprintf(csv, ",%.10g", v[c]);
      std::fputc('\n', csv);
      rows.push_back(v);
      stages.push_back(r.stage);
    };
    cb.frame = [&](const World& w) { h5.write_frame(w); };
    cb.shear_start = [&](const World& w) { h5.write_shear_start(w); };
    cb.progress = progress;
    sum = run_stages(def, sp, cb);
    h5.write_macro(macro_columns(), rows, stages);
    h5.write_xdmf((partial / "results.xmf").string(), "results.h5");
    h5.close();
  } catch (...) {
    std::fclose(csv);
    fail_output(partial, final_dir);
    throw;
  }
  std::fclose(csv);
  Json s = {{"e0", sum.e0},
            {"phi_max_deg", sum.phi_max_deg},
            {"eps_a_at_peak", sum.eps_a_at_peak},
            {"psi_max_deg", sum.psi_max_deg},
            {"final_void_ratio", sum.final_void_ratio},
            {"steps", sum.steps},
            {"wall_seconds", sum.wall_seconds},
            {"inertial_number", sum.inertial_number},
            {"kappa", sum.kappa},
            {"mean_b", sum.mean_b},
            {"max_sigma3_error", sum.servo_sigma3 ? Json(sum.max_sigma3_error) : Json(nullptr)},
            {"max_b_error", sum.servo_b ? Json(sum.max_b_error) : Json(nullptr)},
            {"max_sigma3_error_step", sum.servo_sigma3 ? Json(sum.max_sigma3_error_step) : Json(nullptr)},
            {"max_b_error_step", sum.servo_b ? Json(sum.max_b_error_step) : Json(nullptr)},
            {"d50", sum.d50},
            {"prepared_void_ratio", sum.prepared_void_ratio},
            {"compaction_friction", sum.compaction_friction},
            // where the time went: the step's phases, and the rest (servo, records,
            // frames with their Voronoi cells, preparation trials' copies)
            {"phase_seconds", {{"neighbours", sum.phases.neighbours},
                               {"forces", sum.phases.forces},
                               {"bodies", sum.phases.bodies},
                               {"other", sum.wall_seconds - sum.phases.neighbours - sum.phases.forces - sum.phases.bodies}}},
            {"version", GRANLAB_VERSION}};
  std::ofstream(partial / "summary.json") << s.dump(2) << '\n';
  write_manifest(partial);
  commit_output(partial, final_dir);
  return sum;
}

}  // namespace granlab
