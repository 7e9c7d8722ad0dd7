// analysis/csv_output.hpp -- the CSV records of `granlab simulate`.
//
//   bodies.csv  step, time, id, x, y, z, qw, qx, qy, qz, vx, vy, vz, wx, wy, wz
//               (centroid in m, orientation body->world, velocities in the world frame at
//               the leapfrog half step t - dt/2, m/s and rad/s)
//   walls.csv   step, time, wall, position, velocity, fx, fy, fz (force of the particles
//               on the wall, N)
//   energy.csv  step, time, kinetic_translation, kinetic_rotation, elastic, friction,
//               contact_damping, global_damping, wall_work, gravity_work, balance_error (J)
// Numbers are written with 17 significant digits, so a double reads back exactly.
#pragma once

#include "../engine/world.hpp"

#include <cstdio>
#include <string>

namespace granlab {

class SceneRecorder {
 public:
  explicit SceneRecorder(const std::string& dir);  // opens the three files, writes headers
  ~SceneRecorder();
  SceneRecorder(const SceneRecorder&) = delete;
  SceneRecorder& operator=(const SceneRecorder&) = delete;
  void sample(World& world);  // one row per body, per wall, and one energy row
  void close();

 private:
  std::FILE* bodies_ = nullptr;
  std::FILE* walls_ = nullptr;
  std::FILE* energy_ = nullptr;
};

}  // namespace granlab
