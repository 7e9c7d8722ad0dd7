#include "shear.hpp"

#include "../analysis/micro_measures.hpp"
#include "membrane.hpp"
#include "servo.hpp"
#include "stages.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace granlab {

namespace {

double degrees(double radians) { return radians * 180 / std::numbers::pi; }

// Sets the friction of every pair of materials that no wall carries (the grains' pairs).
void set_grain_friction(World& w, double mu) {
  const size_t nm = w.materials.size();
  std::vector<bool> wall(nm, false);
  for (const Wall& x : w.walls) wall[static_cast<size_t>(x.material)] = true;
  for (size_t a = 0; a < nm; ++a)
    for (size_t b = 0; b < nm; ++b)
      if (!wall[a] && !wall[b]) w.pair_params[a * nm + b].friction = mu;
}

// The dilatancy angle is taken over axial strain increments of at least this (0.5 %):
// between single records it is the rattle of the wall readings.
constexpr double kDilatancyBase = 0.005;

}  // namespace

ShearStatistics shear_statistics(const std::vector<MacroState>& rows, double base, double settled) {
  ShearStatistics st;
  double smax = -1, bsum = 0;
  long bn = 0;
  for (const MacroState& m : rows) {
    if (m.sin_phi > smax) smax = m.sin_phi, st.eps_a_at_peak = m.eps[0];
    if (m.eps[0] > settled) bsum += m.b, ++bn;
  }
  st.phi_max_deg = degrees(std::asin(std::clamp(smax, -1.0, 1.0)));
  st.mean_b = bn ? bsum / bn : 0;
  double dmax = -1e9;
  for (size_t i = 0; i < rows.size(); ++i)
    for (size_t j = i + 1; j < rows.size(); ++j)
      if (rows[j].eps[0] - rows[i].eps[0] >= base) {
        dmax = std::max(dmax, (rows[j].eps_v - rows[i].eps_v) / (rows[j].eps[0] - rows[i].eps[0]));
        break;
      }
  st.psi_max_deg = dmax > -1e8 ? degrees(std::asin(std::clamp(dmax / (2 + dmax), -1.0, 1.0))) : 0;
  return st;
}

