// The laboratory: servo step response, b and sigma3 tracking, campaigns (resume, bad
// input, failed runs leave completed results alone).
#include "analysis/micro_measures.hpp"
#include "app/band_tool.hpp"
#include "app/campaign.hpp"
#include "app/config/run_config.hpp"
#include "app/run_folder.hpp"
#include "lab/run.hpp"
#include "lab/servo.hpp"
#include "lab/loose_specimen.hpp"
#include "cli.hpp"
#include "harness.hpp"
#include "lab_fixtures.hpp"

#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace granlab;
using granlab::test::CliResult;
using granlab::test::granlab_cli;
using granlab::test::small_run;
using granlab::test::small_run_def;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) { return test::scratch("lab", name); }

CliResult granlab_run(const Json& campaign, const fs::path& out, const std::string& name = "campaign.json") {
  const fs::path file = out.parent_path() / name;
  std::ofstream(file) << campaign.dump(2);
  return granlab_cli({"run", "-q", file.string(), "-o", out.string()}, out.parent_path());
}

// 216 four-sphere clumps (their packing density depends on the compaction friction more
// than spheres') prepared at 100 kPa by `p`, its trials compacted at I = 1e-2
PrepareDef clump_prepare() {
  PrepareDef p;
  p.stress = 1e5;
  p.tolerance = 0.004;
  p.rate.inertial_number = 1e-2;
  return p;
}

RunDef clumps_prepared(const PrepareDef& p) {
  RunDef r = small_run_def();
  r.specimen.templates = {{"ball", test::tetra4()}};
  r.stages = {p};
  return r;
}

}  // namespace

TEST_CASE("a loose specimen of side ratios 2 : 1 : 1 is a prism of that shape, every site inside", "[lab]") {
  for (const Vec3& aspect : {Vec3(1, 1, 1), Vec3(2, 1, 1), Vec3(1, 0.5, 1)}) {
    World w;
    const int mat = w.add_material(Material{});
    LooseSpecimenDef def;
    def.bodies = 250;
    def.templates = {w.add_template(test::sphere_template(0.5e-3))};
    def.material = def.wall_material = mat;
    def.aspect = aspect;
    add_loose_specimen(w, def);
    REQUIRE(w.body_count() == 250);
    const WallBox box = find_wall_box(w);
    Vec3 l;
    for (int a = 0; a < 3; ++a) l[a] = w.walls[box.hi[a]].position - w.walls[box.lo[a]].position;
    INFO("aspect " << aspect.transpose() << ", box " << l.transpose());
    // whole lattice sites: the ratios hold to one site in about seven
    for (int a = 0; a < 3; ++a) CHECK(l[a] / l.maxCoeff() == Approx(aspect[a] / aspect.maxCoeff()).epsilon(0.2));
    // enough lattice sites for the bodies, and not many more (7^3 = 343 for a cube of 250)
    const double site = 2 * 0.5e-3 * def.spacing_factor;
    long sites = 1;
    for (int a = 0; a < 3; ++a) sites *= std::lround(l[a] / site);
    CHECK(sites >= 250);
    CHECK(sites < 1.4 * 250);
    for (int i = 0; i < w.body_count(); ++i)
      for (int a = 0; a < 3; ++a) {
        CHECK(w.position[i][a] - 0.5e-3 > w.walls[box.lo[a]].position);
        CHECK(w.position[i][a] + 0.5e-3 < w.walls[box.hi[a]].position);
      }
  }
}

