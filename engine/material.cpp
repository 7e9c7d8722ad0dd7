#include "material.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace granlab {

namespace {

// Mean of a property over the sides that are not rigid (both rigid: the plain mean).
double mean_over_deformable(const Material& a, const Material& b, double va, double vb) {
  if (a.rigid && !b.rigid) return vb;
  if (b.rigid && !a.rigid) return va;
  return 0.5 * (va + vb);
}

double harmonic_over_deformable(const Material& a, const Material& b, double va, double vb) {
  if (a.rigid && !b.rigid) return vb;
  if (b.rigid && !a.rigid) return va;
  return va + vb > 0 ? 2 * va * vb / (va + vb) : 0.0;
}

}  // namespace

ContactParams pair_params(const Material& a, const Material& b) {
  if (a.model != b.model)
    throw std::invalid_argument("materials '" + a.name + "' and '" + b.name +
                                "' use different contact laws and cannot touch");
  ContactParams p;
  p.model = a.model;
  p.friction = std::min(a.friction, b.friction);
  p.tension_cutoff = a.tension_cutoff && b.tension_cutoff;
  p.rolling_friction = std::min(a.rolling_friction, b.rolling_friction);
  if (p.rolling_friction > 0) p.rolling_stiffness = 0.5 * (a.rolling_stiffness + b.rolling_stiffness);
  p.damping_ratio = mean_over_deformable(a, b, a.damping_ratio, b.damping_ratio);
  p.tangential_damping_ratio =
      mean_over_deformable(a, b, a.tangential_damping_ratio, b.tangential_damping_ratio);
  if (p.model == ContactModel::linear) {
    p.kn = harmonic_over_deformable(a, b, a.kn, b.kn);
    p.ks = harmonic_over_deformable(a, b, a.ks, b.ks);
  } else {
    auto compliance = [](const Material& m) {
      return m.rigid ? 0.0 : (1 - m.poisson * m.poisson) / m.young;
    };
    auto shear_compliance = [](const Material& m) {
      return m.rigid ? 0.0 : 2 * (2 - m.poisson) * (1 + m.poisson) / m.young;
    };
    const double cn = compliance(a) + compliance(b);
    const double ct = shear_compliance(a) + shear_compliance(b);
    if (!(cn > 0) || !(ct > 0))
      throw std::invalid_argument("a Hertz-Mindlin contact between two rigid materials ('" +
                                  a.name + "', '" + b.name + "') has no stiffness");
    p.e_star = 1 / cn;
    p.g_star = 1 / ct;
    p.restitution = mean_over_deformable(a, b, a.restitution, b.restitution);
    p.hertz_tangential_damping = (a.rigid || a.tangential_damping) && (b.rigid || b.tangential_damping);
    p.beta_n = hertz_beta_for_restitution(p.restitution, p.tension_cutoff);
  }
  return p;
}

double hertz_restitution(double beta, bool tension_cutoff) {
  // x'' = -(x^{3/2} + c x^{1/4} x'), x(0) = 0, x'(0) = 1, until x returns to 0.
  const double c = beta * std::sqrt(1.5);
  auto accel = [&](double x, double v) {
    const double xp = std::max(x, 0.0);
    double f = xp * std::sqrt(xp) + c * std::sqrt(std::sqrt(xp)) * v;
    if (tension_cutoff) f = std::max(f, 0.0);
    return -f;
  };
  const double h = 5e-5;
  double x = 0, v = 1;
  for (int step = 0; step < 10000000; ++step) {
    const double k1x = v, k1v = accel(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = accel(x + h * k3x, v + h * k3v);
    const double xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (xn <= 0 && step > 0) {
      // linear interpolation of the velocity at the crossing
      const double s = x / (x - xn);
      return -(v + s * (vn - v));
    }
    if (vn >= 0 && xn > 0 && v < 0) return 0;  // stopped inside the contact: no rebound
    x = xn;
    v = vn;
  }
  return 0;
}

double hertz_beta_for_restitution(double e, bool tension_cutoff) {
  if (!(e > 0 && e <= 1)) throw std::invalid_argument("restitution must lie in (0, 1]");
  if (e >= 1) return 0;
  double lo = 0, hi = 1;
  while (hertz_restitution(hi, tension_cutoff) > e) hi *= 2;
  for (int it = 0; it < 60 && hi - lo > 1e-10; ++it) {
    const double mid = 0.5 * (lo + hi);
    (hertz_restitution(mid, tension_cutoff) > e ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace granlab
