// protocols/specimen.hpp -- the loose box (a cube by default) shared by tests, examples and benchmarks: N
// clumps placed without overlap between six walls (the laboratory, protocols/lab.hpp,
// then compacts and consolidates it by its stages).
#pragma once

#include "../engine/world.hpp"

#include <cstdint>
#include <vector>

namespace granlab {

// Deterministic random numbers on every platform (SplitMix64; the standard library's
// distributions are not specified bit for bit).
class Rng {
 public:
  explicit Rng(uint64_t seed) : s_(seed) {}
  uint64_t next() {
    uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  Quat orientation();  // uniform on SO(3) (Shoemake 1992)

 private:
  uint64_t s_;
};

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