TEST_CASE("plane strain keeps eps2 = 0 and measures b, constant volume keeps V", "[lab]") {
  ShearDef constant_volume = test::shear_def(ShearPath::constant_volume, 0.01);
  constant_volume.plane_strain = true;
  for (const ShearDef& shear : {test::shear_def(ShearPath::plane_strain, 0.01), constant_volume}) {
    const RunDef def = small_run_def(shear);
    Specimen sp = build_specimen(def);
    MacroState last;
    std::vector<double> b_values;  // past 0.5 % of axial strain
    RunCallbacks cb;
    cb.record = [&](const MacroRow& r) {
      if (!std::holds_alternative<ShearDef>(def.stages[r.stage])) return;
      last = r.state;
      if (r.state.eps[0] > 0.005) b_values.push_back(r.state.b);
    };
    const RunSummary s = run_stages(def, sp, cb);
    INFO(shear_path_name(shear.path));
    // servo errors only for the targets a servo holds (null in summary.json otherwise)
    CHECK(s.servo_sigma3 == (shear.path != ShearPath::constant_volume));
    CHECK_FALSE(s.servo_b);
    CHECK(last.eps[0] >= 0.0099);
    CHECK(std::abs(last.eps[1]) < 1e-12);
    if (shear.path == ShearPath::constant_volume) {
      CHECK(std::abs(last.eps_v) < 1e-6);
    } else {
      // plane strain raises sigma2 above sigma3; a single record of these 216 spheres
      // swings with their stick-slip (b from -0.3 to 0.7 between records), the median not
      REQUIRE(b_values.size() >= 5);
      std::nth_element(b_values.begin(), b_values.begin() + b_values.size() / 2, b_values.end());
      const double b_median = b_values[b_values.size() / 2];
      CHECK(b_median > 0.05);
      CHECK(b_median < 0.9);
    }
  }
}

TEST_CASE("a campaign skips complete runs, reruns changed ones, and never overwrites on failure", "[lab][campaign]") {
  const fs::path out = scratch("resume") / "out";
  Json c = small_run(R"({"type": "shear", "path": "triaxial_compression", "inertial_number": 1e-3, "axial_strain": 0.004})");
  c["sweep"] = {{"/specimen/seed", {5, 6}}};
  CliResult r = granlab_run(c, out);
  INFO(r.err);
  REQUIRE(r.status == 0);
  for (const char* run : {"seed=5", "seed=6"}) {
    CHECK(fs::exists(out / run / "macro.csv"));
    CHECK(fs::exists(out / run / "results.h5"));
    CHECK(fs::exists(out / run / "results.xmf"));
    CHECK(fs::exists(out / run / "summary.json"));
  }
  const auto stamp = fs::last_write_time(out / "seed=5" / "summary.json");
  r = granlab_run(c, out);
  CHECK(r.status == 0);
  CHECK(r.err.find("seed=5 is complete, skipped") != std::string::npos);
  CHECK(r.err.find("seed=6 is complete, skipped") != std::string::npos);
  CHECK(fs::last_write_time(out / "seed=5" / "summary.json") == stamp);
  // a new name or description is a label, not physics: the runs stay complete
  Json relabelled = c;
  relabelled["name"] = "renamed";
  relabelled["description"] = "the same runs, described again";
  r = granlab_run(relabelled, out, "relabelled.json");
  CHECK(r.status == 0);
  CHECK(r.err.find("seed=5 is complete, skipped") != std::string::npos);
  CHECK(r.err.find("seed=6 is complete, skipped") != std::string::npos);
  CHECK(fs::last_write_time(out / "seed=5" / "summary.json") == stamp);
  // change one run's config: only that one reruns
  c["sweep"] = {{"/specimen/seed", {5, 7}}};
  r = granlab_run(c, out);
  CHECK(r.err.find("seed=5 is complete, skipped") != std::string::npos);
  CHECK(fs::exists(out / "seed=7" / "summary.json"));
  // a run that fails (its compaction budget is too small) leaves the completed one alone
  Json bad = c;
  bad["stages"][0]["max_steps"] = 10;
  bad["sweep"] = {{"/specimen/seed", {5}}};
  bad["description"] = "changed";  // a new config for seed=5
  r = granlab_run(bad, out, "bad.json");
  CHECK(r.status == 1);
  CHECK(r.err.find("max_steps") != std::string::npos);
  CHECK(fs::last_write_time(out / "seed=5" / "summary.json") == stamp);
  CHECK(fs::exists(out / "seed=5.failed"));
}

