#include "specimen.hpp"

#include "../analysis/micro_measures.hpp"
#include "../analysis/wall_stress.hpp"

#include <algorithm>
#include <array>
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

long compact_isotropic(World& world, const CompactionDef& def) {
  const WallBox box = find_wall_box(world);
  std::vector<double> friction(world.pair_params.size());
  for (size_t p = 0; p < friction.size(); ++p) {
    friction[p] = world.pair_params[p].friction;
    world.pair_params[p].friction = def.friction;
  }
  const double kn = world.max_contact_stiffness();
  const double dt = world.settings.dt;
  long steps = 0;
  for (; steps < def.max_steps; ++steps) {
    const Vec3 s = wall_stresses(world, box);
    const Vec3 l = box_lengths(world, box);
    if (!def.servo) {
      if (s.mean() >= def.target_mean_stress) break;
      for (int k = 0; k < 3; ++k) {
        const double v = 0.5 * def.strain_per_step * l[k] / dt;
        world.walls[box.lo[k]].velocity = v;
        world.walls[box.hi[k]].velocity = -v;
      }
      world.step();
      continue;
    }
    bool within = true;
    for (int k = 0; k < 3; ++k) within = within && std::abs(s[k] - def.target_mean_stress) < def.tolerance * def.target_mean_stress;
    if (within && steps % 20 == 0 && unbalanced_force_index(world) < def.max_unbalanced) break;
    std::array<int, 6> wall_contacts{};
    for (const Contact& c : world.wall_contacts) wall_contacts[c.sub_b] += c.touching;
    for (int k = 0; k < 3; ++k) {
      const double area = l[(k + 1) % 3] * l[(k + 2) % 3];
      const int nc = std::max(1, wall_contacts[box.lo[k]] + wall_contacts[box.hi[k]]);
      const double vmax = 0.5 * def.strain_per_step * l[k] / dt;
      const double v = std::clamp(def.gain * area * (def.target_mean_stress - s[k]) / (kn * nc * dt), -vmax, vmax);
      world.walls[box.lo[k]].velocity = v;
      world.walls[box.hi[k]].velocity = -v;
    }
    world.step();
  }
  for (Wall& w : world.walls) w.velocity = 0;
  for (size_t p = 0; p < friction.size(); ++p) world.pair_params[p].friction = friction[p];
  if (steps >= def.max_steps) throw std::runtime_error("compaction did not reach the target stress in max_steps");
  return steps;
}

}  // namespace granlab
