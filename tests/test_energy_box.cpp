// 500 clumps in a closed box: energy conservation and the energy balance with walls.
#include "harness.hpp"
#include "analysis/wall_stress.hpp"
#include "lab/loose_specimen.hpp"

#include <catch2/catch.hpp>

using namespace granlab;

namespace {

void build_box(World& w, double friction, double damping_ratio, GlobalDamping damping, uint64_t seed) {
  Material m;
  m.name = "grain";
  m.kn = 1e5;
  m.ks = 0.7e5;
  m.friction = friction;
  m.damping_ratio = damping_ratio;
  const int mat = w.add_material(m);
  const int t = w.add_template(make_clump_template("dimer", {{Vec3(-0.4e-3, 0, 0), 0.6e-3}, {Vec3(0.4e-3, 0, 0), 0.5e-3}}));
  LooseSpecimenDef def;
  def.bodies = 500;
  def.templates = {t};
  def.material = mat;
  def.wall_material = mat;
  def.spacing_factor = 1.02;
  def.seed = seed;
  add_loose_specimen(w, def);
  Rng rng(seed + 1);
  for (int i = 0; i < w.body_count(); ++i) w.velocity[i] = 1.0 * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  w.settings.damping = damping;
  w.settings.damping_coefficient = damping == GlobalDamping::local ? 0.3 : 0.0;
  w.settings.dt = w.critical_time_step(0.2);
  w.finalize();
}

double total_energy(World& w) {
  w.update_energy_state();
  return w.energy.kinetic_translation + w.energy.kinetic_rotation + w.energy.elastic;
}

}  // namespace

TEST_CASE("without damping or friction the total energy of a gas of clumps stays within 1 %", "[energy]") {
  World w;
  build_box(w, 0.0, 0.0, GlobalDamping::none, 7);
  const double e0 = total_energy(w);
  double worst = 0;
  long collisions = 0;
  for (int s = 0; s < 6000; ++s) {
    w.step();
    for (const Contact& c : w.pairs) collisions += c.touching;
    for (const Contact& c : w.wall_contacts) collisions += c.touching;
    if (s % 50 == 0) worst = std::max(worst, std::abs(total_energy(w) - e0) / e0);
  }
  CHECK(collisions > 5000);  // contact-steps: the particles did collide, many times
  CHECK(worst < 0.01);
}

TEST_CASE("with friction and damping the wall work equals stored plus dissipated energy within 1 %", "[energy]") {
  World w;
  build_box(w, 0.5, 0.1, GlobalDamping::local, 11);
  for (int i = 0; i < w.body_count(); ++i) w.velocity[i].setZero();
  const WallBox box = find_wall_box(w);
  const double v = 0.3;  // m/s, walls moving in
  for (int k = 0; k < 3; ++k) {
    w.walls[box.lo[k]].velocity = v;
    w.walls[box.hi[k]].velocity = -v;
  }
  const double rmin = 0.5e-3;
  for (int s = 0; s < 40000; ++s) {
    w.step();
    if (wall_stresses(w, box).mean() > 2e3 || (box_lengths(w, box).minCoeff() < 10 * rmin)) break;
  }
  w.update_energy_state();
  const Energy& e = w.energy;
  INFO("wall work " << e.wall_work << " J, friction " << e.friction << ", dashpots " << e.contact_damping
                    << ", global " << e.global_damping << ", elastic " << e.elastic << ", kinetic "
                    << e.kinetic_translation + e.kinetic_rotation);
  CHECK(e.friction > 0.05 * e.wall_work);
  CHECK(e.contact_damping > 0);
  CHECK(e.global_damping > 0);
  CHECK(e.elastic > 0);
  CHECK(std::abs(e.balance_error()) < 0.01 * e.wall_work);
  // the per-body shares of slip dissipation add up to the total
  double per_body = 0;
  for (double f : w.friction_dissipated) per_body += f;
  CHECK(per_body == Approx(e.friction).epsilon(1e-6));
}