TEST_CASE("bad campaigns fail with exit status 2 and the JSON path", "[lab][campaign]") {
  const fs::path out = scratch("bad") / "out";
  const Json good = small_run(R"({"type": "shear", "path": "true_triaxial", "b": 0.5, "axial_strain": 0.01})");
  struct Case {
    std::string pointer;
    Json value;
    std::string path;
  };
  const std::vector<Case> cases = {
      {"/stages/3/b", 1.5, "/stages/3/b"},
      {"/stages/3/b", -0.1, "/stages/3/b"},
      {"/material/kn", -1.0, "/material/kn"},
      {"/specimen/particles", 0, "/specimen/particles"},
      {"/specimen/grading/1/0", 0.001, "/specimen/grading/1/0"},
      {"/stages/3/colour", "red", "/stages/3/colour"},
      {"/stages/0/stress", "high", "/stages/0/stress"},
      {"/stages/3/path", "torsion", "/stages/3/path"},
      {"/specimen/aspect", Json::array({2, 0, 1}), "/specimen/aspect/1"},
      {"/stages/3/sigma3_boundary", "rubber", "/stages/3/sigma3_boundary"},
      {"/stages/3/membrane_cell", 0.5, "/stages/3/membrane_cell"},  // without a membrane
      {"/material/rolling_friction", -0.1, "/material/rolling_friction"},
      {"/material/rolling_stiffness", 0.5, "/material/rolling_stiffness"},  // without rolling friction
      {"/stages/0/rolling_friction", "none", "/stages/0/rolling_friction"},
  };
  for (const Case& k : cases) {
    Json c = good;
    c[Json::json_pointer(k.pointer)] = k.value;
    const CliResult r = granlab_run(c, out);
    INFO(k.pointer << " -> " << r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find(k.path + ":") != std::string::npos);
  }
  {
    // a membrane laid on at consolidation stays: the shear after it must use it, with its cells
    Json cv = good;
    cv["stages"][2]["sigma3_boundary"] = "membrane";
    cv["stages"][3] = {{"type", "shear"}, {"path", "constant_volume"}, {"axial_strain", 0.01}};
    struct Bad {
      Json shear;
      std::string path;
    };
    const std::vector<Bad> bad = {
        {cv["stages"][3], "/stages/3:"},  // on walls
        {Json{{"type", "shear"}, {"path", "constant_volume"}, {"axial_strain", 0.01}, {"sigma3_boundary", "membrane"},
              {"membrane_cell", 0.8}},
         "/stages/3/membrane_cell:"},
        {Json{{"type", "shear"}, {"path", "constant_volume"}, {"axial_strain", 0.01}, {"sigma3_boundary", "membrane"},
              {"volume_gain", 500}},
         "/stages/3/volume_gain:"},
        // the volume servo's options belong to a constant volume held by a membrane
        {Json{{"type", "shear"}, {"path", "plane_strain"}, {"axial_strain", 0.01}, {"sigma3_boundary", "membrane"},
              {"volume_integral", 0.01}},
         "/stages/3/volume_integral:"},
        // the sigma2 faces on a membrane need a path that controls their stress
        {Json{{"type", "shear"}, {"path", "plane_strain"}, {"axial_strain", 0.01}, {"sigma3_boundary", "membrane"},
              {"sigma2_boundary", "membrane"}},
         "/stages/3/sigma2_boundary:"},
        {Json{{"type", "shear"}, {"path", "constant_volume"}, {"axial_strain", 0.01}, {"sigma3_boundary", "membrane"},
              {"sigma2_boundary", "membrane"}},
         "/stages/3/sigma2_boundary:"},
        {Json{{"type", "shear"}, {"path", "constant_volume"}, {"axial_strain", 0.01}, {"sigma3_boundary", "membrane"},
              {"sigma2_boundary", "rubber"}},
         "/stages/3/sigma2_boundary:"},
    };
    for (const Bad& k : bad) {
      Json c = cv;
      c["stages"][3] = k.shear;
      const CliResult r = granlab_run(c, out);
      INFO(k.shear.dump() << " -> " << r.err);
      CHECK(r.status == 2);
      CHECK(r.err.find(k.path) != std::string::npos);
    }
    {
      // membranes on the sigma2 faces laid on at the consolidation stay for the shear
      Json two = good;
      two["stages"][2]["sigma3_boundary"] = "membrane";
      two["stages"][2]["sigma2_boundary"] = "membrane";
      two["stages"][3]["sigma3_boundary"] = "membrane";
      const CliResult r = granlab_run(two, out);
      INFO(r.err);
      CHECK(r.status == 2);
      CHECK(r.err.find("/stages/3:") != std::string::npos);
      CHECK(r.err.find("sigma2_boundary") != std::string::npos);
    }
    Json cell = good;  // a consolidation's membrane cell without its membrane
    cell["stages"][2]["membrane_cell"] = 0.5;
    const CliResult r = granlab_run(cell, out);
    INFO(r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find("/stages/2/membrane_cell:") != std::string::npos);
  }
  Json c = good;
  c["sweep"] = {{"/stages/9/b", {0.1}}};
  const CliResult r = granlab_run(c, out);
  CHECK(r.status == 2);
  CHECK(r.err.find("/sweep/~1stages~19~1b") != std::string::npos);
  Json d = good;
  d["sweep"] = {{"/stages/3/b", {0.25, 2.0}}};
  const CliResult r2 = granlab_run(d, out);
  CHECK(r2.status == 2);
  CHECK(r2.err.find("/stages/3/b:") != std::string::npos);
  CHECK(r2.err.find("b=2") != std::string::npos);
  CHECK(!fs::exists(out / "b=0.25"));  // nothing ran
}

