// Rolling resistance (engine/material.hpp): the rolling spring against its definition, a
// sphere rolling to rest against the closed form, the energy books and determinism.
#include "squeezed_packing.hpp"
#include "analysis/stress.hpp"

#include <catch2/catch.hpp>

#include <omp.h>

#include <cmath>
#include <numbers>

using namespace granlab;

TEST_CASE("the rolling spring: -Kr omega_r dt below the cap, mu_r R* Fn at it, twisting free", "[rolling]") {
  ContactParams p;
  p.model = ContactModel::linear;
  p.kn = 1e5;
  p.ks = 0.6e5;
  p.rolling_friction = 0.1;
  p.rolling_stiffness = 0.5;
  ContactGeometry g;
  g.normal = Vec3::UnitZ();
  g.overlap = 1e-6;
  g.eff_radius = 0.5e-3;
  const double kr = 0.5 * 0.6e5 * 0.25e-6;
  CHECK(rolling_stiffness(p, g.eff_radius, g.overlap) == Approx(kr).epsilon(1e-14));
  const double fn = 0.2, dt = 1e-6;
  const double cap = 0.1 * 0.5e-3 * fn;  // 1e-5 N m
  Vec3 m = Vec3::Zero();

  // a twist about the normal stores nothing
  RollingOutput out = rolling_moment(p, g, fn, Vec3(0, 0, 50), dt, m);
  CHECK(m.norm() == 0);
  CHECK(out.plastic_work == 0);

  // rolling about y at 10 rad/s, plus a twist: the couple grows by -Kr omega dt a step
  const Vec3 omega(0, 10, 3);
  for (int k = 1; k <= 5; ++k) out = rolling_moment(p, g, fn, omega, dt, m);
  CHECK(out.moment.y() == Approx(-5 * kr * 10 * dt).epsilon(1e-12));
  CHECK(std::abs(out.moment.x()) + std::abs(out.moment.z()) == 0);
  CHECK(out.plastic_work == 0);

  // past the cap: |M| = mu_r R* Fn, and the step's excess rotation is dissipated at it
  const int to_cap = static_cast<int>(cap / (kr * 10 * dt)) + 3;
  double plastic = 0;
  for (int k = 0; k < to_cap; ++k) plastic += rolling_moment(p, g, fn, omega, dt, m).plastic_work;
  CHECK(m.norm() == Approx(cap).epsilon(1e-12));
  CHECK(m.y() < 0);
  // the last step began at the cap: its whole rotation increment slipped
  const double before = plastic;
  plastic += rolling_moment(p, g, fn, omega, dt, m).plastic_work;
  CHECK(plastic - before == Approx(cap * 10 * dt).epsilon(1e-9));

  // the contact plane turns: the couple is carried into it with its length
  g.normal = Vec3(std::sin(0.1), 0, std::cos(0.1));
  out = rolling_moment(p, g, fn, Vec3::Zero(), dt, m);
  CHECK(out.moment.norm() == Approx(cap).epsilon(1e-12));
  CHECK(std::abs(out.moment.dot(g.normal)) < 1e-15);
}

namespace {

// A sphere of radius R on the floor z = 0 under gravity, rolling in +x at v0 without
// slip (omega = v0 / R about +y).
struct RollingSphere {
  World w;
  double radius = 1e-3, v0 = 0.1, g = 9.81;
  RollingSphere(double rolling_friction) {
    Material ball = test::linear_grain(1e4, 0.7e4, 0.5, 0.3);
    ball.rolling_friction = rolling_friction;
    Material floor = test::rigid_wall(ContactModel::linear, 0.5);
    floor.rolling_friction = rolling_friction;
    const int mb = w.add_material(ball), mf = w.add_material(floor);
    const int t = w.add_template(test::sphere_template(radius));
    const double m = test::sphere_mass(radius, ball.density);
    const double rest = m * g / 1e4;  // the static overlap
    w.add_body(t, mb, Vec3(0, 0, radius - rest), Quat::Identity(), Vec3(v0, 0, 0), Vec3(0, v0 / radius, 0));
    Wall floor_wall;
    floor_wall.axis = 2;
    floor_wall.material = mf;
    w.add_wall(floor_wall);
    w.settings.gravity = Vec3(0, 0, -g);
    w.settings.dt = w.critical_time_step(0.2);
    w.finalize();
  }
};

}  // namespace

