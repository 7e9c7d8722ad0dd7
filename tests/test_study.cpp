// The seed study (examples/seed_study/): its campaigns read, one short run of each
// completes, and `granlab study` judges the papers' conclusions from them.
#include "analysis/failure_criteria.hpp"
#include "app/campaign.hpp"
#include "app/config/json_reader.hpp"
#include "app/output_folder.hpp"
#include "cli.hpp"
#include "csv_table.hpp"
#include "lab_fixtures.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

using namespace granlab;
using granlab::test::granlab_cli;
namespace fs = std::filesystem;

namespace {

const fs::path kSource = GRANLAB_SOURCE_DIR;

// The campaign of `file` in short: 150 grains, sheared to 0.5 %, the sweep given.
Json shortened(const fs::path& file, const Json& sweep) {
  Json c = read_json_file(file.string());
  c["specimen"]["particles"] = 150;
  c["stages"].back()["axial_strain"] = 0.005;
  c["output"] = {{"record_every", 50}, {"frames", 2}};
  c["sweep"] = sweep;
  // 150 grains make a slab one or two grains across X2, loose by its walls: its e0 target
  // (a prepare stage's) moves to what such a box reaches (e 0.77-1.05 over the shapes
  // without rolling resistance; with mu_r 0.3, P1 spheres no denser than 1.02)
  if (c["stages"][0]["type"] == "prepare") c["stages"][0]["void_ratio"] = 1.0, c["stages"][0]["tolerance"] = 0.05;
  return c;
}

}  // namespace

