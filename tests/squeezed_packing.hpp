// tests/squeezed_packing.hpp -- a packing squeezed by its walls, and a hash of a world's
// state, for the determinism checks.
#pragma once

#include "harness.hpp"
#include "analysis/wall_stress.hpp"
#include "lab/loose_specimen.hpp"

#include <cstdint>

namespace granlab::test {

// FNV-1a over the bytes given to it.
struct StateHash {
  uint64_t h = 1469598103934665603ull;
  void mix(const void* p, size_t n) {
    const unsigned char* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  // positions, orientations, velocities, angular momenta and the energy books
  void mix_bodies(const World& w) {
    for (int i = 0; i < w.body_count(); ++i) {
      mix(w.position[i].data(), 24);
      mix(w.orientation[i].coeffs().data(), 32);
      mix(w.velocity[i].data(), 24);
      mix(w.ang_momentum[i].data(), 24);
    }
    mix(&w.energy, sizeof(Energy));
  }
};

// 3,000 spheres and four-sphere clumps of grain material `m` in a loose box, under
// gravity and local damping 0.3, squeezed by all six walls moving in at 0.4 m/s for
// `steps` steps: the list is rebuilt along the way and the packing ends compressed.
inline void squeeze_packing(World& w, const Material& m, long steps) {
  const int mat = w.add_material(m);
  const int sphere = w.add_template(sphere_template(0.5e-3));
  const int tetra = w.add_template(make_clump_template(
      "tetra", {{Vec3(0, 0, 0), 0.5e-3}, {Vec3(0.5e-3, 0, 0), 0.45e-3}, {Vec3(0, 0.5e-3, 0), 0.4e-3}, {Vec3(0, 0, 0.5e-3), 0.35e-3}}));
  LooseSpecimenDef def;
  def.bodies = 3000;
  def.templates = {sphere, tetra};
  def.material = def.wall_material = mat;
  def.jitter = 0.5;
  def.seed = 3;
  add_loose_specimen(w, def);
  w.settings.damping = GlobalDamping::local;
  w.settings.damping_coefficient = 0.3;
  w.settings.gravity = Vec3(0, 0, -9.81);
  w.settings.dt = w.critical_time_step(0.3);
  w.finalize();
  const WallBox box = find_wall_box(w);
  for (int k = 0; k < 3; ++k) {
    w.walls[box.lo[k]].velocity = 0.4;
    w.walls[box.hi[k]].velocity = -0.4;
  }
  for (long s = 0; s < steps; ++s) w.step();
}

}  // namespace granlab::test
