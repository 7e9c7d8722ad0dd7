// The pressure membrane (lab/membrane.hpp) and the engine's point loads: the loads
// it puts on a hand-built packing, the exact response of a free body to a point load,
// and a true triaxial run whose sigma3 faces are a membrane.
#include "analysis/macro.hpp"
#include "analysis/micro_measures.hpp"
#include "analysis/stress.hpp"
#include "harness.hpp"
#include "lab_fixtures.hpp"
#include "lab/run.hpp"
#include "lab/membrane.hpp"

#include <catch2/catch.hpp>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>

using namespace granlab;
using granlab::test::small_run;

namespace {

// Six walls of `material` bounding [0, hi] on each axis.
void add_box_walls(World& w, int material, const std::array<double, 3>& hi) {
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      Wall x;
      x.axis = axis;
      x.side = side;
      x.position = side == 0 ? 0 : hi[axis];
      x.material = material;
      w.add_wall(x);
    }
}

// Eight spheres of radius 1 mm at x, y, z in {1, 3} mm, in a box of six walls at 0 and
// 4 mm: each just touches its neighbours and the walls.
struct EightSpheres {
  World w;
  WallBox box;
  EightSpheres() {
    const int mat = w.add_material(test::linear_grain(1e5, 1e5, 0.5, 0));
    const int wall = w.add_material(test::rigid_wall(ContactModel::linear, 0));
    const int t = w.add_template(test::sphere_template(1e-3));
    for (double z : {1e-3, 3e-3})
      for (double y : {1e-3, 3e-3})
        for (double x : {1e-3, 3e-3}) w.add_body(t, mat, Vec3(x, y, z), Quat::Identity());
    add_box_walls(w, wall, {4e-3, 4e-3, 4e-3});
    w.settings.dt = 1e-7;
    w.finalize();
    box = find_wall_box(w);
  }
};

// Runs `def` on `threads` threads: its shear stage's records into `shear_rows`, its
// summary into `sum`; returns the specimen as the run left it.
Specimen run_shear(const RunDef& def, int threads, std::vector<MacroState>& shear_rows, RunSummary& sum) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  Specimen sp = build_specimen(def);
  RunCallbacks cb;
  cb.record = [&](const MacroRow& r) {
    if (std::holds_alternative<ShearDef>(def.stages[r.stage])) shear_rows.push_back(r.state);
  };
  sum = run_stages(def, sp, cb);
  omp_set_num_threads(saved);
  return sp;
}

}  // namespace

TEST_CASE("a membrane loads the outermost grain of each cell with p A / n at its top, and its walls read p", "[membrane]") {
  EightSpheres e;
  World& w = e.w;
  const double p = 1e5;
  PressureMembrane m(w, e.box, 2, 2e-3);  // 2 x 2 cells of 2 mm: one sphere column each
  m.apply(w, e.box, p);
  CHECK(m.cells() == std::array<int, 2>{2, 2});
  CHECK(m.hit_cells(0) == 4);
  CHECK(m.hit_cells(1) == 4);
  CHECK_FALSE(w.walls[e.box.lo[2]].active);
  CHECK_FALSE(w.walls[e.box.hi[2]].active);
  CHECK(w.walls[e.box.lo[0]].active);
  REQUIRE(w.point_loads.size() == 8);
  const double f_cell = p * 16e-6 / 4;
  for (const PointLoad& l : w.point_loads) {
    const Vec3 c = w.position[l.body];
    // the upper layer takes the max face's load downwards, the lower the min face's upwards
    const double dir = c.z() > 2e-3 ? -1.0 : 1.0;
    CHECK(l.force.x() == 0);
    CHECK(l.force.y() == 0);
    CHECK(l.force.z() == Approx(dir * f_cell).epsilon(1e-12));
    // at the sphere's top (or bottom), on its line through the centre
    CHECK((l.point - (c + Vec3(0, 0, -dir * 1e-3))).norm() < 1e-15);
  }
  // the walls stay where they were and read the pressure
  CHECK(w.walls[e.box.lo[2]].position == Approx(0).margin(1e-15));
  CHECK(w.walls[e.box.hi[2]].position == Approx(4e-3).epsilon(1e-12));
  CHECK(wall_stresses(w, e.box)[2] == Approx(p).epsilon(1e-12));
  // the upper layer lifted by 0.2 mm: the max face's mean surface, and its wall, follow
  for (int i = 0; i < w.body_count(); ++i)
    if (w.position[i].z() > 2e-3) {
      w.position[i].z() += 2e-4;
      w.sub_position[w.first_sub[i]] = w.position[i];
    }
  m.apply(w, e.box, p);
  CHECK(w.walls[e.box.hi[2]].position == Approx(4.2e-3).epsilon(1e-12));
  CHECK(w.walls[e.box.lo[2]].position == Approx(0).margin(1e-15));
  CHECK(wall_stresses(w, e.box)[2] == Approx(p).epsilon(1e-12));
  // cells of 1 mm: 4 x 4, each sphere under four of them, the same total
  EightSpheres fine;
  PressureMembrane m4(fine.w, fine.box, 2, 1e-3);
  m4.apply(fine.w, fine.box, p);
  CHECK(m4.cells() == std::array<int, 2>{4, 4});
  REQUIRE(fine.w.point_loads.size() == 32);
  double down = 0;
  for (const PointLoad& l : fine.w.point_loads) down += std::min(l.force.z(), 0.0);
  CHECK(down == Approx(-p * 16e-6).epsilon(1e-12));
}

