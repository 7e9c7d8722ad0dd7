#include "specimen.hpp"


#include <algorithm>
#include <stdexcept>
#include <cmath>
#include <numbers>

namespace granlab {

Quat Rng::orientation() {
  const double u1 = uniform(), u2 = uniform(), u3 = uniform();
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  const double t2 = 2 * std::numbers::pi * u2, t3 = 2 * std::numbers::pi * u3;
  return Quat(b * std::cos(t3), a * std::sin(t2), a * std::cos(t2), b * std::sin(t3));
}

void add_loose_specimen(World& world, const LooseSpecimenDef& def) {
  if (def.bodies <= 0 || (def.templates.empty() && def.body_templates.empty()))
    throw std::invalid_argument("a specimen needs bodies and at least one template");
  if (!def.body_templates.empty() && static_cast<int>(def.body_templates.size()) != def.bodies)
    throw std::invalid_argument("body_templates must name one template per body");
  double rmax = 0;
  for (int t : def.templates) rmax = std::max(rmax, world.templates.at(t).bounding_radius);
  for (int t : def.body_templates) rmax = std::max(rmax, world.templates.at(t).bounding_radius);
  const double spacing = 2 * rmax * def.spacing_factor;
  const int side = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(def.bodies)) - 1e-9));
  const double half = 0.5 * side * spacing;
  Rng rng(def.seed);
  const double free_gap = spacing - 2 * rmax;
  int placed = 0;
  for (int k = 0; k < side && placed < def.bodies; ++k)
    for (int j = 0; j < side && placed < def.bodies; ++j)
      for (int i = 0; i < side && placed < def.bodies; ++i, ++placed) {
        Vec3 x(-half + (i + 0.5) * spacing, -half + (j + 0.5) * spacing, -half + (k + 0.5) * spacing);
        for (int a = 0; a < 3; ++a) x[a] += def.jitter * free_gap * (rng.uniform() - 0.5);
        const int t = def.body_templates.empty()
                          ? def.templates[static_cast<size_t>(rng.uniform() * def.templates.size())]
                          : def.body_templates[placed];
        world.add_body(t, def.material, x, rng.orientation());
      }
  for (int axis = 0; axis < 3; ++axis)
    for (int s = 0; s < 2; ++s) {
      Wall w;
      w.axis = axis;
      w.side = s;
      w.position = s == 0 ? -half : half;
      w.material = def.wall_material;
      world.add_wall(w);
    }
}

}  // namespace granlab
