// Contact history survives neighbour-list rebuilds unchanged.
#include "harness.hpp"

#include <catch2/catch.hpp>

using namespace granlab;

namespace {

// Three spheres in a row on a floor, squeezed by two side walls under gravity, the
// middle one sliding sideways: pair and wall contacts that slide and stick.
struct SlidingRow {
  World w;
  std::vector<Vec3> force_history;
  long pair_slip = 0, pair_stick = 0, wall_slip = 0, wall_stick = 0;  // contact-steps
  explicit SlidingRow(bool rebuild_every_step) {
    const int mat = w.add_material(test::linear_grain(1e4, 0.8e4, 0.3, 0.2));
    const double r = 1e-3;
    const int t = w.add_template(test::sphere_template(r));
    const int clump = w.add_template(make_clump_template("dimer", {{Vec3(0, -0.5e-3, 0), r}, {Vec3(0, 0.5e-3, 0), r}}));
    const Quat as_given(w.templates[clump].input_rotation);  // lay the dimer along y
    // barely touching (overlaps of 1e-8 m, about the weight's static overlap)
    const double touch = 1e-8;
    w.add_body(t, mat, Vec3(-2 * r + touch, 0.5 * r, r - touch), Quat::Identity());
    w.add_body(clump, mat, Vec3(0, 0, r - touch), as_given, Vec3(0, 0.02, 0));
    w.add_body(t, mat, Vec3(2 * r - touch, -0.5 * r, r - touch), Quat::Identity());
    for (auto [axis, side, pos] : {std::tuple{2, 0, 0.0}, std::tuple{0, 0, -3 * r + 2 * touch}, std::tuple{0, 1, 3 * r - 2 * touch}}) {
      Wall wall;
      wall.axis = axis;
      wall.side = side;
      wall.position = pos;
      wall.material = mat;
      w.add_wall(wall);
    }
    w.settings.gravity = Vec3(0, 0, -9.81);
    w.settings.dt = 2e-6;
    w.settings.skin = 0.5e-3;
    w.settings.rebuild_every_step = rebuild_every_step;
    w.finalize();
    w.walls[1].velocity = 1e-2;
    w.walls[2].velocity = -1e-2;
  }
  void run(int steps) {
    for (int s = 0; s < steps; ++s) {
      w.step();
      for (const Vec3& f : w.force) force_history.push_back(f);
      for (const Vec3& f : w.torque) force_history.push_back(f);
      for (size_t k = 0; k < w.pairs.size(); ++k) {
        const Contact& c = w.pairs[k];
        if (!c.touching) continue;
        const Vec3 n = (w.sub_position[c.sub_b] - w.sub_position[c.sub_a]).normalized();
        const Vec3& f = w.pairs.loads[k].force;
        const double fn = f.dot(n), ft = (f - fn * n).norm();
        (ft > 0.999 * 0.3 * fn ? pair_slip : pair_stick)++;
      }
      for (size_t k = 0; k < w.wall_contacts.size(); ++k) {
        const Contact& c = w.wall_contacts[k];
        if (!c.touching) continue;
        const Vec3 n = Vec3::Unit(w.walls[c.sub_b].axis) * w.walls[c.sub_b].normal_sign();
        const Vec3& f = w.wall_contacts.loads[k].force;
        const double fn = f.dot(n), ft = (f - fn * n).norm();
        (ft > 0.999 * 0.3 * fn ? wall_slip : wall_stick)++;
      }
    }
  }
};

}  // namespace

TEST_CASE("a sliding contact through many rebuilds keeps the force history of no rebuild", "[contacts]") {
  SlidingRow every(true), never(false);
  every.run(3000);
  never.run(3000);
  CHECK(every.w.rebuild_count > 2900);
  CHECK(never.w.rebuild_count < 5);
  // pair and wall contacts both slid and stuck: tangential springs were carried
  INFO("pair slip/stick " << every.pair_slip << "/" << every.pair_stick << ", wall "
                          << every.wall_slip << "/" << every.wall_stick);
  CHECK(every.pair_slip > 10);
  CHECK(every.pair_stick > 10);
  CHECK(every.wall_slip > 10);
  CHECK(every.wall_stick > 10);
  REQUIRE(every.force_history.size() == never.force_history.size());
  bool identical = true;
  for (size_t i = 0; i < every.force_history.size(); ++i)
    identical = identical && every.force_history[i] == never.force_history[i];
  CHECK(identical);
}
