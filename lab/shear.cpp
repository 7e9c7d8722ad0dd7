#include "shear.hpp"

#include "membrane.hpp"
#include "servo.hpp"
#include "stages.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace granlab {

namespace {

double degrees(double radians) { return radians * 180 / std::numbers::pi; }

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
  const ServoDef& servo = bench.def.servo;
  const double rho = bench.def.material.density;
  const double sigma3 = s.sigma3 ? *s.sigma3 : bench.consolidation_stress;
  if (!(sigma3 > 0)) bench.fail("needs a consolidation stage before it, or sigma3");
  const double rate = bench.rate_now = bench.rate_at(s.rate, sigma3);
  const double b_target = s.b_target();
  // a membrane replaces the sigma3 walls; laid on before the reference is taken (its
  // walls keep their positions, so the box and e0 are those of the consolidated specimen)
  std::optional<PressureMembrane> membrane;
  if (s.sigma3_boundary == Sigma3Boundary::membrane) {
    membrane.emplace(w, box, 2, s.membrane_cell * sp.d50);
    membrane->apply(w, box, sigma3);
  }
  const ReferenceBox& ref = bench.ref = reference_box(w, box);
  sum.e0 = void_ratio(w, box, sp.solid_volume);
  sum.kappa = w.max_contact_stiffness() / (sigma3 * sp.d50);
  for (Vec3& r : w.rotation_accum) r.setZero();
  bench.record();
  if (bench.cb.shear_start) bench.cb.shear_start(w);
  if (bench.cb.frame) bench.cb.frame(w);
  // the servo errors are reported for the targets a servo holds: sigma3 on every path
  // but constant volume (whose lateral walls follow the volume), b on the true
  // triaxial paths
  sum.servo_sigma3 = s.path != ShearPath::constant_volume;
  sum.servo_b = s.true_triaxial();
  const double v_axial = 0.5 * rate * ref.lengths[0];
  const double v_cap = servo.speed_factor * v_axial;
  ServoAxis servo2{1, servo.alpha, servo.beta}, servo3{2, servo.alpha, servo.beta};
  servo2.dashpot_in_gain = servo3.dashpot_in_gain = servo.dashpot_in_gain;
  servo2.feed_forward = servo3.feed_forward = servo.feed_forward;
  const int frames = bench.def.output.frames;
  const long every = bench.def.output.record_every;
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
  for (long n = 0;; ++n) {
    const Vec3 l = box_lengths(w, box);
    const double eps1 = (ref.lengths[0] - l[0]) / ref.lengths[0];
    if (eps1 >= s.axial_strain) break;
    if (n >= s.max_steps) break;  // a step budget is a normal end of shearing
    set_axis_speed(w, box, 0, v_axial);
    const Vec3 sig = wall_stresses(w, box);
    switch (s.path) {
      case ShearPath::true_triaxial:
      case ShearPath::triaxial_compression:
      case ShearPath::triaxial_extension:
        hold_sigma3();
        servo2.update(w, box, sigma3 + b_target * (sig[0] - sigma3), v_cap);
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
    if (sum.servo_sigma3 && (ref.lengths[0] - box_lengths(w, box)[0]) / ref.lengths[0] > kSettledStrain) {
      sum.max_sigma3_error_step = std::max(sum.max_sigma3_error_step, std::abs(sig_step[2] / sigma3 - 1));
      if (sum.servo_b && std::abs(sig_step[0] - sig_step[2]) > 0)
        sum.max_b_error_step = std::max(sum.max_b_error_step, std::abs(b_value(sig_step) - b_target));
    }
    if (n % every == 0) {
      MacroState m = measure_macro(w, box, ref, sp.solid_volume, rate, sp.d50, rho);
      set_wall_stresses(m, sig_sum / sig_count, rate, sp.d50, rho);
      sig_sum.setZero();
      sig_count = 0;
      if (bench.cb.record) bench.cb.record({bench.stage, m});
      shear.push_back(m);
      i_sum += m.inertial_number;
      ++i_count;
      if (sum.servo_sigma3 && m.eps[0] > kSettledStrain) {
        sum.max_sigma3_error = std::max(sum.max_sigma3_error, std::abs(m.sigma[2] / sigma3 - 1));
        if (sum.servo_b) sum.max_b_error = std::max(sum.max_b_error, std::abs(m.b - b_target));
      }
    }
    if (frames > 0 && eps1 >= s.axial_strain * next_frame / frames) {
      if (bench.cb.frame) bench.cb.frame(w);
      ++next_frame;
    }
    bench.progress(eps1, eps1 / s.axial_strain, n);
  }
  for (Wall& x : w.walls) x.velocity = 0;
  MacroState last = measure_macro(w, box, ref, sp.solid_volume, rate, sp.d50, rho);
  if (sig_count > 0) set_wall_stresses(last, sig_sum / sig_count, rate, sp.d50, rho);
  shear.push_back(last);
  if (bench.cb.frame && next_frame <= frames) bench.cb.frame(w);
  const ShearStatistics st = shear_statistics(shear, kDilatancyBase, kSettledStrain);
  sum.phi_max_deg = st.phi_max_deg;
  sum.eps_a_at_peak = st.eps_a_at_peak;
  sum.psi_max_deg = st.psi_max_deg;
  sum.mean_b = st.mean_b;
  sum.inertial_number = i_count ? i_sum / i_count : 0;
  bench.rate_now = 0;
}

}  // namespace granlab
