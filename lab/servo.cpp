#include "servo.hpp"

#include <algorithm>
#include <cmath>

namespace granlab {

double wall_speed_for_rate(const World& w, const WallBox& box, int axis, double rate) {
  return 0.5 * rate * box_lengths(w, box)[axis];
}

void set_axis_speed(World& w, const WallBox& box, int axis, double speed) {
  w.walls[box.lo[axis]].velocity = speed;
  w.walls[box.hi[axis]].velocity = -speed;
}

double wall_contact_dashpot(const World& w, const WallBox& box, int axis) {
  const int wall_material = w.walls[box.lo[axis]].material;
  const double k = w.max_contact_stiffness();
  double sum = 0;
  const size_t nm = w.materials.size();
  for (int i = 0; i < w.body_count(); ++i) {
    // the world's table, made once at finalize (a Hertz pair's dashpot comes from a
    // root search on its restitution: far too dear per body and per servo start)
    const ContactParams& p = w.pair_params[static_cast<size_t>(w.body_material[i]) * nm + static_cast<size_t>(wall_material)];
    sum += p.model == ContactModel::linear ? 2 * p.damping_ratio * std::sqrt(w.mass[i] * p.kn)
                                           : p.beta_n * std::sqrt(w.mass[i] * k);
  }
  return w.body_count() > 0 ? sum / w.body_count() : 0.0;
}

double ServoAxis::grain_speed(const World& w, const WallBox& box) const {
  if (!feed_forward) return 0.0;
  // inward is +axis for the lower wall, -axis for the upper one
  const int lo = box.lo[axis], hi = box.hi[axis];
  double sum = 0;
  int walls = 0;
  if (w.wall_contact_count[lo] > 0) sum += w.wall_contact_velocity[lo], ++walls;
  if (w.wall_contact_count[hi] > 0) sum -= w.wall_contact_velocity[hi], ++walls;
  return walls > 0 ? sum / walls : 0.0;
}

void ServoAxis::update(World& w, const WallBox& box, double target, double v_max) {
  const Vec3 l = box_lengths(w, box);
  const Vec3 s = wall_stresses(w, box);
  const double area = l[(axis + 1) % 3] * l[(axis + 2) % 3];
  const int nc = w.wall_contact_count[box.lo[axis]] + w.wall_contact_count[box.hi[axis]];
  const double kn = w.max_contact_stiffness();
  const double per_wall = std::max(0.5 * nc, 1.0);
  if (dashpot < 0) dashpot = dashpot_in_gain ? wall_contact_dashpot(w, box, axis) : 0.0;
  const double g = alpha * area / (per_wall * (kn * w.settings.dt + dashpot));
  const double err = target - s[axis];
  v_integral = std::clamp(v_integral + beta * g * err, -v_max, v_max);
  set_axis_speed(w, box, axis, std::clamp(grain_speed(w, box) + v_integral + g * err, -v_max, v_max));
}

}  // namespace granlab
