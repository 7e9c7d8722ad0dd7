#include "contact_law.hpp"

#include <algorithm>
#include <cmath>

namespace granlab {

double contact_elastic_energy(const ContactParams& p, double eff_radius, double overlap, const Vec3& spring) {
  if (p.model == ContactModel::linear)
    return 0.5 * p.kn * overlap * overlap + (p.ks > 0 ? 0.5 * spring.squaredNorm() / p.ks : 0.0);
  // 2/5 of Fn delta for the normal spring, Ft^2 / (2 Kt) for the tangential one
  const HertzStiffness h = hertz_stiffness(p, eff_radius, overlap);
  return 8.0 / 15.0 * p.e_star * h.a * overlap * overlap + 0.5 * spring.squaredNorm() / h.kt;
}

double rolling_stiffness(const ContactParams& p, double eff_radius, double overlap) {
  if (!(p.rolling_friction > 0)) return 0;
  const double kt = p.model == ContactModel::linear ? p.ks : hertz_stiffness(p, eff_radius, std::max(overlap, 0.0)).kt;
  return p.rolling_stiffness * kt * eff_radius * eff_radius;
}

RollingOutput rolling_moment(const ContactParams& p, const ContactGeometry& g, double fn,
                             const Vec3& rel_omega, double dt, Vec3& moment) {
  RollingOutput out{Vec3::Zero(), 0.0};
  if (!(p.rolling_friction > 0)) {  // none, or set to 0 by a stage: turns freely, keeps no couple
    moment = Vec3::Zero();
    return out;
  }
  const Vec3& n = g.normal;
  const double kr = rolling_stiffness(p, g.eff_radius, g.overlap);
  rotate_into_plane(moment, n);

  const Vec3 rolling = rel_omega - rel_omega.dot(n) * n;  // twisting is free
  moment -= kr * dt * rolling;
  const double cap = p.rolling_friction * g.eff_radius * std::max(fn, 0.0);
  const double len = moment.norm();
  if (len > cap) {
    if (kr > 0) out.plastic_work = cap * (len - cap) / kr;
    moment *= len > 0 ? cap / len : 0.0;
  }
  out.moment = moment;
  return out;
}

}  // namespace granlab
