// protocols/specimen.hpp -- the one specimen builder shared by tests, examples and
// benchmarks: N clumps placed without overlap in a loose cube between six walls, then
// compressed isotropically by the walls to a target mean stress.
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
  double jitter = 0.0;             // random shift of each site, fraction of the free gap
  uint64_t seed = 1;
};

// Adds the bodies on a jittered cubic lattice (random orientations) and six walls
// enclosing it, centred at the origin. Does not finalize the world.
void add_loose_specimen(World& world, const LooseSpecimenDef& def);

struct CompactionDef {
  double target_mean_stress = 1e5;  // Pa, every wall servoed to it
  double strain_per_step = 2e-6;    // -, cap on the box strain per step (wall speed cap)
  double friction = 0.0;            // interparticle friction while compacting (dense packing)
  double tolerance = 0.01;          // done when every wall stress is within this fraction
  double max_unbalanced = 0.01;     // ... and the unbalanced force index is below this
  double gain = 0.5;                // servo relaxation factor alpha (design.md "Servo control")
  bool servo = true;                // false: walls at the capped speed until the mean stress passes the target
  long max_steps = 2000000;
};

// Servo-controlled isotropic compaction: each pair of opposite walls moves symmetrically
// with v = alpha A (sigma_target - sigma) / (Kn Nc dt) (capped), until every wall stress
// is within the tolerance of the target and the packing is in equilibrium (Iuf below
// max_unbalanced). Interparticle friction is restored afterwards; walls are left at rest.
// Returns the steps taken; throws std::runtime_error if max_steps is reached.
long compact_isotropic(World& world, const CompactionDef& def);

}  // namespace granlab
