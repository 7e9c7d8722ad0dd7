// The same world at 1 and 2 OpenMP threads gives bitwise identical states.
#include "harness.hpp"
#include "analysis/wall_stress.hpp"
#include "protocols/specimen.hpp"

#include <catch2/catch.hpp>

#include <omp.h>

#include <cstring>

using namespace granlab;

namespace {

uint64_t state_hash(const World& w) {
  // FNV-1a over the bytes of positions, orientations, velocities and angular momenta
  uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* p, size_t n) {
    const unsigned char* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  for (int i = 0; i < w.body_count(); ++i) {
    mix(w.position[i].data(), 24);
    mix(w.orientation[i].coeffs().data(), 32);
    mix(w.velocity[i].data(), 24);
    mix(w.ang_momentum[i].data(), 24);
  }
  mix(&w.energy, sizeof(Energy));
  return h;
}

uint64_t run(int threads) {
  omp_set_num_threads(threads);
  World w;
  Material m;
  m.name = "grain";
  m.kn = 1e5;
  m.ks = 0.7e5;
  m.friction = 0.5;
  const int mat = w.add_material(m);
  const int sphere = w.add_template(test::sphere_template(0.5e-3));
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
  for (int s = 0; s < 10000; ++s) w.step();
  CHECK(w.rebuild_count > 10);  // the list was rebuilt along the way, in parallel
  size_t touching = 0;
  for (const Contact& c : w.contacts) touching += c.touching;
  CHECK(touching > 500);  // a compressed, touching packing by the end
  return state_hash(w);
}

}  // namespace

TEST_CASE("1 and 2 threads give bitwise identical body states after 10,000 steps", "[determinism]") {
  const int saved = omp_get_max_threads();
  const uint64_t one = run(1);
  const uint64_t two = run(2);
  omp_set_num_threads(saved);
  CHECK(one == two);
}