void run_stage(Bench& bench, const ShearDef& s) {
  World& w = bench.w;
  const WallBox& box = bench.box;
  RunSummary& sum = bench.sum;
  const Specimen& sp = bench.sp;
  StageState& st = bench.state;
  const ServoDef& servo = bench.def.servo;
  const double rho = bench.def.material.density;
  const double b_target = s.b_target();
  if (!st.begun) {
    st.begun = true;
    st.sigma3 = s.sigma3 ? *s.sigma3 : bench.consolidation_stress;
    if (!(st.sigma3 > 0)) bench.fail("needs a consolidation stage before it, or sigma3");
    bench.rate_now = bench.rate_at(s.rate, st.sigma3);
    // a membrane replaces the sigma3 walls; laid on before the reference is taken (its
    // walls keep their positions, so the box and e0 are those of the consolidated specimen)
    if (s.sigma3_boundary == FaceBoundary::membrane) {
      if (!bench.membrane) bench.membrane.emplace(w, box, 2, s.membrane_cell * sp.d50);
      bench.membrane->apply(w, box, st.sigma3);
    }
    // the sigma2 faces' membrane starts at the path's sigma2: the consolidation's stress on
    // the true triaxial paths (sigma1 = sigma3 there), the stage's sigma2 on lateral_stress
    if (s.sigma2_boundary == FaceBoundary::membrane) {
      if (!bench.membrane2) bench.membrane2.emplace(w, box, 1, s.membrane_cell * sp.d50);
      bench.membrane2->apply(w, box, s.path == ShearPath::lateral_stress ? *s.sigma2 : st.sigma3);
    }
    if (s.friction) {
      st.saved_params = w.pair_params;
      set_grain_friction(w, *s.friction);
    }
    bench.ref = reference_box(w, box);
    sum.e0 = void_ratio(w, box, sp.solid_volume);
    // kappa from the contacts as loaded: a Hertz contact stiffens with its overlap, so
    // its stiffness number falls as p^(-2/3), where the time step's fixed stiffness
    // would make it fall as 1 / p
    const double k_contacts = mean_normal_stiffness(w);
    sum.kappa = (k_contacts > 0 ? k_contacts : w.max_contact_stiffness()) / (st.sigma3 * sp.d50);
    for (Vec3& r : w.rotation_accum) r.setZero();
    bench.record();
    if (bench.cb.shear_start) bench.cb.shear_start(w);
    if (bench.cb.frame) bench.cb.frame(w);
    // the servo errors are reported for the targets a servo holds: sigma3 on every path
    // but constant volume (whose lateral walls follow the volume), b on the true
    // triaxial paths
    sum.servo_sigma3 = s.path != ShearPath::constant_volume;
    sum.servo_b = s.true_triaxial();
    sum.constant_volume = s.path == ShearPath::constant_volume;
    st.pressure_integral = st.sigma3;
    for (int k = 1; k < 3; ++k) {
      st.servo[k] = ServoAxis{k, servo.alpha, servo.beta};
      st.servo[k].dashpot_in_gain = servo.dashpot_in_gain;
      st.servo[k].feed_forward = servo.feed_forward;
    }
  }
  const double sigma3 = st.sigma3;
  const double full_rate = bench.rate_now;
  const ReferenceBox& ref = bench.ref;
  if (sum.kappa > 0) sum.wave_transit_strain = full_rate * ref.lengths[0] * std::sqrt(rho / (sum.kappa * sigma3));
  sum.shear_ramp_strain = s.ramp_strain;
  // the servos' speed cap is the full speed's from the start: they answer the ramp, not
  // follow it
  const double v_cap = servo.speed_factor * 0.5 * full_rate * ref.lengths[0];
  // a linear ramp in time over t_ramp = 2 ramp_strain / rate covers ramp_strain
  const double ramp_steps = s.ramp_strain > 0 ? 2 * s.ramp_strain / (full_rate * w.settings.dt) : 0;
  ServoAxis &servo2 = st.servo[1], &servo3 = st.servo[2];
  const int frames = bench.def.output.frames;
  const long every = bench.def.output.record_every;
  auto hold_sigma3 = [&]() {
    if (bench.membrane)
      bench.membrane->apply(w, box, sigma3);
    else
      servo3.update(w, box, sigma3, v_cap);
  };
  auto hold_sigma2 = [&](double sigma2) {
    if (bench.membrane2)
      bench.membrane2->apply(w, box, sigma2);
    else
      servo2.update(w, box, sigma2, v_cap);
  };
  for (long n = st.n;; ++n) {
    const Vec3 l = box_lengths(w, box);
    const double eps1 = (ref.lengths[0] - l[0]) / ref.lengths[0];
    if (eps1 >= s.axial_strain) break;
    if (n >= s.max_steps) break;  // a step budget is a normal end of shearing
    const double rate = static_cast<double>(n + 1) < ramp_steps ? full_rate * static_cast<double>(n + 1) / ramp_steps : full_rate;
    const double v_axial = 0.5 * rate * ref.lengths[0];
    set_axis_speed(w, box, 0, v_axial);
    const Vec3 sig = wall_stresses(w, box);
    switch (s.path) {
      case ShearPath::true_triaxial:
      case ShearPath::triaxial_compression:
      case ShearPath::triaxial_extension:
        hold_sigma3();
        hold_sigma2(sigma3 + b_target * (sig[0] - sigma3));
        break;
      case ShearPath::plane_strain:
        set_axis_speed(w, box, 1, 0);
        hold_sigma3();
        break;
      case ShearPath::lateral_stress:
        hold_sigma2(*s.sigma2);
        hold_sigma3();
        break;
      case ShearPath::constant_volume: {
        // after this step L1' = L1 - 2 v dt; choose L2', L3' so that L1' L2' L3' = V0
        const double dt = w.settings.dt;
        const double l1n = l[0] - 2 * v_axial * dt;
        if (bench.membrane) {
          // the membrane's pressure is servoed on the volume the step is heading for
          const double err = l1n * l[1] * l[2] / ref.volume - 1;
          const double gain = s.volume_gain * w.max_contact_stiffness() / sp.d50;
          st.pressure_integral += s.volume_integral * gain * err;
          double p = st.pressure_integral + gain * err;
          if (p < 0) st.pressure_integral = -gain * err, p = 0;  // a membrane cannot pull
          if (s.plane_strain)
            set_axis_speed(w, box, 1, 0);
          else
            servo2.update(w, box, p, v_cap);
          bench.membrane->apply(w, box, p);
        } else if (s.plane_strain) {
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
    st.sig_sum += sig_step;
    ++st.sig_count;
    if (sum.servo_sigma3 && (ref.lengths[0] - box_lengths(w, box)[0]) / ref.lengths[0] > kSettledStrain) {
      sum.max_sigma3_error_step = std::max(sum.max_sigma3_error_step, std::abs(sig_step[2] / sigma3 - 1));
      if (sum.servo_b && std::abs(sig_step[0] - sig_step[2]) > 0)
        sum.max_b_error_step = std::max(sum.max_b_error_step, std::abs(b_value(sig_step) - b_target));
    }
    if (n % every == 0) {
      MacroState m = measure_macro(w, box, ref, sp.solid_volume, rate, sp.d50, rho);
      set_wall_stresses(m, st.sig_sum / st.sig_count, rate, sp.d50, rho);
      st.sig_sum.setZero();
      st.sig_count = 0;
      if (bench.cb.record) bench.cb.record({bench.stage, m});
      st.rows.push_back(m);
      st.i_sum += m.inertial_number;
      ++st.i_count;
      if (sum.constant_volume && m.eps[0] > kSettledStrain)
        sum.max_volume_error = std::max(sum.max_volume_error, std::abs(m.eps_v));
      if (sum.servo_sigma3 && m.eps[0] > kSettledStrain) {
        sum.max_sigma3_error = std::max(sum.max_sigma3_error, std::abs(m.sigma[2] / sigma3 - 1));
        if (sum.servo_b) sum.max_b_error = std::max(sum.max_b_error, std::abs(m.b - b_target));
      }
    }
    if (frames > 0 && eps1 >= s.axial_strain * st.next_frame / frames) {
      if (bench.cb.frame) bench.cb.frame(w);
      ++st.next_frame;
    }
    bench.progress(eps1, eps1 / s.axial_strain, n);
    bench.pause(n + 1);
  }
  for (Wall& x : w.walls) x.velocity = 0;
  if (s.friction) w.pair_params = st.saved_params;
  MacroState last = measure_macro(w, box, ref, sp.solid_volume, full_rate, sp.d50, rho);
  if (st.sig_count > 0) set_wall_stresses(last, st.sig_sum / st.sig_count, full_rate, sp.d50, rho);
  st.rows.push_back(last);
  if (bench.cb.frame && st.next_frame <= frames) bench.cb.frame(w);
  const ShearStatistics stats = shear_statistics(st.rows, kDilatancyBase, kSettledStrain);
  sum.phi_max_deg = stats.phi_max_deg;
  sum.eps_a_at_peak = stats.eps_a_at_peak;
  sum.psi_max_deg = stats.psi_max_deg;
  sum.mean_b = stats.mean_b;
  sum.inertial_number = st.i_count ? st.i_sum / st.i_count : 0;
  bench.rate_now = 0;
}

}  // namespace granlab
