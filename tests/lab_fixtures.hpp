// tests/lab_fixtures.hpp -- the small laboratory specimen shared by the lab and analysis
// tests: as C++ defs for the laboratory (small_run_def), and as the campaign config that
// spells the same run for the command line (small_run). A test in test_config.cpp holds
// the two to the same RunDef.
#pragma once

#include "app/config/json_reader.hpp"
#include "lab/defs.hpp"

#include <unistd.h>

#include <filesystem>
#include <optional>
#include <string>

namespace granlab::test {

// Four spheres in a tetrahedral clump (a unit of its own), the lab tests' angular grain.
inline ClumpTemplate tetra4() {
  return make_clump_template("ball", {{Vec3(0, 0, 0), 0.5}, {Vec3(0.55, 0, 0), 0.45}, {Vec3(0.27, 0.47, 0), 0.42},
                                      {Vec3(0.27, 0.16, 0.45), 0.38}});
}

// A small dense specimen of 216 spheres consolidated at 100 kPa (kappa = 1e4): compaction
// with frictionless grains at I = 1e-2, relaxation, consolidation; then `shear` if given.
inline RunDef small_run_def(const std::optional<ShearDef>& shear = std::nullopt) {
  RunDef r;
  r.material.name = "grain";
  r.material.kn = 2.0e6;
  r.material.ks = 1.3e6;
  Material wall = r.material;
  wall.name = "wall";
  wall.friction = 0;
  r.wall_material = wall;
  r.damping = {GlobalDamping::local, 0.1};
  r.specimen.particles = 216;
  r.specimen.templates = {{"ball", make_clump_template("ball", {{Vec3::Zero(), 0.5}})}};
  r.specimen.grading = {{0.0016, 0}, {0.0024, 100}};
  r.specimen.seed = 5;
  CompactionDef compaction;
  compaction.stress = 1e5;
  compaction.rate.inertial_number = 1e-2;
  compaction.friction = 0.0;
  RelaxationDef relaxation;
  relaxation.max_unbalanced = 0.02;
  ConsolidationDef consolidation;
  consolidation.stress = 1e5;
  r.stages = {compaction, relaxation, consolidation};
  if (shear) r.stages.push_back(*shear);
  r.output = {50, 2};
  return r;
}

// A shear stage at `path` to `axial_strain` (I = 1e-3).
inline ShearDef shear_def(ShearPath path, double axial_strain, double b = 0) {
  ShearDef s;
  s.path = path;
  s.b = b;
  s.axial_strain = axial_strain;
  return s;
}

// small_run_def as a campaign config, with the shear stage `shear` (a JSON object; empty:
// none).
inline Json small_run(const std::string& shear = "") {
  Json c = {
      {"material", {{"model", "linear"}, {"density", 2650}, {"kn", 2.0e6}, {"ks", 1.3e6}, {"friction", 0.5}, {"damping_ratio", 0.1}}},
      {"wall_material", {{"model", "linear"}, {"kn", 2.0e6}, {"ks", 1.3e6}, {"friction", 0.0}, {"damping_ratio", 0.1}}},
      {"global_damping", {{"model", "local"}, {"coefficient", 0.1}}},
      {"specimen", {{"particles", 216},
                    {"templates", {{"ball", {{"spheres", Json::array({Json::array({0, 0, 0, 0.5})})}}}}},
                    {"grading", Json::array({Json::array({0.0016, 0}), Json::array({0.0024, 100})})},
                    {"seed", 5}}},
      {"stages", Json::array({Json{{"type", "compaction"}, {"stress", 1.0e5}, {"inertial_number", 1.0e-2}, {"friction", 0.0}},
                              Json{{"type", "relaxation"}, {"max_unbalanced", 0.02}},
                              Json{{"type", "consolidation"}, {"stress", 1.0e5}}})},
      {"output", {{"record_every", 50}, {"frames", 2}}}};
  if (!shear.empty()) c["stages"].push_back(Json::parse(shear));
  return c;
}

// An empty scratch folder for one test: TMP/granlab_SUITE_test_PID/NAME.
inline std::filesystem::path scratch(const std::string& suite, const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("granlab_" + suite + "_test_" + std::to_string(::getpid())) / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace granlab::test
