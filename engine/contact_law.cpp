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

}  // namespace granlab