TEST_CASE("a membrane drapes over the tops within its drape of the outermost, in proportion to their height above its foot",
          "[membrane]") {
  // two spheres of 1 mm side by side under one 4 x 2 mm cell, the second raised by h
  auto loads = [](double h) {
    World w;
    const int mat = w.add_material(test::linear_grain(1e5, 1e5, 0.5, 0));
    const int wall = w.add_material(test::rigid_wall(ContactModel::linear, 0));
    const int t = w.add_template(test::sphere_template(1e-3));
    w.add_body(t, mat, Vec3(1e-3, 1e-3, 1e-3), Quat::Identity());
    w.add_body(t, mat, Vec3(3e-3, 1e-3, 1e-3 + h), Quat::Identity());
    add_box_walls(w, wall, {4e-3, 2e-3, 2e-3 + h});
    w.settings.dt = 1e-7;
    w.finalize();
    const WallBox box = find_wall_box(w);
    PressureMembrane m(w, box, 2, 4e-3, 1e-4);  // one cell per face; drape 0.1 mm
    m.apply(w, box, 1e5);
    std::array<double, 2> down{0, 0};  // the max face's load on each sphere
    for (const PointLoad& l : w.point_loads)
      if (l.force.z() < 0) down[l.body] -= l.force.z();
    return down;
  };
  const double total = 1e5 * 8e-6;  // p L_x L_y
  // h = 0.05 mm: tops 0.05 and 0.1 mm above the foot (t_max - drape): 1/3 and 2/3
  const auto a = loads(5e-5);
  CHECK(a[0] == Approx(total / 3).epsilon(1e-9));
  CHECK(a[1] == Approx(2 * total / 3).epsilon(1e-9));
  // past the drape the outermost takes it all
  const auto b = loads(1.5e-4);
  CHECK(b[0] == 0);
  CHECK(b[1] == Approx(total).epsilon(1e-12));
  // continuous through the tie: at h = 0 they share it equally, and just either side of
  // it the shares move by no more than the change of h over the drape
  const auto tie = loads(0), above = loads(1e-7), below = loads(-1e-7);
  CHECK(tie[0] == Approx(total / 2).epsilon(1e-12));
  CHECK(std::abs(above[1] - tie[1]) < 2e-3 * total);
  CHECK(std::abs(below[1] - tie[1]) < 2e-3 * total);
}

