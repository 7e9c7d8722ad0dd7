// analysis/wall_stress.hpp -- the box of six axis-aligned walls and the stresses on it.
#pragma once

#include "../engine/world.hpp"

#include <array>

namespace granlab {

// Indices of the min and max wall of each axis in World::walls.
struct WallBox {
  std::array<int, 3> lo{-1, -1, -1}, hi{-1, -1, -1};
  bool complete() const;
};

// Throws std::invalid_argument unless the world has exactly one min and one max wall per axis.
WallBox find_wall_box(const World& w);

// Edge lengths L_i = hi_i - lo_i (m).
Vec3 box_lengths(const World& w, const WallBox& box);

// Normal stress on each axis (Pa, compression positive): the mean of the normal forces
// on the two opposite walls divided by the current face area, which is the product of the
// other two edge lengths (design.md "Walls"). A wall's force is that of its contacts plus
// the reaction of the point loads applied through it (PointLoad::through_wall).
Vec3 wall_stresses(const World& w, const WallBox& box);

}  // namespace granlab