TEST_CASE("prepare reaches a requested e0 at p0 by the compaction friction, or says what it can reach", "[lab]") {
  PrepareDef prepare = clump_prepare();
  prepare.void_ratio = 0.3;
  const RunDef unreachable = clumps_prepared(prepare);
  // far denser than 216 spheres in a box can be: the message says what the range gives
  Specimen sp0 = build_specimen(unreachable);
  std::string msg;
  try {
    run_stages(unreachable, sp0, {});
  } catch (const std::runtime_error& e) {
    msg = e.what();
  }
  INFO(msg);
  REQUIRE(msg.find("is not reached") != std::string::npos);
  const size_t at = msg.find("gives e = ");
  REQUIRE(at != std::string::npos);
  double e_lo = 0, e_hi = 0;
  REQUIRE(std::sscanf(msg.c_str() + at, "gives e = %lf..%lf", &e_lo, &e_hi) == 2);
  REQUIRE(e_hi > e_lo);  // frictionless compaction is denser, full friction looser

  // a target inside that range is reached, by a friction strictly inside (0, 0.5)
  const double target = 0.5 * (e_lo + e_hi), tolerance = 0.25 * (e_hi - e_lo);
  prepare.void_ratio = target;
  prepare.tolerance = tolerance;
  RunDef def = clumps_prepared(prepare);
  Specimen sp = build_specimen(def);
  const RunSummary s = run_stages(def, sp, {});
  INFO("range " << e_lo << ".." << e_hi << ", target " << target << ": e reached " << s.prepared_void_ratio
                << " with compaction friction " << s.compaction_friction);
  CHECK(std::abs(s.prepared_void_ratio - target) <= tolerance);
  CHECK(s.final_void_ratio == Approx(s.prepared_void_ratio).epsilon(1e-3));
  CHECK(s.compaction_friction > 0);
  CHECK(s.compaction_friction < 0.5);
  const Vec3 sig = wall_stresses(*sp.world, sp.box);
  for (int k = 0; k < 3; ++k) CHECK(std::abs(sig[k] / 1e5 - 1) < 0.01);
  CHECK(unbalanced_force_index(*sp.world) < 0.02);

  // stricter settle criteria reach the trials: the specimen handed on holds the stress to
  // 0.2 % with an unbalanced force index under 0.005 (the defaults ask 1 % and 0.02)
  prepare.settle_tolerance = 0.002;
  prepare.settle_unbalanced = 0.005;
  def.stages = {prepare};
  Specimen strict = build_specimen(def);
  const RunSummary ss = run_stages(def, strict, {});
  CHECK(std::abs(ss.prepared_void_ratio - target) <= tolerance);
  const Vec3 sig2 = wall_stresses(*strict.world, strict.box);
  for (int k = 0; k < 3; ++k) CHECK(std::abs(sig2[k] / 1e5 - 1) < 0.002);
  CHECK(unbalanced_force_index(*strict.world) < 0.005);
}

