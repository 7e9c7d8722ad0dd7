// The config readers (app/config): JSON -> defs. An omitted key takes the struct's own
// default (lab/defs.hpp), so a run built in C++ and one read from a config that leaves
// the same keys out are the same run; a misspelt key is refused with its path.
#include "app/config/calibrate_config.hpp"
#include "app/config/run_config.hpp"
#include "app/config/scene.hpp"
#include "lab_fixtures.hpp"

#include <catch2/catch.hpp>

#include <fstream>

using namespace granlab;

namespace {

// A run with only the required keys: a material, a specimen, one stage of each type.
Json minimal_run() {
  return {{"material", Json::object()},
          {"specimen", {{"particles", 10},
                        {"templates", {{"ball", {{"spheres", Json::array({Json::array({0, 0, 0, 0.5})})}}}}},
                        {"grading", Json::array({Json::array({0.001, 0}), Json::array({0.002, 100})})}}},
          {"stages", Json::array({Json{{"type", "prepare"}, {"void_ratio", 0.7}, {"stress", 1e5}},
                                  Json{{"type", "compaction"}, {"stress", 1e5}},
                                  Json{{"type", "relaxation"}},
                                  Json{{"type", "consolidation"}, {"stress", 1e5}},
                                  Json{{"type", "shear"}}})}};
}

// The error a reader throws for `config`, or "" if it reads.
template <class Read>
std::string error_of(Read read) {
  try {
    read();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("a run config that leaves keys out reads as the structs' defaults", "[config]") {
  const RunDef read = read_run(minimal_run());
  RunDef expected;
  expected.material.name = "grain";
  expected.specimen.particles = 10;
  expected.specimen.templates = {{"ball", make_clump_template("ball", {{Vec3::Zero(), 0.5}})}};
  expected.specimen.grading = {{0.001, 0}, {0.002, 100}};
  PrepareDef prepare;
  prepare.void_ratio = 0.7;
  prepare.stress = 1e5;
  CompactionDef compaction;
  compaction.stress = 1e5;
  ConsolidationDef consolidation;
  consolidation.stress = 1e5;
  expected.stages = {prepare, compaction, RelaxationDef{}, consolidation, ShearDef{}};
  CHECK(read.material == expected.material);
  CHECK_FALSE(read.wall_material.has_value());
  CHECK(read.damping == DampingDef{});
  CHECK(read.time_step == TimeStepDef{});
  CHECK(read.specimen == expected.specimen);
  CHECK(read.servo == ServoDef{});
  CHECK(read.output == OutputDef{});
  REQUIRE(read.stages.size() == 5);
  for (size_t i = 0; i < 5; ++i) {
    INFO("stage " << i);
    CHECK(read.stages[i] == expected.stages[i]);
  }
  CHECK(read == expected);
  // a prepare stage's settle criteria: given, read; out of range or misspelt, refused by path
  Json settled = minimal_run();
  settled["stages"][0]["settle"] = {{"tolerance", 0.005}, {"max_unbalanced", 0.01}};
  const RunDef with_settle = read_run(settled);
  const PrepareDef& ps = std::get<PrepareDef>(with_settle.stages[0]);
  CHECK(ps.settle_tolerance == 0.005);
  CHECK(ps.settle_unbalanced == 0.01);
  settled["stages"][0]["settle"] = {{"tolerance", 0}};
  CHECK(error_of([&] { read_run(settled); }).find("/stages/0/settle/tolerance:") == 0);
  settled["stages"][0]["settle"] = {{"max_unbalance", 0.01}};
  CHECK(error_of([&] { read_run(settled); }).find("/stages/0/settle/max_unbalance: unknown key") == 0);
  // a prepare stage's target: e0 or a relative density, exactly one, Dr within [0, 1]
  Json by_dr = minimal_run();
  by_dr["stages"][0].erase("void_ratio");
  by_dr["stages"][0]["relative_density"] = 0.85;
  const PrepareDef pd = std::get<PrepareDef>(read_run(by_dr).stages[0]);
  CHECK(pd.relative_density == 0.85);
  by_dr["stages"][0]["relative_density"] = 1.2;
  CHECK(error_of([&] { read_run(by_dr); }).find("/stages/0/relative_density: expected a number in [0, 1]") == 0);
  by_dr["stages"][0]["void_ratio"] = 0.7;
  CHECK(error_of([&] { read_run(by_dr); }).find("/stages/0: expected one target") == 0);
  by_dr["stages"][0].erase("void_ratio");
  by_dr["stages"][0].erase("relative_density");
  CHECK(error_of([&] { read_run(by_dr); }).find("/stages/0: expected a target") == 0);
  CHECK_FALSE(std::get<PrepareDef>(read.stages[0]).relative_density.has_value());
  // its search: bisection unless told; false position read; anything else refused by path
  CHECK(std::get<PrepareDef>(read.stages[0]).search == PrepareSearch::bisection);
  Json search = minimal_run();
  search["stages"][0]["search"] = "false_position";
  CHECK(std::get<PrepareDef>(read_run(search).stages[0]).search == PrepareSearch::false_position);
  search["stages"][0]["search"] = "secant";
  CHECK(error_of([&] { read_run(search); }).find("/stages/0/search:") == 0);
  // when a compaction ends, in the compaction stage and in the prepare stage's trials:
  // by the mean wall stress unless told; every_axis read; anything else refused by path
  Json until = minimal_run();
  until["stages"][0]["until"] = "every_axis";
  until["stages"][1]["until"] = "every_axis";
  const RunDef with_until = read_run(until);
  CHECK(std::get<PrepareDef>(with_until.stages[0]).until == CompactionEnd::every_axis);
  CHECK(std::get<CompactionDef>(with_until.stages[1]).until == CompactionEnd::every_axis);
  CHECK(std::get<CompactionDef>(read.stages[1]).until == CompactionEnd::mean_stress);
  until["stages"][1]["until"] = "each_axis";
  CHECK(error_of([&] { read_run(until); }).find("/stages/1/until:") == 0);
  // the walls default to the grains' material
  CHECK(read.walls().friction == read.material.friction);
  CHECK(read.walls().name == "wall");
}

TEST_CASE("the lab tests' run reads from its config as the defs the tests build", "[config]") {
  CHECK(read_run(test::small_run()) == test::small_run_def());
  const RunDef b = read_run(test::small_run(R"({"type": "shear", "b": 0.5, "axial_strain": 0.02})"));
  CHECK(b == test::small_run_def(test::shear_def(ShearPath::true_triaxial, 0.02, 0.5)));
  const RunDef tc = read_run(test::small_run(R"({"type": "shear", "path": "triaxial_compression", "axial_strain": 0.05})"));
  CHECK(tc == test::small_run_def(test::shear_def(ShearPath::triaxial_compression, 0.05)));
  CHECK(stage_label(tc.stages.back()) == "shear triaxial_compression");
  CHECK(stage_label(b.stages.back()) == "shear true_triaxial b=0.5");
  // a shear stage's own friction: read, and refused out of range with its path
  const RunDef f = read_run(test::small_run(R"({"type": "shear", "friction": 0.3, "axial_strain": 0.02})"));
  CHECK(std::get<ShearDef>(f.stages.back()).friction == std::optional<double>(0.3));
  CHECK_FALSE(std::get<ShearDef>(b.stages.back()).friction);
  CHECK(error_of([] { read_run(test::small_run(R"({"type": "shear", "friction": -0.1})")); }).find("/stages/3/friction") == 0);
  // the platens' start ramp: read, and refused longer than the shearing
  const RunDef r = read_run(test::small_run(R"({"type": "shear", "ramp_strain": 0.002, "axial_strain": 0.02})"));
  CHECK(std::get<ShearDef>(r.stages.back()).ramp_strain == 0.002);
  CHECK(std::get<ShearDef>(b.stages.back()).ramp_strain == 0);
  CHECK(error_of([] { read_run(test::small_run(R"({"type": "shear", "ramp_strain": 0.03, "axial_strain": 0.02})")); })
            .find("/stages/3/ramp_strain") == 0);
}

TEST_CASE("global damping and the time step: one reader each, one default each", "[config]") {
  Json c = minimal_run();
  c["global_damping"] = {{"model", "local"}};
  CHECK(read_run(c).damping == DampingDef{});
  c["global_damping"] = {{"coefficient", 0.1}};  // the model is the run's default, local
  CHECK(read_run(c).damping == DampingDef{GlobalDamping::local, 0.1});
  c["global_damping"] = {{"model", "viscous"}};
  CHECK(error_of([&] { read_run(c); }).find("/global_damping/coefficient: required") == 0);
  c["global_damping"] = {{"model", "none"}};
  CHECK(read_run(c).damping == DampingDef{GlobalDamping::none, 0});
  c.erase("global_damping");
  c["time_step"] = 2e-7;
  CHECK(read_run(c).time_step.seconds == 2e-7);
  c["time_step"] = {{"seconds", 2e-7}, {"above_critical", true}};
  CHECK(read_run(c).time_step.above_critical);
  c["time_step"] = {{"fraction", 0.2}};
  CHECK(read_run(c).time_step == TimeStepDef{0.2, 0, false});
  // a fixed step above the critical one is refused where the world is known
  TimeStepDef fixed{0.33, 2e-6, false};
  CHECK_THROWS_AS(fixed.resolve(1e-6), std::invalid_argument);
  fixed.above_critical = true;
  CHECK(fixed.resolve(1e-6) == 2e-6);
  CHECK(TimeStepDef{}.resolve(1e-6) == 0.33 * 1e-6);
}

TEST_CASE("a misspelt key is refused with its path, in every reader", "[config]") {
  struct Case {
    std::string pointer, path;
  };
  const std::vector<Case> run_cases = {
      {"/colour", "/colour"},
      {"/material/frction", "/material/frction"},
      {"/specimen/sead", "/specimen/sead"},
      {"/stages/0/tolerence", "/stages/0/tolerence"},
      {"/stages/1/stres", "/stages/1/stres"},
      {"/stages/2/max_unbalance", "/stages/2/max_unbalance"},
      {"/stages/3/alfa", "/stages/3/alfa"},
      {"/stages/4/axial_strian", "/stages/4/axial_strian"},
      {"/servo/gamma", "/servo/gamma"},
      {"/output/every", "/output/every"},
      {"/global_damping/coef", "/global_damping/coef"},
      {"/time_step/fractoin", "/time_step/fractoin"},
  };
  for (const Case& k : run_cases) {
    Json c = minimal_run();
    if (k.pointer.rfind("/servo", 0) == 0) c["servo"] = Json::object();
    if (k.pointer.rfind("/output", 0) == 0) c["output"] = Json::object();
    if (k.pointer.rfind("/global_damping", 0) == 0) c["global_damping"] = Json::object();
    if (k.pointer.rfind("/time_step", 0) == 0) c["time_step"] = Json::object();
    c[Json::json_pointer(k.pointer)] = 1;
    const std::string e = error_of([&] { read_run(c); });
    INFO(k.pointer << " -> " << e);
    CHECK(e.find(k.path + ": unknown key") == 0);
  }
  // the scene reader
  const Json scene = {{"materials", {{"grain", Json::object()}}},
                      {"templates", {{"ball", {{"spheres", Json::array({Json::array({0, 0, 0, 0.001})})}}}}},
                      {"bodies", Json::array({Json{{"template", "ball"}, {"material", "grain"}, {"position", {0, 0, 0}}}})},
                      {"walls", Json::array({Json{{"axis", "z"}, {"side", "min"}, {"position", -0.002}, {"material", "grain"}}})},
                      {"time_step", {{"fraction", 0.2}}},
                      {"steps", 10}};
  SceneRun run;
  REQUIRE(error_of([&] { build_scene(scene, run); }).empty());
  {
    // what the scene leaves out is the structs' default: an undamped world (a scene is
    // undamped unless it asks), no gravity, the skin of WorldSettings, the material's
    // defaults, dt the default fraction of the critical step
    const auto w = build_scene(scene, run);
    CHECK(w->settings.damping == GlobalDamping::none);
    CHECK(w->settings.damping_coefficient == 0);
    CHECK(w->settings.gravity == Vec3::Zero());
    CHECK(w->settings.skin == 0.1 * 0.001);
    Material grain;
    grain.name = "grain";
    CHECK(w->materials[0] == grain);
    CHECK(w->settings.dt == TimeStepDef{0.2, 0, false}.resolve(w->critical_time_step(1.0)));
    CHECK(run.output_every == std::max(1L, run.steps / 100));
  }
  for (const Case& k : std::vector<Case>{{"/stpes", "/stpes"},
                                         {"/materials/grain/kn_", "/materials/grain/kn_"},
                                         {"/bodies/0/velocty", "/bodies/0/velocty"},
                                         {"/walls/0/postion", "/walls/0/postion"},
                                         {"/templates/ball/sphere", "/templates/ball/sphere"}}) {
    Json s = scene;
    s[Json::json_pointer(k.pointer)] = 1;
    const std::string e = error_of([&] { build_scene(s, run); });
    INFO(k.pointer << " -> " << e);
    CHECK(e.find(k.path + ": unknown key") == 0);
  }
  // the calibration reader
  const std::filesystem::path d = test::scratch("config", "calibration");
  for (const char* f : {"control.json", "model.json", "control.csv", "control_programme.csv"})
    std::filesystem::copy_file(std::filesystem::path(GRANLAB_TEST_DATA) / "calibration" / f, d / f);
  Json cal = read_json_file((d / "control.json").string());
  REQUIRE(error_of([&] { read_calibration((d / "control.json").string()); }).empty());
  for (const char* pointer : {"/fit/max_evaluation", "/measured/test", "/model/sigma"}) {
    Json c = cal;
    c[Json::json_pointer(pointer)] = 1;
    std::ofstream(d / "typo.json") << c.dump();
    const std::string e = error_of([&] { read_calibration((d / "typo.json").string()); });
    INFO(pointer << " -> " << e);
    CHECK(e.find(std::string(pointer) + ": unknown key") != std::string::npos);
  }
}