TEST_CASE("the seed study's campaigns read, one short run of each completes, and granlab study judges them", "[study][slow]") {
  // the campaigns as committed: every run valid
  const struct {
    const char* file;
    const char* folder;
    size_t runs;
  } campaigns[] = {// the study's, on the localising set-up (rolling resistance 0.3; examples/seed_study/run.sh)
                   {"examples/seed_study/plane_strain_rolling_03.json", "plane_strain", 8},
                   {"examples/seed_study/b_sweep_rolling_03.json", "b_sweep", 40},
                   {"examples/seed_study/shapes_rolling_03.json", "shapes", 24},
                   {"examples/seed_study/confinement_rolling_03.json", "confinement", 24},
                   {"examples/seed_study/constant_volume_rolling_03.json", "constant_volume", 8},
                   // the same campaigns without rolling resistance (the study of sessions 14-19)
                   {"examples/localising_slab_seeds.json", "plane_strain", 8},
                   {"examples/seed_study/b_sweep.json", "b_sweep", 40},
                   {"examples/seed_study/shapes.json", "shapes", 24},
                   {"examples/seed_study/confinement.json", "confinement", 24},
                   {"examples/seed_study/constant_volume.json", "constant_volume", 8},
                   // candidate set-ups tried for issue 18's item 2
                   {"examples/seed_study/plane_strain_rolling.json", "plane_strain", 8},
                   {"examples/seed_study/plane_strain_tall.json", "plane_strain", 8},
                   {"examples/seed_study/plane_strain_20.json", "plane_strain", 8},
                   {"examples/seed_study/plane_strain_thick.json", "plane_strain", 8},
                   // the b sweep with the sigma2 faces on a membrane too (session 35)
                   {"examples/seed_study/b_sweep_sigma2_membrane.json", "b_sweep", 40}};
  for (const auto& c : campaigns) {
    INFO(c.file);
    CHECK(expand_campaign(read_json_file((kSource / c.file).string())).size() == c.runs);
  }

  // each campaign on the localising set-up is its study campaign with mu_r 0.3 while
  // shearing, none while compacting or preparing, and nothing else changed
  for (const char* name : {"b_sweep", "shapes", "confinement", "constant_volume"}) {
    INFO(name);
    const std::string dir = (kSource / "examples" / "seed_study").string() + "/";
    Json base = read_json_file(dir + name + ".json"), rolling = read_json_file(dir + name + "_rolling_03.json");
    CHECK(rolling["material"]["rolling_friction"] == 0.3);
    CHECK(rolling["stages"][0]["rolling_friction"] == 0.0);
    rolling["material"].erase("rolling_friction");
    rolling["stages"][0].erase("rolling_friction");
    for (Json* c : {&base, &rolling}) c->erase("name"), c->erase("description");
    CHECK(rolling == base);
  }

  {
    // the sigma2 membrane's b sweep is the study's, its shear's X2 faces on a membrane:
    // the same preparation, so each of its runs pairs with the study's of that seed and b
    const std::string dir = (kSource / "examples" / "seed_study").string() + "/";
    Json base = read_json_file(dir + "b_sweep_rolling_03.json"), m = read_json_file(dir + "b_sweep_sigma2_membrane.json");
    CHECK(m["stages"][2]["sigma2_boundary"] == "membrane");
    m["stages"][2].erase("sigma2_boundary");
    for (Json* c : {&base, &m}) c->erase("name"), c->erase("description"), c->erase("sweep");
    CHECK(m == base);
  }

  const fs::path root = test::scratch("study", "short");
  const fs::path dir = root / "study";
  fs::create_directories(dir);
  const Json sweeps[] = {Json{{"/specimen/seed", {1, 2}}},
                         Json{{"/specimen/seed", {1, 2}}, {"/stages/2/b", {0.0, 1.0}}},
                         Json{{"/specimen/seed", {1}}, {"/specimen/mix/0/template", {"P1", "P3"}}},
                         Json{{"/specimen/seed", {1}}, {"/stages/1/stress", {1e5, 1e6}}},
                         Json{{"/specimen/seed", {1}}}};
  for (size_t k = 0; k < 5; ++k) {
    const fs::path file = root / (std::string(campaigns[k].folder) + ".json");
    std::ofstream(file) << shortened(kSource / campaigns[k].file, sweeps[k]).dump(1);
    const auto r = granlab_cli({"run", "-q", file.string(), "-o", (dir / campaigns[k].folder).string()}, root);
    INFO(r.err);
    REQUIRE(r.status == 0);
  }

  const auto r = granlab_cli({"study", dir.string(), "-o", (dir / "study").string(), "--no-plots"}, root);
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(fs::exists(dir / "study" / "SEED_STUDY.md"));
  CHECK(fs::exists(dir / "b_sweep" / "report.md"));  // each campaign's page, with its runs' bands
  CHECK(fs::exists(dir / "b_sweep" / "seed=1_b=0.0" / "band" / "band.json"));
  const Json study = read_json_file((dir / "study" / "study.json").string());
  const std::set<std::string> words = {"agrees", "agrees in sign, not in size", "does not agree", "not resolved", "not tested", "not run"};
  REQUIRE(study["claims"].size() == 24);
  int not_run = 0;
  for (const Json& c : study["claims"]) {
    INFO(c.dump());
    CHECK(words.count(c["verdict"].get<std::string>()) == 1);
    CHECK_FALSE(c["why"].get<std::string>().empty());
    not_run += c["verdict"] == "not run";
  }
  CHECK(not_run == 0);
  // seed 001's constant volume: judged from its one run
  CHECK(study["claims"][22]["verdict"] != "not run");
  // the set-up's localisation: two plane-strain seeds are too few for its bar, and it says so
  CHECK(study["claims"][23]["verdict"] == "not tested");
  CHECK(study["claims"][23]["why"].get<std::string>().find("of 2 seeds") != std::string::npos);
  CHECK(study["claims"][23]["granlab"].get<std::string>().find("plane_strain ") != std::string::npos);
  // two seeds at b = 0 and 1: the rise to an interior peak cannot be tested, and says why;
  // where each seed peaks is told (both b of a seed are run)
  CHECK(study["claims"][0]["verdict"] == "not tested");
  CHECK(study["claims"][0]["why"].get<std::string>().find("each seed's largest phi_max at b ") != std::string::npos);
  size_t seeds_told = 0;
  for (const Json& p : study["groups"]["b_sweep_peaks"]) seeds_told += p["seeds"].size();
  CHECK(seeds_told == 2);
  // the shapes' rows say at which e0 each shape was sheared
  CHECK(study["claims"][10]["source"] == "seed 004, fig. 18");
  CHECK(study["claims"][10]["why"].get<std::string>().find("e0 as sheared ") != std::string::npos);
  CHECK(study["claims"][10]["why"].get<std::string>().find(" at P3 (SPH ") != std::string::npos);
  // runs with and without a band split at each b, every run on one side
  REQUIRE(study["groups"]["b_sweep_band_split"].size() == 2);
  for (const Json& g : study["groups"]["b_sweep_band_split"])
    CHECK(g["with_band"]["n"].get<int>() + g["without_band"]["n"].get<int>() == 2);  // seeds 1 and 2
  // phi(b) with the criteria calibrated at granlab's own b = 0
  const auto t = test::CsvTable::read((dir / "study" / "figures" / "phi_b.csv").string());
  REQUIRE(t.rows.size() == 2);
  const double phi0 = t.number(0, "phi_max_median_deg");
  CHECK(t.number(0, "b") == 0);
  CHECK(t.number(0, "runs") == 2);
  CHECK(t.number(0, "lade_duncan_deg") == Approx(phi0).margin(1e-9));
  CHECK(t.number(1, "lade_duncan_deg") == Approx(criterion_phi_deg(FailureCriterion::lade_duncan, phi0, 1)).epsilon(1e-5));
  CHECK(t.number(1, "matsuoka_nakai_deg") == Approx(phi0).margin(1e-4));  // Matsuoka-Nakai: phi(1) = phi(0)
  for (const char* f : {"band_angle_b.csv", "curves_b.csv", "psc_b.csv", "zm_shape.csv", "confinement.csv"})
    CHECK(fs::exists(dir / "study" / "figures" / f));

  // every run read is kept as a record; a folder of records alone gives the same verdicts,
  // and beside the run folders it adds no run twice
  CHECK(fs::exists(dir / "study" / "records" / "b_sweep" / "seed=1_b=0.0.json"));
  fs::copy(dir / "study" / "records", root / "records", fs::copy_options::recursive);
  const auto rr = granlab_cli({"study", (root / "records").string(), "-o", (root / "from_records").string(), "--no-plots"}, root);
  INFO(rr.err);
  REQUIRE(rr.status == 0);
  const Json again = read_json_file((root / "from_records" / "study.json").string());
  CHECK(again["claims"] == study["claims"]);
  const auto both = granlab_cli({"study", dir.string(), (root / "records").string(), "-o", (root / "both").string(), "--no-plots"}, root);
  REQUIRE(both.status == 0);
  CHECK(read_json_file((root / "both" / "study.json").string())["claims"] == study["claims"]);
  // a record folder with something else in it is not a study's
  std::ofstream(root / "records" / "b_sweep" / "notes.txt") << "a user's notes\n";
  const auto nr = granlab_cli({"study", (root / "records").string(), "-o", (root / "s4").string(), "--no-plots"}, root);
  CHECK(nr.status == 2);
  CHECK(nr.err.find("not written by granlab") != std::string::npos);
  CHECK_FALSE(fs::exists(root / "s4"));

  // again: the study granlab wrote is replaced
  CHECK(granlab_cli({"study", dir.string(), "-o", (dir / "study").string(), "--no-plots"}, root).status == 0);
  // a campaign folder with no run yet is a campaign not run
  fs::remove_all(dir / "constant_volume");
  open_collection_folder(dir / "constant_volume", "campaign");  // as `granlab run` starts one
  REQUIRE(granlab_cli({"study", dir.string(), "-o", (dir / "study").string(), "--no-plots"}, root).status == 0);
  CHECK(read_json_file((dir / "study" / "study.json").string())["claims"][22]["verdict"] == "not run");
  // bad input: exit 2, naming the folder
  const fs::path empty = root / "empty";
  fs::create_directories(empty);
  const auto e = granlab_cli({"study", empty.string(), "-o", (root / "s2").string()}, root);
  CHECK(e.status == 2);
  CHECK(e.err.find("none of the study's campaign folders") != std::string::npos);
  const fs::path foreign = root / "foreign";
  fs::create_directories(foreign / "b_sweep");
  std::ofstream(foreign / "b_sweep" / "notes.txt") << "a user's notes\n";
  const auto f = granlab_cli({"study", foreign.string(), "-o", (root / "s3").string()}, root);
  CHECK(f.status == 2);
  CHECK(f.err.find("not written by granlab") != std::string::npos);
  CHECK(fs::exists(foreign / "b_sweep" / "notes.txt"));
  CHECK_FALSE(fs::exists(root / "s3"));
}