TEST_CASE("a sphere rolling on a plane stops at the closed-form rate 5/7 mu_r g, and rolls on without it", "[rolling]") {
  // Rolling without slip against a couple mu_r R m g: (m + I / R^2) dv/dt = -mu_r m g,
  // so dv/dt = -(5/7) mu_r g for a solid sphere (I = 2/5 m R^2); the friction the
  // no-slip needs, (2/7) mu_r m g, is far below mu m g.
  const double mu_r = 0.1;
  RollingSphere s(mu_r);
  const double decel = 5.0 / 7.0 * mu_r * s.g;
  const double t_stop = s.v0 / decel;  // 0.143 s
  // v(t) on the rolling stretch, between a tenth and nine tenths of the stopping time
  double t1 = 0.1 * t_stop, t2 = 0.9 * t_stop, v1 = 0, v2 = 0;
  s.w.update_energy_state();
  const double stored0 = s.w.energy.kinetic_translation + s.w.energy.kinetic_rotation + s.w.energy.elastic;
  const double books0 = s.w.energy.balance_error();  // -stored0: the start's energy was given, not worked in
  while (s.w.time < t2) {
    s.w.step();
    if (v1 == 0 && s.w.time >= t1) v1 = s.w.velocity[0].x(), t1 = s.w.time;
  }
  v2 = s.w.velocity[0].x();
  t2 = s.w.time;
  const double measured = (v1 - v2) / (t2 - t1);
  INFO("deceleration " << measured << " m/s^2, closed form " << decel);
  CHECK(measured == Approx(decel).epsilon(0.005));
  // it rolls, it does not slide: the contact point stays at rest to 1 % of v
  const Vec3 slip = s.w.velocity[0] + s.w.ang_velocity[0].cross(Vec3(0, 0, -s.radius));
  CHECK(std::abs(slip.x()) < 0.01 * v2);
  // the kinetic energy lost went into rolling slip: the books balance to 1e-3 of it
  s.w.update_energy_state();
  const double lost = stored0 - (s.w.energy.kinetic_translation + s.w.energy.kinetic_rotation + s.w.energy.elastic);
  INFO("energy lost " << lost << " J, rolling and sliding slip " << s.w.energy.friction << " J");
  CHECK(lost > 0.5 * stored0);
  CHECK(std::abs(s.w.energy.balance_error() - books0) < 1e-3 * lost);
  // the particle's contact moment is that of the contact force plus the couple
  const ParticleStress ps = particle_stresses(s.w);
  const Vec3 of_force = (s.w.wall_contacts.loads[0].point - s.w.position[0]).cross(s.w.wall_contacts.loads[0].force);
  INFO("contact moment " << ps.moment[0].transpose() << ", of the force " << of_force.transpose());
  CHECK((ps.moment[0] - of_force - s.w.wall_contacts.couples[0]).norm() < 1e-12 * s.w.wall_contacts.couples[0].norm());
  CHECK(s.w.wall_contacts.couples[0].norm() == Approx(mu_r * s.radius * s.w.wall_contacts.loads[0].force.z()).epsilon(1e-9));

  // a stage that sets the rolling friction to 0 (as a compaction may) frees it at once:
  // no couple is left acting, and the sphere rolls on at its speed
  for (ContactParams& p : s.w.pair_params) p.rolling_friction = 0;
  s.w.step();
  const double v_freed = s.w.velocity[0].x();
  for (int k = 0; k < 2000; ++k) s.w.step();
  CHECK(s.w.wall_contacts.couples[0].norm() == 0);
  CHECK(std::abs(s.w.velocity[0].x() - v_freed) < 1e-3 * v_freed);

  // the control: without rolling friction the same sphere keeps its speed
  RollingSphere free(0);
  while (free.w.time < t2) free.w.step();
  CHECK(!free.w.rolling_resistance());
  CHECK(std::abs(free.w.velocity[0].x() - free.v0) < 1e-3 * free.v0);
}

