#include "macro.hpp"

#include "micro_measures.hpp"
#include "stress.hpp"

#include <cmath>

namespace granlab {

ReferenceBox reference_box(const World& w, const WallBox& box) {
  ReferenceBox r;
  r.lengths = box_lengths(w, box);
  r.volume = r.lengths.prod();
  return r;
}

double solid_volume(const World& w) {
  double v = 0;
  for (int i = 0; i < w.body_count(); ++i) v += w.templates[w.body_template[i]].volume;
  return v;
}

double void_ratio(const World& w, const WallBox& box, double vs) {
  return (box_lengths(w, box).prod() - vs) / vs;
}

double b_value(const Vec3& sigma) {
  const double s1 = sigma[0], s2 = sigma[1], s3 = sigma[2];
  return std::abs(s1 - s3) > 1e-12 * std::abs(s1 + s3) ? (s2 - s3) / (s1 - s3) : 0.0;
}

void set_wall_stresses(MacroState& m, const Vec3& sigma, double strain_rate, double d50, double density) {
  m.sigma = sigma;
  const double s1 = sigma[0], s3 = sigma[2];
  m.b = b_value(sigma);
  m.sin_phi = s1 + s3 > 0 ? (s1 - s3) / (s1 + s3) : 0.0;
  const double p = sigma.mean();
  m.inertial_number = p > 0 ? std::abs(strain_rate) * d50 * std::sqrt(density / p) : 0.0;
}

MacroState measure_macro(const World& w, const WallBox& box, const ReferenceBox& ref,
                         double vs, double strain_rate, double d50, double density) {
  MacroState m;
  m.step = w.step_count;
  m.time = w.time;
  const Vec3 l = box_lengths(w, box);
  for (int k = 0; k < 3; ++k) m.eps[k] = (ref.lengths[k] - l[k]) / ref.lengths[k];
  const double v = l.prod();
  m.eps_v = (v - ref.volume) / ref.volume;
  set_wall_stresses(m, wall_stresses(w, box), strain_rate, d50, density);
  m.void_ratio = void_ratio(w, box, vs);
  m.zm = mechanical_coordination_number(w);
  m.iuf = unbalanced_force_index(w);
  const ParticleStress ps = particle_stresses(w);
  Mat3 lw = Mat3::Zero();
  for (int i = 0; i < w.body_count(); ++i) {
    lw += ps.sigma[i] * w.templates[w.body_template[i]].volume;
    m.lw_antisym += antisymmetric_axial(ps.sigma[i]).norm();
  }
  lw /= v;
  m.lw_sigma = lw.diagonal();
  if (w.body_count() > 0) m.lw_antisym /= w.body_count();
  return m;
}

const std::vector<std::string>& macro_columns() {
  static const std::vector<std::string> cols = {
      "step", "time", "eps1", "eps2", "eps3", "eps_v", "sigma1", "sigma2", "sigma3", "b",
      "sin_phi", "void_ratio", "Zm", "Iuf", "inertial_number", "lw_sigma1", "lw_sigma2", "lw_sigma3",
      "lw_antisym"};
  return cols;
}

std::vector<double> macro_values(const MacroState& m) {
  return {double(m.step), m.time,     m.eps[0],  m.eps[1],       m.eps[2],
          m.eps_v,        m.sigma[0], m.sigma[1], m.sigma[2],    m.b,
          m.sin_phi,      m.void_ratio, m.zm,     m.iuf,         m.inertial_number,
          m.lw_sigma[0],  m.lw_sigma[1], m.lw_sigma[2], m.lw_antisym};
}

}  // namespace granlab