TEST_CASE("prepare reaches a relative density between the specimen's own densest and loosest packings", "[lab]") {
  // Dr = 1 is the frictionless trial itself, Dr = 0.5 the
  // middle of the range its two end trials measure (friction 0 and 0.5)
  PrepareDef prepare = clump_prepare();
  prepare.relative_density = 1.0;
  prepare.friction = std::pair{0.0, 0.5};
  RunDef def = clumps_prepared(prepare);
  Specimen sp1 = build_specimen(def);
  const RunSummary densest = run_stages(def, sp1, {});
  const double e_d = densest.prepared_e_densest, e_l = densest.prepared_e_loosest;
  INFO("the specimen's range: e " << e_d << " (friction 0) to " << e_l << " (friction 0.5)");
  REQUIRE(e_l > e_d + 0.02);  // friction's looseness is measured, not assumed
  CHECK(densest.prepared_void_ratio == e_d);
  CHECK(densest.compaction_friction == 0);
  CHECK(densest.prepared_relative_density == 1);

  prepare.relative_density = 0.5;
  prepare.tolerance = 0.15 * (e_l - e_d);
  def.stages = {prepare};
  Specimen sp = build_specimen(def);
  const RunSummary mid = run_stages(def, sp, {});
  INFO("Dr 0.5: e " << mid.prepared_void_ratio << " (Dr " << mid.prepared_relative_density << ") with compaction friction "
                    << mid.compaction_friction);
  CHECK(mid.prepared_e_densest == e_d);  // the same two end trials, to the bit
  CHECK(mid.prepared_e_loosest == e_l);
  CHECK(std::abs(mid.prepared_void_ratio - 0.5 * (e_d + e_l)) <= prepare.tolerance);
  CHECK(mid.prepared_relative_density == Approx((e_l - mid.prepared_void_ratio) / (e_l - e_d)));
  CHECK(std::abs(mid.prepared_relative_density - 0.5) <= 0.15);
  CHECK(mid.compaction_friction > 0);
  CHECK(mid.compaction_friction < 0.5);
  CHECK(mid.final_void_ratio == Approx(mid.prepared_void_ratio).epsilon(1e-3));

  // false position reaches the dense target Dr = 0.9 within 4 % of the range in the
  // default 8 trials, by a friction strictly inside the bracket's first half
  prepare.relative_density = 0.9;
  prepare.tolerance = 0.04 * (e_l - e_d);
  prepare.search = PrepareSearch::false_position;
  def.stages = {prepare};
  Specimen fp = build_specimen(def);
  const RunSummary dense = run_stages(def, fp, {});
  INFO("Dr 0.9 by false position: e " << dense.prepared_void_ratio << " (Dr " << dense.prepared_relative_density
                                      << ") with compaction friction " << dense.compaction_friction);
  CHECK(dense.prepared_e_densest == e_d);
  CHECK(std::abs(dense.prepared_relative_density - 0.9) <= 0.04);
  CHECK(dense.compaction_friction > 0);
  CHECK(dense.compaction_friction < 0.25);
}

TEST_CASE("a slab compacted until every axis passes the stress is dense along all three, where by the mean its thin axis can end it loose", "[lab]") {
  // 216 spheres in a slab 3 : 0.4 : 2 (about two grains thick), compacted frictionless at
  // I = 1e-2: on packing seed 6 the thin axis jams first, and its wall stress alone (211
  // kPa, the others 88 and 1 kPa when written) lifts the mean past 100 kPa at e 2.0; by
  // every axis the same specimen goes on to e 0.99. (Seeds 5 and 7 jam less: 90-92 kPa
  // on the weakest axis, e 1.06 against 1.02.)
  RunDef def = small_run_def();
  def.specimen.aspect = {3, 0.4, 2};
  def.specimen.seed = 6;
  CompactionDef mean = std::get<CompactionDef>(def.stages[0]), every = mean;
  every.until = CompactionEnd::every_axis;
  def.stages = {mean};
  Specimen sm = build_specimen(def);
  const RunSummary rm = run_stages(def, sm, {});
  def.stages = {every};
  Specimen se = build_specimen(def);
  const RunSummary re = run_stages(def, se, {});
  const Vec3 sig_m = wall_stresses(*sm.world, sm.box), sig_e = wall_stresses(*se.world, se.box);
  INFO("mean_stress: e " << rm.final_void_ratio << ", wall stresses " << sig_m.transpose() << "; every_axis: e "
                         << re.final_void_ratio << ", wall stresses " << sig_e.transpose());
  CHECK(sig_m.mean() >= 1e5);
  CHECK(sig_m.minCoeff() < 0.5e5);  // the jam this option is for
  CHECK(sig_e.minCoeff() >= 1e5);
  CHECK(re.final_void_ratio < rm.final_void_ratio - 0.5);
}