TEST_CASE("a membrane cell whose outermost grain lies deep behind the face still finds it", "[membrane]") {
  // two columns of 1 mm spheres side by side in x, in a box 4 mm x 2 mm x 10 mm: column A
  // is five spheres tall (top at 10 mm), column B one sphere (top at 2 mm), 8 mm behind
  // the upper wall, past the depth of the first pass (two of the largest diameters)
  World w;
  const int mat = w.add_material(test::linear_grain(1e5, 1e5, 0.5, 0));
  const int wall = w.add_material(test::rigid_wall(ContactModel::linear, 0));
  const int t = w.add_template(test::sphere_template(1e-3));
  for (double z : {1e-3, 3e-3, 5e-3, 7e-3, 9e-3}) w.add_body(t, mat, Vec3(1e-3, 1e-3, z), Quat::Identity());
  const int lone = w.add_body(t, mat, Vec3(3e-3, 1e-3, 1e-3), Quat::Identity());
  add_box_walls(w, wall, {4e-3, 2e-3, 10e-3});
  w.settings.dt = 1e-7;
  w.finalize();
  const WallBox box = find_wall_box(w);
  PressureMembrane m(w, box, 2, 2e-3);  // 2 x 1 cells, one per column
  m.apply(w, box, 1e5);
  REQUIRE(m.hit_cells(1) == 2);
  bool lone_pushed_down = false;
  for (const PointLoad& l : w.point_loads)
    if (static_cast<int>(l.body) == lone && l.force.z() < 0) lone_pushed_down = true;
  CHECK(lone_pushed_down);
  // again after a rebuild, when the owners are found with the depth limit
  w.rebuild_neighbours();
  m.apply(w, box, 1e5);
  lone_pushed_down = false;
  for (const PointLoad& l : w.point_loads)
    if (static_cast<int>(l.body) == lone && l.force.z() < 0) lone_pushed_down = true;
  CHECK(lone_pushed_down);
  CHECK(m.hit_cells(1) == 2);
  // the upper face's mean surface: the tops at 10 and 2 mm, so the wall (laid on at 10 mm)
  // stays where it was
  CHECK(w.walls[box.hi[2]].position == Approx(10e-3).epsilon(1e-12));
}

TEST_CASE("a point load accelerates a free sphere at F / m, turns it by (x - c) x F / I, and its work is the kinetic energy", "[membrane][energy]") {
  World w;
  const double r = 1e-3, rho = 2650;
  const int mat = w.add_material(test::linear_grain(1e5, 1e5, 0.5, 0));
  const int t = w.add_template(test::sphere_template(r));
  w.add_body(t, mat, Vec3::Zero(), Quat::Identity());
  w.settings.dt = 1e-6;
  w.finalize();
  const Vec3 f(0, 0, -1e-3);
  const Vec3 arm(0.5e-3, 0, 0);
  const int n = 1000;
  for (int k = 0; k < n; ++k) {
    // the load follows the body (a membrane's load is set again before each step)
    w.point_loads = {{0, f, w.position[0] + arm}};
    w.step();
  }
  const double m = test::sphere_mass(r, rho);
  const double inertia = 0.4 * m * r * r;
  const double time = n * w.settings.dt;
  CHECK((w.velocity[0] - f * time / m).norm() < 1e-9 * (f.norm() * time / m));
  CHECK((w.ang_velocity[0] - arm.cross(f) * time / inertia).norm() < 1e-9 * (arm.cross(f).norm() * time / inertia));
  w.update_energy_state();
  const Energy& e = w.energy;
  INFO("external work " << e.external_work << " J, kinetic " << e.kinetic_translation << " + " << e.kinetic_rotation);
  CHECK(e.external_work > 0);
  CHECK(std::abs(e.balance_error()) < 1e-9 * e.external_work);
}

