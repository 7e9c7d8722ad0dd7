// The same world at 1 and 2 OpenMP threads gives bitwise identical states.
#include "squeezed_packing.hpp"

#include <catch2/catch.hpp>

#include <omp.h>

using namespace granlab;

namespace {

uint64_t run(int threads) {
  omp_set_num_threads(threads);
  World w;
  Material m;
  m.name = "grain";
  m.kn = 1e5;
  m.ks = 0.7e5;
  m.friction = 0.5;
  test::squeeze_packing(w, m, 10000);
  CHECK(w.rebuild_count > 10);  // the list was rebuilt along the way, in parallel
  size_t touching = 0;
  for (const Contact& c : w.pairs) touching += c.touching;
  CHECK(touching > 500);  // a compressed, touching packing by the end
  test::StateHash h;
  h.mix_bodies(w);
  return h.h;
}

}  // namespace

TEST_CASE("1 and 2 threads give bitwise identical body states after 10,000 steps", "[determinism]") {
  const int saved = omp_get_max_threads();
  const uint64_t one = run(1);
  const uint64_t two = run(2);
  omp_set_num_threads(saved);
  CHECK(one == two);
}
