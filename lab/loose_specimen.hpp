// lab/loose_specimen.hpp -- the loose box (a cube by default) shared by tests, examples and
// benchmarks: N clumps placed without overlap between six walls (the laboratory,
// lab/run.hpp, then compacts and consolidates it by its stages).
#pragma once

#include "../engine/random.hpp"
#include "../engine/world.hpp"

#include <cstdint>
#include <vector>

namespace granlab {

struct LooseSpecimenDef {
  int bodies = 1000;
  std::vector<int> templates;      // template ids, drawn in turn at random
  std::vector<int> body_templates; // if not empty: the template of each body, in order
  int material = 0;                // body material
  int wall_material = 0;
  double spacing_factor = 1.05;    // lattice spacing / largest bounding diameter (> 1: no overlap)
  Vec3 aspect = Vec3::Ones();      // side ratios X1 : X2 : X3 of the lattice (a cube)
  double jitter = 0.0;             // random shift of each site, fraction of the free gap
  uint64_t seed = 1;
};

// Adds the bodies on a jittered cubic lattice (random orientations) of n1 x n2 x n3 sites,
// n_a proportional to aspect_a and n1 n2 n3 >= bodies (filled X1 fastest, then X2, X3),
// and six walls enclosing it, centred at the origin. Does not finalize the world.
void add_loose_specimen(World& world, const LooseSpecimenDef& def);

}  // namespace granlab
