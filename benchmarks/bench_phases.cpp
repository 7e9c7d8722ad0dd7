// benchmarks/bench_phases.cpp -- micro-benchmarks of the three phases of World::step()
// (Google Benchmark): the neighbour rebuild, the contact forces, and the force gather
// with integration, on dense packings built by the laboratory (500 four-sphere clumps,
// clumps:1; the same with rolling resistance mu_r 0.3, clumps:2; 5,000 spheres,
// clumps:0; consolidated at 100 kPa, kappa = 1e4), at 1 and 2 threads.
//
// How: build/benchmarks/bench_phases [--benchmark_repetitions=3]   (about a minute)
// Items per second are sub-spheres (neighbours, bodies) or candidate pairs (forces).
#include "bench_common.hpp"

#include <benchmark/benchmark.h>
#include <omp.h>

#include <map>
#include <memory>
#include <string>

using namespace granlab;

namespace {

// kind: 0 spheres, 1 clumps, 2 clumps with rolling resistance mu_r 0.3
const World& packing(int64_t kind) {
  static std::map<int64_t, std::unique_ptr<World>> cache;
  auto& slot = cache[kind];
  if (!slot) {
    Specimen sp = bench::dense_packing(kind ? 500 : 5000, kind ? bench::p2() : bench::sphere(), false, kind == 2 ? 0.3 : 0);
    for (Wall& w : sp.world->walls) w.velocity = 0;
    slot = std::move(sp.world);
  }
  return *slot;
}

void set_threads(const benchmark::State& state) { omp_set_num_threads(static_cast<int>(state.range(1))); }

void BM_neighbour_rebuild(benchmark::State& state) {
  set_threads(state);
  World w = packing(state.range(0));
  for (auto _ : state) w.rebuild_neighbours();
  state.SetItemsProcessed(state.iterations() * w.sub_count());
}

void BM_contact_forces(benchmark::State& state) {
  set_threads(state);
  World w = packing(state.range(0));
  for (auto _ : state) w.compute_contact_forces();
  state.SetItemsProcessed(state.iterations() * (w.pairs.size() + w.wall_contacts.size()));
}

void BM_gather_integrate(benchmark::State& state) {
  set_threads(state);
  World w = packing(state.range(0));
  w.compute_contact_forces();
  for (auto _ : state) w.move_bodies();  // the packing creeps by nanometres: the same work each call
  state.SetItemsProcessed(state.iterations() * w.sub_count());
}

void BM_step(benchmark::State& state) {
  set_threads(state);
  World w = packing(state.range(0));
  for (auto _ : state) w.step();
  state.SetItemsProcessed(state.iterations() * w.sub_count());
}

// args: clumps (1), clumps with rolling resistance (2) or spheres (0), threads
#define GRANLAB_PHASE(fn) BENCHMARK(fn)->ArgsProduct({{1, 2, 0}, {1, 2}})->ArgNames({"clumps", "threads"})->UseRealTime()
GRANLAB_PHASE(BM_neighbour_rebuild);
GRANLAB_PHASE(BM_contact_forces);
GRANLAB_PHASE(BM_gather_integrate);
GRANLAB_PHASE(BM_step);

}  // namespace

BENCHMARK_MAIN();