namespace {

// The determinism test's packing (3,000 spheres and clumps, gravity, walls moving in)
// with rolling resistance: a hash of the state and the energy books.
struct RollingPack {
  uint64_t hash = 0;
  double balance = 0, work = 0, plastic = 0;
};

RollingPack rolling_pack(int threads, double rolling_friction) {
  omp_set_num_threads(threads);
  World w;
  Material m = test::linear_grain(1e5, 0.7e5, 0.5, 0);
  m.rolling_friction = rolling_friction;
  test::squeeze_packing(w, m, 10000);
  w.update_energy_state();
  RollingPack r;
  test::StateHash h;
  h.mix_bodies(w);
  for (const Vec3& c : w.pairs.couples) h.mix(c.data(), 24);
  r.hash = h.h;
  r.balance = w.energy.balance_error();
  r.work = w.energy.wall_work + w.energy.gravity_work;
  r.plastic = w.energy.friction;
  size_t turning = 0;
  for (const Vec3& c : w.pairs.couples) turning += c.squaredNorm() > 0;
  CHECK(turning > 500);  // the couples act in a compressed packing
  return r;
}

}  // namespace

TEST_CASE("clumps with rolling resistance: the energy books balance within 1 %, 1 and 2 threads agree bitwise", "[rolling][determinism][energy]") {
  const int saved = omp_get_max_threads();
  const RollingPack one = rolling_pack(1, 0.2);
  const RollingPack two = rolling_pack(2, 0.2);
  omp_set_num_threads(saved);
  CHECK(one.hash == two.hash);
  INFO("wall and gravity work " << one.work << " J, balance error " << one.balance << " J");
  CHECK(one.work > 0);
  CHECK(std::abs(one.balance) < 0.01 * one.work);
  CHECK(one.plastic > 0);
}

TEST_CASE("a body's torque takes every contact's couple, below and above the gather's list of touching contacts", "[rolling]") {
  // a large sphere with small ones resting on it, turning: the torque gathered on the
  // large one against the sum of its contacts' arms and couples (the gather lists a
  // body's first 64 touching contacts for the couples' pass, and passes over every entry
  // beyond that)
  for (int satellites : {40, 120}) {
    INFO(satellites << " small spheres");
    World w;
    Material grain = test::linear_grain(1e4, 0.7e4, 0.5, 0.1);
    grain.rolling_friction = 0.3;
    const int m = w.add_material(grain);
    const double big = 10e-3, small = 1e-3;
    const int tb = w.add_template(test::sphere_template(big)), ts = w.add_template(test::sphere_template(small));
    const int centre = w.body_count();
    w.add_body(tb, m, Vec3::Zero(), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
    const double golden = std::numbers::pi * (3 - std::sqrt(5.0));
    for (int k = 0; k < satellites; ++k) {  // a Fibonacci lattice on the large sphere
      const double z = 1 - 2 * (k + 0.5) / satellites, rho = std::sqrt(1 - z * z);
      const Vec3 dir(rho * std::cos(golden * k), rho * std::sin(golden * k), z);
      w.add_body(ts, m, (big + small - 1e-5) * dir, Quat::Identity(), Vec3::Zero(),
                 Vec3(std::sin(k), std::cos(3.0 * k), 0.5));
    }
    w.settings.dt = w.critical_time_step(0.2);
    w.finalize();
    for (int s = 0; s < 3; ++s) w.step();
    const Vec3 p = w.position[centre];  // the step's gather read it before the move
    const Vec3 p_before = p - w.settings.dt * w.velocity[centre];
    Vec3 expected = Vec3::Zero(), couples = Vec3::Zero();
    double scale = 0;
    int touching = 0, turning = 0;
    for (size_t k = 0; k < w.pairs.size(); ++k) {
      const Contact& c = w.pairs[k];
      if (!c.touching) continue;
      const uint32_t a = w.sub_body[c.sub_a], b = w.sub_body[c.sub_b];
      if (a != static_cast<uint32_t>(centre) && b != static_cast<uint32_t>(centre)) continue;
      const double sign = b == static_cast<uint32_t>(centre) ? 1.0 : -1.0;
      const Vec3 arm = (w.pairs.loads[k].point - p_before).cross(sign * w.pairs.loads[k].force);
      const Vec3 couple = sign * w.pairs.couples[k];
      expected += arm + couple;
      couples += couple;
      scale += arm.norm() + couple.norm();
      ++touching;
      turning += couple.squaredNorm() > 0;
    }
    CHECK(touching == satellites);
    CHECK(turning == satellites);
    CHECK((w.torque[centre] - expected).norm() <= 1e-12 * scale);
    // without the couples the torque would miss them by far more than rounding
    CHECK(couples.norm() > 1e-6 * scale);
  }
}
