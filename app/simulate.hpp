// app/simulate.hpp -- `granlab simulate SCENE.json -o DIR`: build a world from a
// scene (app/config/scene.hpp) and run it, recording bodies.csv, walls.csv, energy.csv
// (analysis/csv_output.hpp) at step 0, every `output_every` steps and at the end.
//
// The files are written to DIR.partial and moved to DIR only when the run completes, so
// a failed run never damages an earlier DIR. A run that goes unstable keeps what it
// recorded in DIR.failed and throws InstabilityError with the diagnosis.
#pragma once

#include <string>

namespace granlab {

struct SimulateReport {
  long steps = 0;
  double dt = 0;
  double wall_seconds = 0;
  long bodies = 0, sub_spheres = 0;
};

SimulateReport simulate_scene(const std::string& scene_file, const std::string& out_dir);

}  // namespace granlab
