#include "contact_law.hpp"

#include <algorithm>
#include <cmath>

namespace granlab {

ContactOutput contact_force(const ContactParams& p, const ContactGeometry& g, double dt,
                            Vec3& spring) {
  const Vec3& n = g.normal;
  const double vn = g.rel_velocity.dot(n);  // < 0 while approaching
  const double rate = -vn;                  // overlap rate, m/s
  const Vec3 vt = g.rel_velocity - vn * n;

  double fn_el, fn_damp, kt, ct, elastic_n;
  if (p.model == ContactModel::linear) {
    fn_el = p.kn * g.overlap;
    fn_damp = 2 * p.damping_ratio * std::sqrt(g.eff_mass * p.kn) * rate;
    kt = p.ks;
    ct = 2 * p.tangential_damping_ratio * std::sqrt(g.eff_mass * p.ks);
    elastic_n = 0.5 * fn_el * g.overlap;
  } else {
    const double a = std::sqrt(g.eff_radius * g.overlap);  // contact radius, m
    fn_el = 4.0 / 3.0 * p.e_star * a * g.overlap;
    const double sn = 2 * p.e_star * a;
    fn_damp = p.beta_n * std::sqrt(g.eff_mass * sn) * rate;
    kt = 8 * p.g_star * a;
    ct = p.hertz_tangential_damping ? p.beta_n * std::sqrt(g.eff_mass * kt) : 0.0;
    elastic_n = 0.4 * fn_el * g.overlap;
  }
  double fn = fn_el + fn_damp;
  if (p.tension_cutoff) fn = std::max(fn, 0.0);

  ContactOutput out;
  out.fn = fn;
  out.damping_work = (fn - fn_el) * rate * dt;

  // Rotate the stored spring into the current contact plane, keeping its length.
  const double old_len = spring.norm();
  spring -= spring.dot(n) * n;
  const double new_len = spring.norm();
  if (new_len > 0) spring *= old_len / new_len;

  spring -= kt * dt * vt;
  Vec3 ft = spring - ct * vt;
  const double cap = p.friction * fn;
  const double ft_len = ft.norm();
  out.friction_work = 0;
  if (ft_len > cap) {
    const Vec3 capped = ft_len > 0 ? Vec3(ft * (cap / ft_len)) : Vec3::Zero();
    // plastic slip this step = (|trial| - cap) / Kt, done against the capped force
    if (kt > 0) out.friction_work = cap * (ft_len - cap) / kt;
    ft = capped;
    spring = ft + ct * vt;  // rewrite the spring from the capped force
  } else {
    out.damping_work += ct * vt.squaredNorm() * dt;
  }
  out.force = fn * n + ft;
  out.elastic_energy = elastic_n + (kt > 0 ? 0.5 * spring.squaredNorm() / kt : 0.0);
  return out;
}

double rolling_stiffness(const ContactParams& p, double eff_radius, double overlap) {
  if (!(p.rolling_friction > 0)) return 0;
  const double kt = p.model == ContactModel::linear
                        ? p.ks
                        : 8 * p.g_star * std::sqrt(eff_radius * std::max(overlap, 0.0));
  return p.rolling_stiffness * kt * eff_radius * eff_radius;
}

RollingOutput rolling_moment(const ContactParams& p, const ContactGeometry& g, double fn,
                             const Vec3& rel_omega, double dt, Vec3& moment) {
  RollingOutput out{Vec3::Zero(), 0.0, 0.0};
  if (!(p.rolling_friction > 0)) {  // none, or set to 0 by a stage: turns freely, keeps no couple
    moment = Vec3::Zero();
    return out;
  }
  const Vec3& n = g.normal;
  const double kr = rolling_stiffness(p, g.eff_radius, g.overlap);
  // turn the stored couple into the current contact plane, keeping its length
  const double old_len = moment.norm();
  moment -= moment.dot(n) * n;
  const double new_len = moment.norm();
  if (new_len > 0) moment *= old_len / new_len;

  const Vec3 rolling = rel_omega - rel_omega.dot(n) * n;  // twisting is free
  moment -= kr * dt * rolling;
  const double cap = p.rolling_friction * g.eff_radius * std::max(fn, 0.0);
  const double len = moment.norm();
  if (len > cap) {
    if (kr > 0) out.plastic_work = cap * (len - cap) / kr;
    moment *= len > 0 ? cap / len : 0.0;
  }
  out.moment = moment;
  out.elastic_energy = kr > 0 ? 0.5 * moment.squaredNorm() / kr : 0.0;
  return out;
}

}  // namespace granlab
