// benchmarks/bench_engine.cpp -- the engine's speed on dense packings.
//
// What it runs: two dense packings settled in a box by the shared specimen builder
// (protocols/specimen.hpp): 2,300 four-sphere clumps and 20,000 spheres, compacted
// isotropically by the servo walls to within 5 % of 100 kPa with frictionless grains,
// then settled for 2,000 steps with friction 0.5. Each
// case then runs a fixed number of steps at 1 and at 2 OpenMP threads, three times
// each, and prints one line per case and thread count with the median.
//
// How: build/benchmarks/bench_engine [--quick]   (about 2 minutes on 2 cores)
//
// Columns: case, threads, bodies, sub_spheres, contacts (touching), steps, seconds
// (median), steps_per_s, sub_sphere_steps_per_s, world_bytes_per_sub (World arrays,
// contacts included), peak_rss_mb (whole process), speedup (vs 1 thread).
#include "analysis/wall_stress.hpp"
#include "protocols/specimen.hpp"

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

// Packing of `n` bodies of one template, with kappa = Kn / (p d) = 1e4 at p = 100 kPa.
World dense_packing(int n, bool clumps) {
  World w;
  const double r = 1e-3, p = 1e5;
  Material m;
  m.name = "grain";
  m.kn = 1e4 * p * 2 * r;
  m.ks = 0.65 * m.kn;
  m.friction = 0.5;
  m.damping_ratio = 0.1;
  const int mat = w.add_material(m);
  Material wm = m;
  wm.name = "wall";
  wm.friction = 0;
  const int wall = w.add_material(wm);
  int t;
  if (clumps) {
    // four spheres on the corners of a regular tetrahedron of edge r (a compact grain)
    const double a = r / std::sqrt(8.0);
    t = w.add_template(make_clump_template(
        "tetra4", {{Vec3(a, a, a), 0.7 * r}, {Vec3(a, -a, -a), 0.7 * r}, {Vec3(-a, a, -a), 0.7 * r}, {Vec3(-a, -a, a), 0.7 * r}}));
  } else {
    t = w.add_template(make_clump_template("sphere", {{Vec3::Zero(), r}}));
  }
  LooseSpecimenDef def;
  def.bodies = n;
  def.templates = {t};
  def.material = mat;
  def.wall_material = wall;
  def.spacing_factor = 1.02;
  def.jitter = 0.5;
  add_loose_specimen(w, def);
  w.settings.damping = GlobalDamping::local;
  w.settings.damping_coefficient = 0.7;
  w.settings.dt = w.critical_time_step(0.33);
  w.finalize();
  CompactionDef c;
  c.target_mean_stress = p;
  c.strain_per_step = 2e-5;
  c.tolerance = 0.05;
  c.max_unbalanced = 1.0;  // within 5 % of the stress; the settling below stands in for equilibrium
  const long csteps = compact_isotropic(w, c);
  std::fprintf(stderr, "compacted in %ld steps to p = %.4g Pa\n", csteps, wall_stresses(w, find_wall_box(w)).mean());
  for (int s = 0; s < 2000; ++s) w.step();  // settle with friction back on
  w.settings.damping_coefficient = 0.2;
  return w;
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
        std::fprintf(stderr, "  %s threads=%d phases (s): neighbours %.3f forces %.3f gather %.3f integrate %.3f, rebuilds %llu\n",
                     name, threads, w.timers.neighbours, w.timers.forces, w.timers.gather, w.timers.integrate,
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