TEST_CASE("the quick example: a stress peak, dilation, sigma3 within 1 % and b within 0.01, and its report", "[lab][example]") {
  const fs::path out = scratch("quick") / "quick";
  REQUIRE(granlab_cli({"run", "-q", std::string(GRANLAB_SOURCE_DIR) + "/examples/quick_true_triaxial.json", "-o", out.string()},
                      out.parent_path())
              .status == 0);
  const Json s = read_json_file((out / "run" / "summary.json").string());
  INFO(s.dump());
  CHECK(s["max_sigma3_error"].get<double>() < 0.01);
  CHECK(s["max_b_error"].get<double>() < 0.01);
  CHECK(s["kappa"].get<double>() >= 1e4);
  CHECK(s["inertial_number"].get<double>() <= 1e-3);
  CHECK(s["psi_max_deg"].get<double>() > 5);  // dilation
  // the peak: sin(phi_mob) at the end lies clearly below its maximum
  std::ifstream macro(out / "run" / "macro.csv");
  std::string line, last;
  while (std::getline(macro, line))
    if (!line.empty()) last = line;
  std::vector<std::string> cells;
  std::stringstream ss(last);
  for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  const double sin_end = std::stod(cells[11]), eps_v_end = std::stod(cells[6]);
  const double sin_max = std::sin(s["phi_max_deg"].get<double>() * M_PI / 180);
  CHECK(sin_end < 0.95 * sin_max);
  CHECK(eps_v_end > 0.01);
  CHECK(s["eps_a_at_peak"].get<double>() < 0.09);
  // the report page for it
  const std::vector<std::string> report = {"report", out.string()};
  REQUIRE(granlab_cli(report, out.parent_path()).status == 0);
  CHECK(fs::exists(out / "report.html"));
  {
    std::ifstream md(out / "report.md");
    const std::string page((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
    CHECK(page.find("| sigma3 faces |") != std::string::npos);
    CHECK(page.find("| walls |") != std::string::npos);  // the quick example's sigma3 walls
    CHECK(page.find("| mu_r |") != std::string::npos);   // rolling friction, 0 here
    CHECK(page.find("| tetra4 | 0 |") != std::string::npos);
  }
  CHECK(fs::exists(out / "run" / "band" / "band.json"));
  CHECK(fs::exists(out / "plots" / "sin_phi.png"));
  // a band.json from an earlier detection (no "detector"), though newer than results.h5,
  // is redone by the next report
  Json stale = read_json_file((out / "run" / "band" / "band.json").string());
  CHECK(stale["detector"].get<int>() == kBandDetectorVersion);
  stale.erase("detector");
  stale["views"]["X1-X3"]["inclination_deg"] = 1.0;
  std::ofstream(out / "run" / "band" / "band.json") << stale.dump();
  REQUIRE(granlab_cli(report, out.parent_path()).status == 0);
  const Json redone = read_json_file((out / "run" / "band" / "band.json").string());
  CHECK(redone["detector"].get<int>() == kBandDetectorVersion);
  CHECK(redone["views"]["X1-X3"]["inclination_deg"].get<double>() > 1.0);
}

TEST_CASE("every example campaign reads and expands: the examples are valid configs", "[lab][campaign][example]") {
  int campaigns = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(GRANLAB_SOURCE_DIR) / "examples")) {
    if (entry.path().extension() != ".json") continue;
    INFO(entry.path().string());
    const Json c = read_json_file(entry.path().string());
    std::vector<CampaignRun> runs;
    CHECK_NOTHROW(runs = expand_campaign(c));
    CHECK(!runs.empty());
    ++campaigns;
  }
  CHECK(campaigns >= 7);
}

