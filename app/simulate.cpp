#include "simulate.hpp"

#include "../analysis/csv_output.hpp"
#include "output_folder.hpp"
#include "config/scene.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>

namespace granlab {

namespace fs = std::filesystem;

SimulateReport simulate_scene(const std::string& scene_file, const std::string& out_dir) {
  const Json json = read_json_file(scene_file);
  SceneRun run;
  std::unique_ptr<World> world = build_scene(json, run);

  const fs::path final_dir = output_path(out_dir);
  const fs::path partial = begin_output(final_dir, "scene");
  {
    std::ofstream cfg(partial / "scene.json");
    cfg << json.dump(2) << '\n';
  }
  SimulateReport report;
  report.dt = world->settings.dt;
  report.bodies = world->body_count();
  report.sub_spheres = world->sub_count();
  const auto t0 = std::chrono::steady_clock::now();
  {
    SceneRecorder rec(partial.string());
    rec.sample(*world);
    try {
      for (long s = 1; s <= run.steps; ++s) {
        world->step();
        if (s % run.output_every == 0 || s == run.steps) {
          rec.sample(*world);  // updates the energy state
          world->check_energy_books();
        }
      }
    } catch (const InstabilityError&) {
      rec.close();
      fail_output(partial, final_dir);
      throw;
    }
  }
  report.steps = run.steps;
  report.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  commit_output(partial, final_dir);
  return report;
}

}  // namespace granlab
