// `granlab simulate`: scenes from JSON, bad input named by its JSON path, safe outputs.
#include "app/config/scene.hpp"

#include "cli.hpp"

#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace granlab;
namespace fs = std::filesystem;

namespace {

const char* kGood = R"({
  "materials": {"grain": {"model": "linear", "kn": 1e5, "ks": 5e4, "friction": 0.3, "damping_ratio": 0.1},
                "steel": {"model": "linear", "rigid": true, "friction": 0.3}},
  "templates": {"ball": {"spheres": [[0, 0, 0, 0.001]]},
                "dimer": {"spheres": [[0, 0, 0, 0.001], [0.001, 0, 0, 0.0008]]}},
  "bodies": [{"template": "ball", "material": "grain", "position": [0, 0, 0.0011], "velocity": [0, 0, -0.1]},
             {"template": "dimer", "material": "grain", "position": [0.004, 0, 0.0011],
              "orientation": [0.7071, 0, 0, 0.7071], "angular_velocity": [0, 0, 1]}],
  "walls": [{"axis": "z", "side": "min", "position": 0, "material": "steel"}],
  "gravity": [0, 0, -9.81],
  "time_step": {"fraction": 0.2},
  "steps": 200,
  "output_every": 50
})";

fs::path scratch() {
  const fs::path d = fs::temp_directory_path() / ("granlab_scene_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

using Cli = granlab::test::CliResult;

Cli simulate(const std::string& scene_text, const fs::path& out) {
  const fs::path dir = scratch();
  std::ofstream(dir / "scene.json") << scene_text;
  return granlab::test::granlab_cli({"simulate", (dir / "scene.json").string(), "-o", out.string()}, dir);
}

std::string with(const std::string& from, const std::string& to) {
  std::string s = kGood;
  const size_t at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

long count_lines(const fs::path& f) {
  std::ifstream in(f);
  std::string line;
  long n = 0;
  while (std::getline(in, line)) ++n;
  return n;
}

}  // namespace

TEST_CASE("a scene runs and writes bodies, walls and energy", "[scene]") {
  const fs::path out = scratch() / "good";
  const Cli r = simulate(kGood, out);
  INFO(r.err);
  REQUIRE(r.status == 0);
  std::ifstream bodies(out / "bodies.csv");
  std::string header;
  std::getline(bodies, header);
  CHECK(header == "step,time,id,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz");
  CHECK(count_lines(out / "bodies.csv") == 1 + 5 * 2);  // steps 0, 50, 100, 150, 200
  CHECK(count_lines(out / "walls.csv") == 1 + 5);
  CHECK(count_lines(out / "energy.csv") == 1 + 5);
  CHECK(fs::exists(out / "scene.json"));
}

TEST_CASE("the scene's orientation turns the template from the frame it was written in", "[scene]") {
  SceneRun run;
  const auto w = build_scene(Json::parse(kGood), run);
  // the dimer was written along x and turned 90 deg about z: its sub-spheres lie along y
  const Vec3 a = w->sub_position[1], b = w->sub_position[2];
  CHECK(std::abs(a.x() - b.x()) < 1e-6);
  CHECK(std::abs(std::abs(a.y() - b.y()) - 0.001) < 1e-6);
  CHECK(run.steps == 200);
  CHECK(w->settings.dt == Approx(w->critical_time_step(0.2)));
}

TEST_CASE("bad scenes fail with exit status 2 and the JSON path", "[scene]") {
  const fs::path out = scratch() / "bad";
  struct Case {
    std::string from, to, path;
  };
  const std::vector<Case> cases = {
      {R"("steps": 200)", R"("steps": 200, "colour": "red")", "/colour"},
      {R"("kn": 1e5)", R"("kn": -1e5)", "/materials/grain/kn"},
      {R"("position": [0, 0, 0.0011])", R"("position": [0, "a", 0.0011])", "/bodies/0/position/1"},
      {R"("template": "ball", "material": "grain", "position": [0, 0)", R"("template": "cube", "material": "grain", "position": [0, 0)", "/bodies/0/template"},
      {R"("side": "min")", R"("side": "bottom")", "/walls/0/side"},
      {R"("model": "linear", "kn")", R"("model": "hertz", "kn")", "/materials/grain/model"},
      {R"([0, 0, 0, 0.001]]},
                "dimer")", R"([0, 0, 0, -0.001]]},
                "dimer")", "/templates/ball/spheres/0/3"},
      {R"("fraction": 0.2)", R"("fraction": 2)", "/time_step/fraction"},
  };
  for (const Case& c : cases) {
    const Cli r = simulate(with(c.from, c.to), out);
    INFO("expected the path " << c.path << ", got: " << r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find(c.path + ":") != std::string::npos);
  }
  // no bodies at all
  std::string none = kGood;
  const size_t b0 = none.find("\"bodies\": [") + 11, b1 = none.find("\"walls\"");
  none.replace(b0, b1 - b0, "],\n  ");
  const Cli r = simulate(none, out);
  CHECK(r.status == 2);
  CHECK(r.err.find("/bodies:") != std::string::npos);
  CHECK(!fs::exists(out));
}

TEST_CASE("an unstable run stops with a diagnosis and leaves earlier results alone", "[scene]") {
  const fs::path out = scratch() / "kept";
  REQUIRE(simulate(kGood, out).status == 0);
  const long lines = count_lines(out / "bodies.csv");
  // refused as input (exit 2) unless asked for, then stopped with a diagnosis (exit 3)
  const Cli refused = simulate(with(R"("time_step": {"fraction": 0.2})", R"("time_step": 1e-2)"), out);
  CHECK(refused.status == 2);
  CHECK(refused.err.find("times the critical step") != std::string::npos);
  const Cli r = simulate(with(R"("time_step": {"fraction": 0.2})", R"("time_step": {"seconds": 1e-2, "above_critical": true})"), out);
  INFO(r.err);
  CHECK(r.status == 3);
  CHECK((r.err.find("overlap") != std::string::npos || r.err.find("non-finite") != std::string::npos));
  CHECK(count_lines(out / "bodies.csv") == lines);
  CHECK(fs::exists(out.string() + ".failed"));
}