TEST_CASE("rolling friction set to 0 for the compaction packs the same specimen, and sheared with it, spheres are stronger", "[lab][rolling]") {
  // Spheres resist rolling only through rolling resistance: with mu_r = 0.3 (and the
  // compaction at mu_r = 0, restored after it) the same specimen shears to a clearly
  // higher peak friction (Iwashita & Oda 1998): 22 against 44 deg when written.
  const RunDef a = small_run_def(test::shear_def(ShearPath::triaxial_compression, 0.05));
  RunDef b = a;
  b.material.rolling_friction = 0.3;
  std::get<CompactionDef>(b.stages[0]).rolling_friction = 0.0;
  Specimen sa = build_specimen(a), sb = build_specimen(b);
  // the last record of the compaction stage (stage 0) of each
  std::vector<MacroState> packed(2);
  RunCallbacks ca, cb;
  ca.record = [&](const MacroRow& r) { if (r.stage == 0) packed[0] = r.state; };
  cb.record = [&](const MacroRow& r) { if (r.stage == 0) packed[1] = r.state; };
  const RunSummary ra = run_stages(a, sa, ca), rb = run_stages(b, sb, cb);
  INFO("compacted e " << packed[0].void_ratio << " and " << packed[1].void_ratio << ", phi_max " << ra.phi_max_deg
                      << " and " << rb.phi_max_deg << " deg");
  // a pair with cap 0 turns freely: the compaction is the same, step by step
  CHECK(packed[1].step == packed[0].step);
  CHECK(packed[1].void_ratio == packed[0].void_ratio);
  CHECK(packed[1].sigma == packed[0].sigma);
  CHECK(rb.phi_max_deg > ra.phi_max_deg + 5);
}

TEST_CASE("a shear stage's ramp starts the platens from rest: the strain is quadratic in time over the ramp, linear after", "[lab]") {
  // The platens' speed rises linearly over R = 2 ramp_strain / (rate dt) steps: after m
  // steps eps1 = rate dt m (m + 1) / (2 R) while m <= R, and ramp_strain (R + 1) / R plus
  // rate dt per step after. Without the ramp the platens start at full speed, and the
  // first tenth of a percent is the inertial transient of grains set moving at once.
  ShearDef shear = test::shear_def(ShearPath::triaxial_compression, 0.004);
  shear.rate.inertial_number = 5e-3;
  struct Row { long m; double eps1, ratio; };
  auto rows_of = [&](double ramp) {
    shear.ramp_strain = ramp;
    const RunDef def = small_run_def(shear);
    Specimen sp = build_specimen(def);
    std::vector<Row> rows;
    long first = -1;
    RunCallbacks cb;
    cb.record = [&](const MacroRow& r) {
      if (r.stage != 3) return;
      if (first < 0) first = static_cast<long>(r.state.step);  // the first record is the shear's start, eps1 0
      rows.push_back({static_cast<long>(r.state.step) - first, r.state.eps[0], r.state.sigma[0] / r.state.sigma[2]});
    };
    run_stages(def, sp, cb);
    return rows;
  };
  const std::vector<Row> full = rows_of(0), ramped = rows_of(0.001);
  REQUIRE(full.size() > 10);
  const Row& f = full[full.size() - 2];  // the last is measured once the platens stop
  const double per_step = f.eps1 / static_cast<double>(f.m);  // rate dt
  for (const Row& r : full) CHECK(r.eps1 == Approx(per_step * static_cast<double>(r.m)).epsilon(1e-9));
  const double R = 2 * 0.001 / per_step;
  INFO("ramp steps " << R);
  REQUIRE(R > 200);
  int in_ramp = 0, after = 0;
  for (size_t k = 0; k + 1 < ramped.size(); ++k) {
    const Row& r = ramped[k];
    const double m = static_cast<double>(r.m);
    // the step at which the ramp ends has the full rate: the ramp's sum runs to m < R
    const long last_ramp = static_cast<long>(std::ceil(R)) - 1;
    const double want = r.m <= last_ramp ? per_step * m * (m + 1) / (2 * R)
                                         : per_step * (static_cast<double>(last_ramp) * (last_ramp + 1) / (2 * R) + (m - last_ramp));
    CHECK(r.eps1 == Approx(want).epsilon(1e-9));
    (r.m <= last_ramp ? in_ramp : after) += 1;
  }
  CHECK(in_ramp > 5);
  CHECK(after > 5);
  // the start's overshoot of the stress ratio, read at the same strains (to 0.05 %)
  auto peak_early = [](const std::vector<Row>& rows) {
    double p = 0;
    for (const Row& r : rows)
      if (r.eps1 <= 5e-4) p = std::max(p, r.ratio);
    return p;
  };
  INFO("sigma1 / sigma3 to 0.05 %: full speed " << peak_early(full) << ", ramped " << peak_early(ramped));
  // measured: 1.68 at full speed, 1.50 ramped
  CHECK(peak_early(ramped) < 0.95 * peak_early(full));
}
