// Bad input exits 2 with the JSON path (or the file) and what was expected, and a start
// the engine cannot integrate is refused before it runs; a run whose energy books show
// energy from nowhere stops with exit 3 and names the time step against the critical one.
#include "cli.hpp"
#include "lab_fixtures.hpp"

#include <catch2/catch.hpp>

#include <fstream>

using namespace granlab;
using namespace granlab::test;
namespace fs = std::filesystem;

namespace {

// Two spheres of 1 mm approaching head-on (examples/scenes/linear_head_on.json's kind).
std::string head_on(const std::string& time_step = "1.0e-8", const std::string& x0 = "-0.001001",
                    const std::string& v0 = "[0.1, 0, 0]", const std::string& spheres = "[[0, 0, 0, 0.001]]",
                    const std::string& grain = R"("rigid": false)") {
  return R"({"materials": {"grain": {"model": "linear", "density": 2650, "kn": 1.0e5, "ks": 0.0, "friction": 0.0,
                                     "damping_ratio": 0.1, )" + grain + R"(}},
    "templates": {"ball": {"spheres": )" + spheres + R"(}},
    "bodies": [{"template": "ball", "material": "grain", "position": [)" + x0 + R"(, 0, 0], "velocity": )" + v0 + R"(},
               {"template": "ball", "material": "grain", "position": [0.001001, 0, 0], "velocity": [-0.1, 0, 0]}],
    "time_step": )" + time_step + R"(, "steps": 300, "output_every": 10})";
}

CliResult simulate_text(const fs::path& d, const std::string& text) {
  std::ofstream(d / "scene.json") << text;
  return granlab_cli({"simulate", "scene.json", "-o", "out"}, d);
}

}  // namespace

TEST_CASE("a start the engine cannot integrate is bad input, with its path", "[input]") {
  const fs::path d = scratch("bad_input", "scenes");
  REQUIRE(simulate_text(d, head_on()).status == 0);
  const struct {
    std::string text, says;
  } cases[] = {
      {head_on("1.0e-3"), "/time_step: the time step 0.001 s is 94.9 times the critical step"},
      {head_on("1.0e-8", "-0.0006"), "/bodies/0: overlaps body 1 by 0.399 of the smaller radius at the start"},
      {head_on("1.0e-8", "-0.001001", "[1e308, 0, 0]"), "/bodies/0: the body moves"},
      {head_on("1.0e-8", "-0.001001", "[0.1, 0, 0]", "[[0, 0, 0, 1e300]]"), "/templates/ball/spheres/0: expected a sphere within 1 km"},
      {head_on("1.0e-8", "1e308"), "/bodies/0/position: expected a position within 1000 km"},
      {head_on("1.0e-8", "-0.001001", "[0.1, 0, 0]", "[[0, 0, 0, 0.001], [10, 0, 0, 0.001]]"),
       "/templates/ball/spheres/1: this sphere touches no other sphere of the clump"},
      {head_on("1.0e-8", "-0.001001", "[0.1, 0, 0]", "[[0, 0, 0, 0.001]]", R"("rigid": true)"),
       "/bodies/0/material: a rigid material is for walls"},
      {R"({"materials": {"a": {"model": "linear"}, "a": {"model": "linear"}}})", "scene.json at /materials/a: this key appears twice"},
      {R"({"steps": 1e309})", "not valid JSON"},
      {std::string(200, '[') + std::string(200, ']'), "nested deeper than 64 levels"},
  };
  for (const auto& c : cases) {
    const CliResult r = simulate_text(d, c.text);
    CAPTURE(c.says, r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find(c.says) != std::string::npos);
  }
  // a missing file and a bad option are bad input too
  CHECK(granlab_cli({"simulate", "missing.json", "-o", "out"}, d).status == 2);
  CHECK(granlab_cli({"run", "scene.json", "-o", "out", "-j", "-1"}, d).status == 2);
}

TEST_CASE("energy from nowhere stops a run with the time step named against the critical one", "[input]") {
  const fs::path d = scratch("bad_input", "energy");
  const CliResult r = simulate_text(d, head_on(R"({"seconds": 1.0e-3, "above_critical": true})"));
  CHECK(r.status == 3);
  CHECK(r.err.find("the time step 0.001 s is 94.9 times the critical step") != std::string::npos);
  CHECK(fs::exists(d / "out.failed"));
  // the shipped head-on scene keeps its books: balance_error starts at 0 and stays finite
  REQUIRE(simulate_text(d, head_on()).status == 0);
  std::ifstream in(d / "out" / "energy.csv");
  std::string line;
  std::getline(in, line);
  int rows = 0;
  while (std::getline(in, line)) {
    CHECK(line.find("nan") == std::string::npos);
    const double balance = std::stod(line.substr(line.rfind(',') + 1));
    CHECK(std::abs(balance) < 1e-3 * 1.11e-7);
    ++rows;
  }
  CHECK(rows == 31);
}

TEST_CASE("a specimen larger than the machine's memory is refused before it is built", "[input]") {
  const fs::path d = scratch("bad_input", "memory");
  Json c = small_run("");
  c["specimen"]["particles"] = 16000000;
  std::ofstream(d / "c.json") << c.dump();
  const CliResult r = granlab_cli({"run", "c.json", "-o", "out"}, d);
  CHECK(r.status == 2);
  CHECK(r.err.find("/specimen/particles: about") != std::string::npos);
}