TEST_CASE("true triaxial with a membrane on the sigma3 faces holds sigma3 exactly, b, and the Love-Weber stress", "[membrane][lab]") {
  ShearDef shear = test::shear_def(ShearPath::true_triaxial, 0.02, 0.5);
  shear.sigma3_boundary = FaceBoundary::membrane;
  const RunDef def = test::small_run_def(shear);
  auto run = [&](int threads, std::vector<MacroState>& shear_rows, RunSummary& sum) { return run_shear(def, threads, shear_rows, sum); };
  std::vector<MacroState> rows, rows2;
  RunSummary s, s2;
  Specimen sp = run(2, rows, s);
  REQUIRE(rows.size() > 20);
  // the membrane is laid on where the walls were: the first record is the consolidated state
  CHECK(rows.front().eps.norm() == 0);
  CHECK(rows.front().void_ratio == Approx(s.e0).epsilon(1e-12));
  std::vector<double> b_err, lw3;
  double s3_err = 0;
  for (const MacroState& m : rows)
    if (m.eps[0] > 0.005) {
      s3_err = std::max(s3_err, std::abs(m.sigma[2] / 1e5 - 1));
      b_err.push_back(std::abs(m.b - 0.5));
      lw3.push_back(m.lw_sigma[2]);
    }
  REQUIRE(b_err.size() > 10);
  std::sort(b_err.begin(), b_err.end());
  double lw3_mean = 0;
  for (double x : lw3) lw3_mean += x / lw3.size();
  INFO("sigma3 error max " << s3_err << ", b error median " << b_err[b_err.size() / 2] << ", Love-Weber sigma3 mean "
                           << lw3_mean << " Pa");
  // the cell pressure is applied, not servoed: off only by the face's change of area in one step
  CHECK(s3_err < 1e-4);
  CHECK(s.max_sigma3_error < 1e-4);
  CHECK(b_err[b_err.size() / 2] < 0.01);
  // the membrane's loads are contacts of the Love-Weber stress: it reads the cell pressure
  CHECK(std::abs(lw3_mean / 1e5 - 1) < 0.05);
  // it works on the grains and the energy stays balanced
  const Energy& e = sp.world->energy;
  CHECK(e.external_work != 0);
  CHECK(std::abs(e.balance_error()) < 0.01 * (std::abs(e.wall_work) + std::abs(e.external_work)));
  // the same bits on one thread
  run(1, rows2, s2);
  REQUIRE(rows2.size() == rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    CHECK(macro_values(rows2[i]) == macro_values(rows[i]));
    if (macro_values(rows2[i]) != macro_values(rows[i])) break;
  }
}

TEST_CASE("true triaxial with membranes on the sigma2 and sigma3 faces holds sigma2 = sigma3 + b (sigma1 - sigma3) and the Love-Weber stress",
          "[membrane][lab]") {
  ShearDef shear = test::shear_def(ShearPath::true_triaxial, 0.02, 0.5);
  shear.sigma3_boundary = FaceBoundary::membrane;
  shear.sigma2_boundary = FaceBoundary::membrane;
  const RunDef def = test::small_run_def(shear);
  RunSummary sum;
  auto run = [&](int threads, std::vector<MacroState>& shear_rows) { return run_shear(def, threads, shear_rows, sum); };
  std::vector<MacroState> rows, rows2;
  Specimen sp = run(2, rows);
  REQUIRE(rows.size() > 20);
  CHECK(rows.front().eps.norm() == 0);  // both laid on where the walls were
  std::vector<double> s2_err;
  double s3_err = 0, lw2 = 0, s2 = 0;
  int n = 0;
  for (const MacroState& m : rows)
    if (m.eps[0] > 0.005) {
      s3_err = std::max(s3_err, std::abs(m.sigma[2] / 1e5 - 1));
      s2_err.push_back(std::abs(m.sigma[1] / (1e5 + 0.5 * (m.sigma[0] - 1e5)) - 1));
      lw2 += m.lw_sigma[1], s2 += m.sigma[1], ++n;
    }
  REQUIRE(n > 10);
  std::sort(s2_err.begin(), s2_err.end());
  INFO("sigma3 error max " << s3_err << ", sigma2 error against the path's median " << s2_err[s2_err.size() / 2]
                           << ", Love-Weber sigma2 mean " << lw2 / n << " Pa against the membrane's " << s2 / n);
  CHECK(s3_err < 1e-4);
  // sigma2 follows the platens' stress of the step before: the records' means agree
  // within the platens' change over one step
  CHECK(s2_err[s2_err.size() / 2] < 0.01);
  CHECK(rows.back().sigma[1] > 1.1e5);  // it rose with sigma1, off the consolidation's stress
  // the grains carry what both membranes put on them: point loads through the walls of
  // both axes, whose walls no longer touch a grain
  const World& w = *sp.world;
  for (int axis : {1, 2})
    for (int wall : {sp.box.lo[axis], sp.box.hi[axis]}) {
      INFO("axis " << axis << ", wall " << wall);
      CHECK(std::any_of(w.point_loads.begin(), w.point_loads.end(), [&](const PointLoad& l) { return l.through_wall == wall; }));
      CHECK(w.wall_contact_count[wall] == 0);
    }
  CHECK(std::abs(lw2 / s2 - 1) < 0.05);
  const Energy& e = sp.world->energy;
  CHECK(std::abs(e.balance_error()) < 0.01 * (std::abs(e.wall_work) + std::abs(e.external_work)));
  run(1, rows2);
  REQUIRE(rows2.size() == rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    CHECK(macro_values(rows2[i]) == macro_values(rows[i]));
    if (macro_values(rows2[i]) != macro_values(rows[i])) break;
  }
}

