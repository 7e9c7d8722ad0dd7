#include "wall_stress.hpp"

#include <stdexcept>

namespace granlab {

bool WallBox::complete() const {
  for (int k = 0; k < 3; ++k)
    if (lo[k] < 0 || hi[k] < 0) return false;
  return true;
}

WallBox find_wall_box(const World& w) {
  WallBox box;
  for (size_t i = 0; i < w.walls.size(); ++i) {
    int& slot = w.walls[i].side == 0 ? box.lo[w.walls[i].axis] : box.hi[w.walls[i].axis];
    if (slot >= 0) throw std::invalid_argument("two walls bound the same side of the box");
    slot = static_cast<int>(i);
  }
  if (!box.complete()) throw std::invalid_argument("the box needs a min and a max wall on each axis");
  return box;
}

Vec3 box_lengths(const World& w, const WallBox& box) {
  Vec3 l;
  for (int k = 0; k < 3; ++k) l[k] = w.walls[box.hi[k]].position - w.walls[box.lo[k]].position;
  return l;
}

Vec3 wall_stresses(const World& w, const WallBox& box) {
  const Vec3 l = box_lengths(w, box);
  // the force on each wall: its contacts', and the reaction of the loads applied across
  // its face in their place (a membrane's)
  std::array<Vec3, 3> lo, hi;
  for (int k = 0; k < 3; ++k) lo[k] = w.wall_force[box.lo[k]], hi[k] = w.wall_force[box.hi[k]];
  for (const PointLoad& p : w.point_loads) {
    if (p.through_wall < 0) continue;
    for (int k = 0; k < 3; ++k) {
      if (p.through_wall == box.lo[k]) lo[k] -= p.force;
      if (p.through_wall == box.hi[k]) hi[k] -= p.force;
    }
  }
  Vec3 s;
  for (int k = 0; k < 3; ++k) {
    const double area = l[(k + 1) % 3] * l[(k + 2) % 3];
    // the particles push the min wall towards -axis and the max wall towards +axis
    const double f = 0.5 * (-lo[k][k] + hi[k][k]);
    s[k] = f / area;
  }
  return s;
}

}  // namespace granlab