TEST_CASE("the phi(b) row reads each curve through a moving mean: a spike-free peak and the fluctuations' RMS", "[study]") {
  // two b-sweep records (b = 0 and 1) whose phi_mob alternates 40 +- 2 deg on rows
  // 0.12 % of strain apart: a 1 % window holds 9 rows (5 of one sign, 4 of the other), so
  // the moving mean is 40 +- 2/9 deg, its largest 40.222 deg, and phi_mob lies 16/9 deg
  // from it at every row: an RMS of 1.778 deg. The raw peak is 42.
  const fs::path root = test::scratch("study", "smoothed");
  fs::create_directories(root / "records" / "b_sweep");
  for (const char* name : {"seed=1_b=0.0", "seed=1_b=1.0"}) {
    Json rec = read_json_file((kSource / "examples" / "seed_study" / "records" / "b_sweep" / (std::string(name) + ".json")).string());
    Json eps = Json::array(), sin_phi = Json::array(), zero = Json::array();
    for (int i = 0; i <= 125; ++i) {
      eps.push_back(0.0012 * i);
      sin_phi.push_back(std::sin((40.0 + (i % 2 ? -2.0 : 2.0)) * M_PI / 180));
      zero.push_back(0.0);
    }
    rec["shear_rows"] = {{"eps1", eps}, {"sin_phi", sin_phi}, {"eps_v", zero}, {"b", zero}, {"Zm", zero}};
    std::ofstream(root / "records" / "b_sweep" / (std::string(name) + ".json")) << rec.dump();
  }
  const auto r = granlab_cli({"study", (root / "records").string(), "-o", (root / "out").string(), "--no-plots"}, root);
  INFO(r.err);
  REQUIRE(r.status == 0);
  const Json study = read_json_file((root / "out" / "study.json").string());
  REQUIRE(study["groups"]["b_sweep"].size() == 2);
  for (const Json& g : study["groups"]["b_sweep"]) {
    CHECK(g["phi_smoothed_deg"]["median"].get<double>() == Approx(40 + 2.0 / 9).margin(1e-9));
    CHECK(g["fluctuation_deg"]["median"].get<double>() == Approx(16.0 / 9).margin(1e-9));
  }
  const auto t = test::CsvTable::read((root / "out" / "figures" / "phi_b.csv").string());
  REQUIRE(t.rows.size() == 2);
  CHECK(t.number(1, "phi_smoothed_median_deg") == Approx(40 + 2.0 / 9).margin(1e-9));
  // a 0.5 % window holds 5 rows (3 and 2): 40 + 2/5; a 2 % window, 17 rows: 40 + 2/17
  CHECK(t.number(1, "phi_smoothed_half_median_deg") == Approx(40 + 2.0 / 5).margin(1e-9));
  CHECK(t.number(1, "phi_smoothed_twice_median_deg") == Approx(40 + 2.0 / 17).margin(1e-9));
  CHECK(study["claims"][0]["why"].get<std::string>().find("each curve averaged over 1 % of axial strain") != std::string::npos);
}

