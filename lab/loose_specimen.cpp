#include "loose_specimen.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <cmath>
#include <numbers>

namespace granlab {

void add_loose_specimen(World& world, const LooseSpecimenDef& def) {
  if (def.bodies <= 0 || (def.templates.empty() && def.body_templates.empty()))
    throw std::invalid_argument("a specimen needs bodies and at least one template");
  if (!def.body_templates.empty() && static_cast<int>(def.body_templates.size()) != def.bodies)
    throw std::invalid_argument("body_templates must name one template per body");
  double rmax = 0;
  for (int t : def.templates) rmax = std::max(rmax, world.templates.at(t).bounding_radius);
  for (int t : def.body_templates) rmax = std::max(rmax, world.templates.at(t).bounding_radius);
  const double spacing = 2 * rmax * def.spacing_factor;
  // sites per axis: the smallest scale c with prod ceil(c aspect_a) >= bodies
  const Vec3 aspect = def.aspect / def.aspect.maxCoeff();
  if (!(aspect.minCoeff() > 0)) throw std::invalid_argument("the specimen's side ratios must be positive");
  double c = std::cbrt(def.bodies / aspect.prod()) * (1 - 1e-9);
  std::array<int, 3> side{};
  for (;; c *= 1.001) {
    for (int a = 0; a < 3; ++a) side[a] = std::max(1, static_cast<int>(std::ceil(c * aspect[a] - 1e-9)));
    if (static_cast<long>(side[0]) * side[1] * side[2] >= def.bodies) break;
  }
  Vec3 half;
  for (int a = 0; a < 3; ++a) half[a] = 0.5 * side[a] * spacing;
  Rng rng(def.seed);
  const double free_gap = spacing - 2 * rmax;
  int placed = 0;
  for (int k = 0; k < side[2] && placed < def.bodies; ++k)
    for (int j = 0; j < side[1] && placed < def.bodies; ++j)
      for (int i = 0; i < side[0] && placed < def.bodies; ++i, ++placed) {
        Vec3 x(-half[0] + (i + 0.5) * spacing, -half[1] + (j + 0.5) * spacing, -half[2] + (k + 0.5) * spacing);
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
      w.position = s == 0 ? -half[axis] : half[axis];
      w.material = def.wall_material;
      world.add_wall(w);
    }
}

}  // namespace granlab