TEST_CASE("a consolidation on membranes over the sigma2 and sigma3 faces carries the stress on both, and the shear keeps them",
          "[membrane][lab]") {
  RunDef def = test::small_run_def(test::shear_def(ShearPath::true_triaxial, 0.01, 1.0));
  auto& c = std::get<ConsolidationDef>(def.stages[2]);
  auto& sh = std::get<ShearDef>(def.stages[3]);
  c.sigma3_boundary = c.sigma2_boundary = sh.sigma3_boundary = sh.sigma2_boundary = FaceBoundary::membrane;
  std::vector<MacroState> consolidation, shear;
  Specimen sp = build_specimen(def);
  RunCallbacks cb;
  cb.record = [&](const MacroRow& r) {
    if (std::holds_alternative<ConsolidationDef>(def.stages[r.stage])) consolidation.push_back(r.state);
    if (std::holds_alternative<ShearDef>(def.stages[r.stage])) shear.push_back(r.state);
  };
  run_stages(def, sp, cb);
  REQUIRE(!consolidation.empty());
  REQUIRE(shear.size() > 10);
  // both membranes carry the cell pressure, off by the faces' change of area in one step;
  // the platens are servoed to it within the tolerance
  const MacroState& end = consolidation.back();
  CHECK(end.sigma[1] == Approx(1e5).epsilon(1e-6));
  CHECK(end.sigma[2] == Approx(1e5).epsilon(1e-6));
  CHECK(std::abs(end.sigma[0] / 1e5 - 1) < 0.005);
  CHECK(std::abs(end.lw_sigma.sum() / 3e5 - 1) < 0.05);
  // the shear starts where the consolidation ended, on the same membranes: at b = 1 the
  // sigma2 faces take the platens' stress
  CHECK(shear.front().eps.norm() == 0);
  std::vector<double> b_err;
  for (const MacroState& m : shear)
    if (m.eps[0] > 0.003) b_err.push_back(std::abs(m.sigma[1] / m.sigma[0] - 1));
  REQUIRE(b_err.size() > 5);
  std::sort(b_err.begin(), b_err.end());
  INFO("sigma2 / sigma1 - 1, median " << b_err[b_err.size() / 2]);
  CHECK(b_err[b_err.size() / 2] < 0.01);
  CHECK(shear.back().sigma[1] > 1.2e5);
  for (int wall : {sp.box.lo[1], sp.box.hi[1], sp.box.lo[2], sp.box.hi[2]}) CHECK(sp.world->wall_contact_count[wall] == 0);
}