TEST_CASE("the shape rows give each shape's e0 as sheared, and say when the shapes differ by more than the preparation's tolerance", "[study]") {
  const fs::path root = test::scratch("study", "shape_e0");
  auto study_with = [&](double e_p1, double e_p2) {
    fs::remove_all(root);
    fs::create_directories(root / "records" / "shapes");
    for (auto [name, e0] : {std::pair{"template=P1_seed=1", e_p1}, std::pair{"template=P2_seed=1", e_p2}}) {
      Json rec = read_json_file((kSource / "examples" / "seed_study" / "candidates" / "shapes_default_settle" / "shapes" / (std::string(name) + ".json")).string());
      rec["summary"]["e0"] = e0;
      std::ofstream(root / "records" / "shapes" / (std::string(name) + ".json")) << rec.dump();
    }
    const auto r = granlab_cli({"study", (root / "records").string(), "-o", (root / "out").string(), "--no-plots"}, root);
    INFO(r.err);
    REQUIRE(r.status == 0);
    return read_json_file((root / "out" / "study.json").string())["claims"][10]["why"].get<std::string>();
  };
  // the records' prepare stage: e0 0.78 within 0.01
  const std::string apart = study_with(0.78, 0.70);
  CHECK(apart.find("e0 as sheared 0.700 (1) at P2 (SPH 0.93); 0.780 (1) at P1 (SPH 1.00): the shapes' medians differ by 0.080, "
                   "more than the preparation's tolerance 0.01") != std::string::npos);
  const std::string close = study_with(0.78, 0.775);
  CHECK(close.find("e0 as sheared 0.775 (1) at P2") != std::string::npos);
  CHECK(close.find("differ by") == std::string::npos);
}

