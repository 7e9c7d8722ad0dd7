// Micro-measures against hand-computed values, Love-Weber stress against the walls,
// local void ratio and D2min against exact identities, and the band command on a CSV
// and on a run's results.h5.
#include "analysis/band_source.hpp"
#include "analysis/local_measures.hpp"
#include "analysis/macro.hpp"
#include "analysis/micro_measures.hpp"
#include "analysis/stress.hpp"
#include "lab_fixtures.hpp"
#include "app/config/run_config.hpp"
#include "app/run_folder.hpp"
#include "lab/run.hpp"

#include "cli.hpp"

#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

using namespace granlab;
using granlab::test::CliResult;
using granlab::test::granlab_cli;
using granlab::test::small_run;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) { return test::scratch("analysis", name); }

// The small specimen of the lab tests, consolidated; `clumps`: four-sphere clumps.
Specimen consolidated(bool clumps) {
  RunDef def = test::small_run_def();
  if (clumps) def.specimen.templates = {{"ball", test::tetra4()}};
  Specimen sp = build_specimen(def);
  run_stages(def, sp, {});
  return sp;
}

}  // namespace

TEST_CASE("Zm and Iuf of a small packing equal their hand-computed values", "[analysis]") {
  // A chain A-B-C, a lone D, and two two-sphere clumps E, F touching at both sub-sphere
  // pairs (one particle contact). Linear law, no damping, at rest: f = kn overlap.
  Material m;
  m.model = ContactModel::linear;
  m.kn = 1e5;
  m.ks = 0;
  m.friction = 0;
  m.damping_ratio = 0;
  World w;
  const int mat = w.add_material(m);
  const int ball = w.add_template(make_clump_template("ball", {{Vec3::Zero(), 1e-3}}));
  const int pair = w.add_template(make_clump_template("pair", {{Vec3(0, -1e-3, 0), 1e-3}, {Vec3(0, 1e-3, 0), 1e-3}}));
  const double d1 = 1e-5, d2 = 3e-5, d3 = 2e-5;  // overlaps A-B, B-C, E-F
  w.add_body(ball, mat, Vec3(0, 0, 0), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
  w.add_body(ball, mat, Vec3(2e-3 - d1, 0, 0), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
  w.add_body(ball, mat, Vec3(4e-3 - d1 - d2, 0, 0), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
  w.add_body(ball, mat, Vec3(0, 10e-3, 0), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
  // the pair's body frame is principal: its spheres lie along body x; side by side in y
  w.add_body(pair, mat, Vec3(0, 0, 10e-3), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
  w.add_body(pair, mat, Vec3(0, 2e-3 - d3, 10e-3), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
  w.settings.dt = 1e-9;
  w.finalize();
  w.step();  // forces at the initial positions
  // Zm = (2 Nc - N1) / (Np - N0 - N1) = (2*3 - 4) / (6 - 1 - 4) = 2
  CHECK(mechanical_coordination_number(w) == Approx(2.0));
  CHECK(particle_contact_numbers(w) == std::vector<int>{1, 2, 1, 0, 1, 1});
  const double f1 = m.kn * d1, f2 = m.kn * d2, f3 = m.kn * d3;
  const double body = (f1 * f1 + (f2 - f1) * (f2 - f1) + f2 * f2 + 0 + 2 * (2 * f3) * (2 * f3)) / 6;
  const double contact = (f1 * f1 + f2 * f2 + 2 * f3 * f3) / 4;
  CHECK(unbalanced_force_index(w) == Approx(std::sqrt(body / contact)).epsilon(1e-6));
}

TEST_CASE("the mean normal stiffness: kn for linear contacts, 2 E* sqrt(R* overlap) for Hertz", "[analysis]") {
  // A chain A-B-C of equal balls on a wall (whose contact is left out), at rest.
  for (const ContactModel model : {ContactModel::linear, ContactModel::hertz_mindlin}) {
    Material m;
    m.model = model;
    m.kn = 1e5;
    m.friction = 0;
    m.damping_ratio = 0;
    World w;
    const int mat = w.add_material(m);
    Material wall_material = m;
    wall_material.young = 1e9;  // a softer wall: its contact would lower the mean
    wall_material.kn = 1e3;
    const int wall_mat = w.add_material(wall_material);
    const int ball = w.add_template(make_clump_template("ball", {{Vec3::Zero(), 1e-3}}));
    const double d1 = 1e-6, d2 = 4e-6;  // overlaps A-B, B-C
    w.add_body(ball, mat, Vec3(0, 0, 0), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
    w.add_body(ball, mat, Vec3(2e-3 - d1, 0, 0), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
    w.add_body(ball, mat, Vec3(4e-3 - d1 - d2, 0, 0), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
    Wall floor;
    floor.axis = 2;
    floor.side = 0;
    floor.position = -1e-3 + 2e-6;
    floor.material = wall_mat;
    w.add_wall(floor);
    w.settings.dt = 1e-9;
    w.finalize();
    w.step();
    if (model == ContactModel::linear) {
      CHECK(mean_normal_stiffness(w) == m.kn);
    } else {
      const double e_star = m.young / (2 * (1 - m.poisson * m.poisson)), r_star = 0.5e-3;
      const double expected = 0.5 * (2 * e_star * std::sqrt(r_star * d1) + 2 * e_star * std::sqrt(r_star * d2));
      CHECK(mean_normal_stiffness(w) == Approx(expected).epsilon(1e-6));
    }
  }
}

TEST_CASE("Hertz kappa at shearing falls as p^(-2/3) over a decade of pressure", "[analysis][lab]") {
  // Hertz: overlap ~ (f / E* sqrt R*)^(2/3) and f ~ p d50^2, so Sn = 2 E* sqrt(R* overlap)
  // ~ p^(1/3) and kappa = Sn / (p d50) ~ p^(-2/3): a decade of p divides kappa by
  // 10^(2/3) = 4.64, up to what the packing's geometry changes (its coordination rises a
  // little); the time step's fixed stiffness would divide it by 10. Measured: 6,025 and
  // 1,286, a ratio of 4.69.
  std::vector<double> kappa;
  for (const double p : {1e5, 1e6}) {
    ShearDef shear;
    shear.path = ShearPath::triaxial_compression;
    shear.max_steps = 1;
    RunDef def = test::small_run_def(shear);
    def.material.model = ContactModel::hertz_mindlin;
    def.material.young = 7e10;
    def.wall_material->model = ContactModel::hertz_mindlin;
    def.wall_material->young = 7e10;
    for (StageDef& st : def.stages)
      if (auto* c = std::get_if<ConsolidationDef>(&st)) c->stress = p;
    Specimen sp = build_specimen(def);
    kappa.push_back(run_stages(def, sp, {}).kappa);
  }
  INFO("kappa " << kappa[0] << " at 100 kPa, " << kappa[1] << " at 1 MPa");
  CHECK(kappa[0] / kappa[1] == Approx(std::pow(10.0, 2.0 / 3.0)).epsilon(0.05));
}

TEST_CASE("Love-Weber stress of a consolidated specimen agrees with the wall stresses", "[analysis][stress]") {
  for (bool clumps : {false, true}) {
    Specimen sp = consolidated(clumps);
    const World& w = *sp.world;
    const Vec3 walls = wall_stresses(w, sp.box);
    const Mat3 lw = love_weber_stress(w, box_lengths(w, sp.box).prod());
    INFO((clumps ? "clumps" : "spheres") << ": walls " << walls.transpose() << " Pa, Love-Weber diagonal "
                                         << lw.diagonal().transpose() << " Pa, Iuf " << unbalanced_force_index(w));
    for (int k = 0; k < 3; ++k) CHECK(std::abs(lw(k, k) / walls[k] - 1) < 0.05);
    // in equilibrium the specimen's moment vanishes: no antisymmetric part overall
    CHECK(antisymmetric_axial(lw).norm() < 0.01 * walls.mean());
    // each particle's antisymmetric part is its contact moment (seed 001 eq. 3.16)
    const ParticleStress ps = particle_stresses(w);
    for (int p = 0; p < w.body_count(); ++p) {
      const double v = w.templates[w.body_template[p]].volume;
      const Vec3 expect = -ps.moment[p] / (2 * v);  // compression positive flips the sign
      CHECK((antisymmetric_axial(ps.sigma[p]) - expect).norm() <= 1e-9 * (ps.sigma[p].norm() + 1));
    }
  }
}

TEST_CASE("local void ratios: the cells fill the box", "[analysis]") {
  Specimen sp = consolidated(true);
  const World& w = *sp.world;
  const std::vector<double> e = local_void_ratios(w);
  double cells = 0, solid = 0;
  for (int i = 0; i < w.body_count(); ++i) {
    const double v = w.templates[w.body_template[i]].volume;
    CHECK(e[i] > 0);
    cells += (e[i] + 1) * v;
    solid += v;
  }
  const double box = box_lengths(w, sp.box).prod();
  CHECK(cells == Approx(box).epsilon(1e-9));
  CHECK(cells / solid - 1 == Approx(void_ratio(w, sp.box, solid)).epsilon(1e-9));
}

TEST_CASE("D2min is zero for an affine motion and |delta|^2 for one displaced particle", "[analysis]") {
  std::vector<Vec3> x0;
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j)
      for (int k = 0; k < 7; ++k) x0.emplace_back(i, j, k);
  Mat3 f;
  f << 1.02, 0.05, 0, -0.01, 0.97, 0.02, 0, 0.03, 1.01;
  std::vector<Vec3> x1;
  for (const Vec3& x : x0) x1.push_back(f * x + Vec3(0.3, -0.2, 0.1));
  const std::vector<double> affine = nonaffine_d2min(x0, x1, 1.5);
  for (double d : affine) CHECK(d == Approx(0.0).margin(1e-20));
  // the centre particle (3, 3, 3) moves off the map; its 18 neighbours (faces and edges)
  // lie symmetrically, so the best map is f and D2min = |delta|^2
  const size_t centre = (3 * 7 + 3) * 7 + 3;
  const Vec3 delta(0.05, -0.02, 0.01);
  x1[centre] += delta;
  const std::vector<double> one = nonaffine_d2min(x0, x1, 1.5);
  CHECK(one[centre] == Approx(delta.squaredNorm()).epsilon(1e-9));
  CHECK(one[0] == Approx(0.0).margin(1e-20));  // a corner, far away
}

TEST_CASE("granlab band on a CSV recovers a planted band and refuses a bad file", "[analysis][band][cli]") {
  const fs::path dir = scratch("band_csv");
  {
    std::ofstream csv(dir / "field.csv");
    csv << "# a planted band at 60 deg in the X1-X3 view, 6 d50 thick\nx,y,z,rx,ry,rz,d\n";
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0, 0.05);
    const double a = 60 * M_PI / 180;
    const Vec3 n(std::cos(a), 0, -std::sin(a));
    for (int i = 0; i < 40; ++i)
      for (int j = 0; j < 5; ++j)
        for (int k = 0; k < 40; ++k) {
          const Vec3 x((i - 19.5) * 2e-3, (j - 2) * 2e-3, (k - 19.5) * 2e-3);
          const double spin = std::abs(n.dot(x)) < 6e-3 ? 0.2 : 0.0;
          csv << x.x() << ',' << x.y() << ',' << x.z() << ',' << noise(rng) << ',' << spin + noise(rng) << ','
              << noise(rng) << ",0.002\n";
        }
  }
  REQUIRE(granlab_cli({"band", (dir / "field.csv").string(), "-o", (dir / "out").string(), "--no-plots"}, dir).status == 0);
  const Json j = read_json_file((dir / "out" / "band.json").string());
  const Json& v = j["views"]["X1-X3"];
  CHECK(v["detected"].get<bool>());
  CHECK(std::abs(v["inclination_deg"].get<double>() - 60) < 2);
  CHECK(std::abs(v["thickness_d50"].get<double>() - 6) < 1.2);
  CHECK(std::abs(v["width_fwhm_d50"].get<double>() - 6) < 1.2);
  CHECK(v.contains("confidence"));
  CHECK(v["rotation_ratio"].get<double>() > 2);  // about 0.2 / 0.04 about X2
  CHECK(j["pattern"] == "prism");
  // five grains across X2 (a grid of pitch d: the span is 5 d50), less than the band's 6 d50:
  // the prism is the field's shape, and band.json says the pattern cannot tell
  CHECK(j["extent_d50"][0].get<double>() == Approx(40).epsilon(1e-9));
  CHECK(j["extent_d50"][1].get<double>() == Approx(5).epsilon(1e-9));
  CHECK_FALSE(j["pattern_testable"].get<bool>());
  // inside |r| is about 0.2, outside about 0.08 (three components of noise 0.05)
  CHECK(j["inside_outside"]["rotation_rad"]["ratio"].get<double>() > 2);
  // seed 000's ranges beside the ratios
  CHECK(j["inside_outside"]["published"]["rotation_ratio"]["seed_000"] == Json({5, 17}));
  CHECK(j["height_profile_removed"].get<bool>());
  // the plain search on request, said in band.json; this band crosses the field, so the
  // two agree
  REQUIRE(granlab_cli({"band", (dir / "field.csv").string(), "-o", (dir / "plain").string(), "--no-plots", "--keep-height-profile"},
                      dir)
              .status == 0);
  const Json plain = read_json_file((dir / "plain" / "band.json").string());
  CHECK_FALSE(plain["height_profile_removed"].get<bool>());
  CHECK(std::abs(plain["views"]["X1-X3"]["inclination_deg"].get<double>() - 60) < 2);

  std::ofstream(dir / "bad.csv") << "x,y,z,rx,ry,d\n0,0,0,0,0,1\n";
  const CliResult bad = granlab_cli({"band", (dir / "bad.csv").string(), "-o", (dir / "bad_out").string()}, dir);
  CHECK(bad.status == 2);
  const std::string& msg = bad.err;
  CHECK(msg.find("rz") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "bad_out"));
}

TEST_CASE("a run's results.h5 frames hold the fields the band analysis reads", "[analysis][band]") {
  const fs::path dir = scratch("band_h5");
  const Json c = small_run(R"({"type": "shear", "path": "triaxial_compression", "inertial_number": 1e-3, "axial_strain": 0.01})");
  run_to_folder(read_run(c), c, (dir / "run").string(), {});
  const BandSource s = read_band_source_h5((dir / "run" / "results.h5").string());
  REQUIRE(s.field.position.size() == 216);
  CHECK(s.frame == s.frames - 1);
  CHECK(s.displacement.size() == 216);
  REQUIRE(s.friction.size() == 216);
  REQUIRE(s.contacts.size() == 216);
  REQUIRE(s.void_ratio.size() == 216);
  REQUIRE(s.antisymmetric_stress.size() == 216);
  double friction = 0, contacts = 0;
  for (size_t i = 0; i < 216; ++i) {
    CHECK(s.friction[i] >= 0);
    CHECK(s.void_ratio[i] > 0);
    CHECK(s.antisymmetric_stress[i] >= 0);
    friction += s.friction[i];
    contacts += s.contacts[i];
  }
  CHECK(friction > 0);              // sliding during shearing dissipates
  CHECK(contacts / 216 > 2);        // a consolidated packing
  // the increment between the two frames
  const BandSource inc = read_band_source_h5((dir / "run" / "results.h5").string(), 1, 0);
  CHECK(inc.field.rotation[0] != s.field.rotation[0]);
}