TEST_CASE("constant volume on a membrane laid on at consolidation: the pressure servo holds V0 and follows the rigid walls' path",
          "[membrane][lab]") {
  ShearDef shear = test::shear_def(ShearPath::constant_volume, 0.02);
  shear.plane_strain = true;
  shear.sigma3_boundary = FaceBoundary::membrane;
  // four-sphere clumps: a dense packing of them dilates (one of spheres liquefies at
  // constant volume, and a membrane cannot pull)
  auto specimen = [](RunDef d) {
    d.specimen.templates = {{"ball", test::tetra4()}};
    return d;
  };
  RunDef def = specimen(test::small_run_def(shear));
  std::get<ConsolidationDef>(def.stages[2]).sigma3_boundary = FaceBoundary::membrane;
  struct Result {
    std::vector<MacroState> consolidation, shear;
    RunSummary sum;
  };
  auto run = [](const RunDef& d, int threads) {
    const int saved = omp_get_max_threads();
    omp_set_num_threads(threads);
    Result r;
    Specimen sp = build_specimen(d);
    RunCallbacks cb;
    cb.record = [&](const MacroRow& row) {
      if (std::holds_alternative<ShearDef>(d.stages[row.stage])) r.shear.push_back(row.state);
      if (std::holds_alternative<ConsolidationDef>(d.stages[row.stage])) r.consolidation.push_back(row.state);
    };
    r.sum = run_stages(d, sp, cb);
    omp_set_num_threads(saved);
    return r;
  };
  const Result m = run(def, 2);
  REQUIRE(m.shear.size() > 20);
  REQUIRE(!m.consolidation.empty());
  // consolidated on the membrane: its faces carry the cell pressure exactly, the walls
  // are servoed to it within the tolerance
  const MacroState& c = m.consolidation.back();
  CHECK(c.sigma[2] == Approx(1e5).epsilon(1e-6));  // off by the faces' change of area in one step
  CHECK(std::abs(c.sigma[0] / 1e5 - 1) < 0.005);
  CHECK(std::abs(c.sigma[1] / 1e5 - 1) < 0.005);
  // the shear starts where consolidation ended: the membrane is the same one
  CHECK(m.shear.front().eps.norm() == 0);
  double v_err = 0, s3_min = 1e9;
  for (const MacroState& r : m.shear) {
    CHECK(r.eps[1] == 0);  // the X2 walls at rest: eps2 = 0 exactly
    if (r.eps[0] > 0.005) v_err = std::max(v_err, std::abs(r.eps_v));
    s3_min = std::min(s3_min, r.sigma[2]);
  }
  // the same shear between rigid walls, which hold V0 exactly after each step
  RunDef walls = specimen(test::small_run_def(test::shear_def(ShearPath::constant_volume, 0.02)));
  std::get<ShearDef>(walls.stages[3]).plane_strain = true;
  const Result r = run(walls, 2);
  REQUIRE(r.shear.size() > 20);
  const MacroState &me = m.shear.back(), &re = r.shear.back();
  auto mean = [](const MacroState& s) { return s.sigma.sum() / 3; };
  INFO("membrane: max |eps_v| " << v_err << ", sigma3 min " << s3_min << " Pa, end p " << mean(me) << " Pa, sin phi "
                                << me.sin_phi << "; walls: end p " << mean(re) << " Pa, sin phi " << re.sin_phi);
  // the volume is held to a small fraction of the strain the shear imposes (2 %)
  CHECK(v_err < 5e-4);
  CHECK(m.sum.constant_volume);
  CHECK(m.sum.max_volume_error == Approx(v_err).epsilon(1e-12));
  CHECK(r.sum.max_volume_error < 1e-12);
  // the pressure is free: it leaves the consolidation stress (a dense packing's first
  // contraction lowers it, its dilatancy then raises it)
  CHECK(s3_min < 0.9e5);
  CHECK(me.sigma[2] > s3_min);
  // the two boundaries impose the same kinematics (V0, eps2 = 0, eps1): the stress paths
  // agree to within the difference of two consolidated states
  CHECK(std::abs(mean(me) / mean(re) - 1) < 0.2);
  CHECK(std::abs(me.sin_phi - re.sin_phi) < 0.03);
  // the lab refuses a stage after the membrane's consolidation that would not use it
  RunDef on_walls = def;
  std::get<ShearDef>(on_walls.stages[3]).sigma3_boundary = FaceBoundary::walls;
  Specimen none = build_specimen(on_walls);
  CHECK_THROWS_WITH(run_stages(on_walls, none, {}), Catch::Contains("stage 3 (shear constant_volume) follows a consolidation on a membrane"));
  // the same bits on one thread
  const Result m1 = run(def, 1);
  REQUIRE(m1.shear.size() == m.shear.size());
  for (size_t i = 0; i < m.shear.size(); ++i) {
    CHECK(macro_values(m1.shear[i]) == macro_values(m.shear[i]));
    if (macro_values(m1.shear[i]) != macro_values(m.shear[i])) break;
  }
}