// The pattern row counts only bands whose specimen could show one in a second view
// (analysis/band.hpp: X2 spans at least the X1-X3 band's width). The sigma2-membrane
// candidate's records (session 36, their bands read again in session 37) hold one band at
// b = 0, 7.0 d50 wide on a slab whose grains span 6.7 d50 across X2, and 24 at b > 0, of
// which 2 are wider than that too. Without the span (records from before it), the b = 0
// prism was judged against the pyramid; with it, the row is not tested and says why.
TEST_CASE("the pattern row leaves out bands on a specimen too thin across X2 to show a pyramid", "[study]") {
  const fs::path root = test::scratch("study", "pattern_thin");
  auto pattern_row = [&](bool strip) {
    fs::remove_all(root);
    fs::create_directories(root / "records" / "b_sweep");
    for (const auto& e : fs::directory_iterator(kSource / "examples" / "seed_study" / "candidates" / "sigma2_membrane" / "b_sweep")) {
      Json rec = read_json_file(e.path().string());
      if (strip && rec["band"].is_object()) rec["band"].erase("extent_d50"), rec["band"].erase("pattern_testable");
      std::ofstream(root / "records" / "b_sweep" / e.path().filename()) << rec.dump();
    }
    const auto r = granlab_cli({"study", (root / "records").string(), "-o", (root / "out").string(), "--no-plots"}, root);
    INFO(r.err);
    REQUIRE(r.status == 0);
    const Json claim = read_json_file((root / "out" / "study.json").string())["claims"][3];
    REQUIRE(claim["claim"].get<std::string>().find("pyramid at b = 0") != std::string::npos);
    return claim;
  };
  const Json before = pattern_row(true);
  CHECK(before["verdict"] == "does not agree");
  CHECK(before["why"].get<std::string>().find("pyramid in 0 of 1 detected bands at b = 0") != std::string::npos);
  const Json now = pattern_row(false);
  CHECK(now["verdict"] == "not tested");
  const std::string why = now["why"].get<std::string>();
  INFO(why);
  CHECK(why.find("no detected band at b = 0 that can tell a pyramid from a prism (22 at b > 0 and in plane strain); "
                 "3 detected band(s) left out: their specimens span a median 6.7 d50 across X2, less than their bands "
                 "are wide") != std::string::npos);
}
