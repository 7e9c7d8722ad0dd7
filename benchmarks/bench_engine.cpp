// benchmarks/bench_engine.cpp -- the engine's speed on dense packings.
//
// What it runs: two dense packings built by the laboratory's own specimen builder and
// stages (protocols/lab.hpp): 2,300 four-sphere clumps and 20,000 spheres, consolidated
// between servo walls to 100 kPa, interparticle friction 0.5. Each
// case then runs a fixed number of steps at 1 and at 2 OpenMP threads, three times
// each, and prints one line per case and thread count with the median.
//
// How: build/benchmarks/bench_engine [--quick]   (about 8 minutes on 2 cores, preparation included)
//
// Columns: case, threads, bodies, sub_spheres, contacts (touching), steps, seconds
// (median), steps_per_s, sub_sphere_steps_per_s, world_bytes_per_sub (World arrays,
// contacts included), peak_rss_mb (whole process), speedup (vs 1 thread).
#include "protocols/lab.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

using namespace granlab;

namespace {

double peak_rss_mb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}

// A dense packing of `n` grains (d = 1.6-2.4 mm), kappa = Kn / (p d50) = 1e4 at
// p = 100 kPa, built by the laboratory itself: loose cube, compaction at I = 1e-2 with
// frictionless grains, servo consolidation to 100 kPa (Iuf < 0.05), friction 0.5.
World dense_packing(int n, bool clumps) {
  std::string cfg = R"({
    "material": {"model": "linear", "density": 2650, "kn": 2.0e6, "ks": 1.3e6, "friction": 0.5, "damping_ratio": 0.1},
    "wall_material": {"model": "linear", "kn": 2.0e6, "ks": 1.3e6, "friction": 0.0, "damping_ratio": 0.1},
    "global_damping": {"model": "local", "coefficient": 0.1},
    "specimen": {"particles": NUMBER, "templates": {"grain": {"spheres": SPHERES}},
                 "grading": [[0.0016, 0], [0.0024, 100]], "seed": 1},
    "stages": [
      {"type": "compaction", "stress": 1.0e5, "inertial_number": 1.0e-2, "friction": 0.0},
      {"type": "consolidation", "stress": 1.0e5, "tolerance": 0.01, "max_unbalanced": 0.05}
    ]
  })";
  cfg.replace(cfg.find("NUMBER"), 6, std::to_string(n));
  cfg.replace(cfg.find("SPHERES"), 7,
              clumps ? "[[0, 0, 0, 0.5], [0.55, 0, 0, 0.45], [0.27, 0.47, 0, 0.42], [0.27, 0.16, 0.45, 0.38]]"
                     : "[[0, 0, 0, 0.5]]");
  const RunDef def = read_run(Json::parse(cfg));
  Specimen sp = build_specimen(def);
  const RunSummary s = run_stages(def, sp, {});
  std::fprintf(stderr, "prepared %d %s in %ld steps (%.0f s), e = %.3f\n", n, clumps ? "clumps" : "spheres", s.steps,
               s.wall_seconds, s.final_void_ratio);
  return std::move(*sp.world);
}

void run_case(const char* name, const World& prepared, int steps) {
  double base = 0;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    std::vector<double> times;
    size_t touching = 0;
    for (int rep = 0; rep < 3; ++rep) {
      World w = prepared;
      w.timers = {};
      const uint64_t rebuilds0 = w.rebuild_count;
      w.step();  // first step outside the timing (thread pool start)
      const auto t0 = std::chrono::steady_clock::now();
      for (int s = 0; s < steps; ++s) w.step();
      times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (rep == 2)
        std::fprintf(stderr, "  %s threads=%d phases (s): neighbours %.3f forces %.3f bodies %.3f, rebuilds %llu\n",
                     name, threads, w.timers.neighbours, w.timers.forces, w.timers.bodies,
                     (unsigned long long)(w.rebuild_count - rebuilds0));
      touching = 0;
      for (const Contact& c : w.contacts) touching += c.touching;
      for (const Contact& c : w.wall_contacts) touching += c.touching;
    }
    std::sort(times.begin(), times.end());
    const double t = times[1];
    if (threads == 1) base = t;
    std::printf("case=%s threads=%d bodies=%d sub_spheres=%d contacts=%zu steps=%d seconds=%.3f "
                "steps_per_s=%.1f sub_sphere_steps_per_s=%.3e world_bytes_per_sub=%.0f "
                "peak_rss_mb=%.1f speedup=%.2f\n",
                name, threads, prepared.body_count(), prepared.sub_count(), touching, steps, t,
                steps / t, steps * double(prepared.sub_count()) / t,
                double(prepared.memory_bytes()) / prepared.sub_count(), peak_rss_mb(), base / t);
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  omp_set_num_threads(2);
  {
    const World clumps = dense_packing(2300, true);
    run_case("clumps4_2300", clumps, quick ? 200 : 2000);
  }
  {
    omp_set_num_threads(2);
    const World spheres = dense_packing(20000, false);
    run_case("spheres_20000", spheres, quick ? 100 : 1000);
  }
  return 0;
}
