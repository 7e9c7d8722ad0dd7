// lab/specimen.hpp -- the loose specimen of a run: grain sizes from the grading, shapes
// from the mix, random orientations, a loose box of six walls (lab/loose_specimen.hpp).
#pragma once

#include "../analysis/wall_stress.hpp"
#include "defs.hpp"

#include <memory>

namespace granlab {

struct Specimen {
  std::unique_ptr<World> world;
  WallBox box;
  double d50 = 0;          // m, median equivalent diameter of the grains built
  double solid_volume = 0; // m^3

  Specimen copy() const;   // an independent copy (the world and its state)
};

// Builds and finalizes the loose specimen of a run (deterministic for a seed). Throws
// std::invalid_argument for a fixed time step above the critical one (TimeStepDef).
Specimen build_specimen(const RunDef& def);

}  // namespace granlab
