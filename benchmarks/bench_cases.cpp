// benchmarks/bench_cases.cpp -- the standard speed cases of granlab (performance issue).
//
// What it runs (every specimen built by the laboratory's own builder and stages,
// lab/run.hpp: loose cube, compaction at I = 1e-2 with frictionless grains, servo
// consolidation to 100 kPa; kappa = Kn / (p d50) = 1e4, grains 1.6-2.4 mm, friction 0.5):
//   a  2,300 four-sphere clumps (the library's P2, seed 004's count), consolidated at
//      100 kPa, shearing at b = 0.5 through the laboratory's shear stage: servo on two
//      axes, macro records every 200 steps: the cost of one step of the real test.
//   b  20,000 dense spheres shearing in triaxial compression (the same stage).
//   c  growth with size: dense spheres, N = 1e3 and 1e4 prepared, 1e5 and 1e6 as tiles of
//      the 1e4 packing (10 and 100 copies side by side in one box of six walls), engine
//      steps with the walls at rest: the cost per sphere-step and the bytes per sphere.
// Case d (the seed b-sweep campaign, preparation included) is a wall time of
// `granlab run examples/seed_b_sweep.json`: benchmarks/seed_sweep.sh.
//
// How: build/benchmarks/bench_cases [a] [b] [c] [--quick]    (all cases: about 12 minutes)
//
// One line per case and thread count, medians of three repetitions (case c at 1e6: one):
//   case threads bodies sub_spheres contacts steps seconds steps_per_s
//   sub_sphere_steps_per_s ns_per_sub_step world_bytes_per_sub peak_rss_mb speedup
// `contacts` counts touching sub-sphere pairs and sub-sphere/wall pairs at the end;
// `world_bytes_per_sub` is World::memory_bytes() (contacts and neighbour index included)
// per sub-sphere; peak_rss_mb is the whole process; speedup is against 1 thread;
// master_in_loops is the share of the wall time the master thread works in the parallel
// loops (the rest: the step's serial parts, the servo, the records), worker_idle the share
// the other threads do not work (engine/thread_clock.hpp), both of the last repetition.
#include "bench_common.hpp"
#include "engine/thread_clock.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <set>
#include <string>

using namespace granlab;
using namespace granlab::bench;

namespace {

size_t touching(const World& w) {
  size_t t = 0;
  for (const Contact& c : w.pairs) t += c.touching;
  for (const Contact& c : w.wall_contacts) t += c.touching;
  return t;
}

// Times `run(world)` (which takes `steps` steps) at 1 and 2 threads, `reps` times each
// from a fresh copy, and prints the case lines.
void time_case(const std::string& name, const Specimen& prepared, long steps, int reps,
               const std::function<void(Specimen&)>& run) {
  double base = 0;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    std::vector<double> times;
    size_t contacts = 0;
    World::Timers phases;
    std::vector<double> busy;
    std::vector<double> busy_per_loop[thread_clock::kLoops];
    for (int rep = 0; rep < reps; ++rep) {
      Specimen sp = prepared.copy();
      sp.world->step();  // outside the timing: the thread pool starts
      sp.world->timers = {};
      // the last repetition also clocks each thread's work in the parallel loops
      // (engine/thread_clock.hpp; two clock reads per thread and loop)
      thread_clock::enable(rep == reps - 1);
      const auto t0 = std::chrono::steady_clock::now();
      run(sp);
      times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      busy = thread_clock::busy_seconds();
      for (int l = 0; l < thread_clock::kLoops; ++l) busy_per_loop[l] = thread_clock::busy_seconds(static_cast<thread_clock::Loop>(l));
      thread_clock::enable(false);
      contacts = touching(*sp.world);
      phases = sp.world->timers;
    }
    std::sort(times.begin(), times.end());
    const double t = times[times.size() / 2];
    if (threads == 1) base = t;
    const World& w = *prepared.world;
    const double last = times.back() > 0 ? times.back() : 1;
    std::fprintf(stderr, "  %s threads=%d phases (s, last repetition): neighbours %.3f forces %.3f bodies %.3f other %.3f\n",
                 name.c_str(), threads, phases.neighbours, phases.forces, phases.bodies,
                 last - phases.neighbours - phases.forces - phases.bodies);
    // idle share of the worker threads (all but the master) over the last repetition's
    // wall time: waiting at the loops' barriers and spinning through the serial parts
    for (int l = 0; l < thread_clock::kLoops; ++l) {
      std::fprintf(stderr, "  %s threads=%d loop %s: busy per thread (s)", name.c_str(), threads,
                   thread_clock::loop_name(static_cast<thread_clock::Loop>(l)));
      for (int k = 0; k < threads && k < static_cast<int>(busy_per_loop[l].size()); ++k) std::fprintf(stderr, " %.3f", busy_per_loop[l][k]);
      std::fputc('\n', stderr);
    }
    double worker_busy = 0;
    for (int k = 1; k < threads && k < static_cast<int>(busy.size()); ++k) worker_busy += busy[k];
    const double master_loops = busy.empty() ? 0 : busy[0] / last;
    const double worker_idle = threads > 1 ? 1 - worker_busy / ((threads - 1) * last) : 0;
    std::printf("case=%s threads=%d bodies=%d sub_spheres=%d contacts=%zu steps=%ld seconds=%.4f steps_per_s=%.1f "
                "sub_sphere_steps_per_s=%.3e ns_per_sub_step=%.1f world_bytes_per_sub=%.0f peak_rss_mb=%.1f "
                "speedup=%.2f master_in_loops=%.3f worker_idle=%.3f\n",
                name.c_str(), threads, w.body_count(), w.sub_count(), contacts, steps, t, steps / t,
                steps * double(w.sub_count()) / t, 1e9 * t / (steps * double(w.sub_count())),
                double(w.memory_bytes()) / w.sub_count(), peak_rss_mb(), base / t, master_loops, worker_idle);
    std::fflush(stdout);
  }
}

// The laboratory's shear stage from the prepared state for `steps` steps.
void shear_case(const std::string& name, const Specimen& prepared, int n, const ClumpTemplate& shape, ShearPath path,
                long steps, int reps) {
  const RunDef def = shear_stage(n, shape, path, steps);
  time_case(name, prepared, steps, reps, [&](Specimen& sp) { run_stages(def, sp, {}); });
}

// `copies` tiles of a packing side by side (nx x ny x nz) in one box of six walls.
Specimen tiled(const Specimen& base, int nx, int ny, int nz) {
  const World& b = *base.world;
  const Vec3 lo(b.walls[base.box.lo[0]].position, b.walls[base.box.lo[1]].position, b.walls[base.box.lo[2]].position);
  const Vec3 hi(b.walls[base.box.hi[0]].position, b.walls[base.box.hi[1]].position, b.walls[base.box.hi[2]].position);
  const Vec3 size = hi - lo;
  Specimen t;
  t.world = std::make_unique<World>();
  World& w = *t.world;
  w.settings = b.settings;
  for (const Material& m : b.materials) w.add_material(m);
  for (const ClumpTemplate& tp : b.templates) w.add_template(tp);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) {
        const Vec3 shift(i * size.x(), j * size.y(), k * size.z());
        for (int p = 0; p < b.body_count(); ++p)
          w.add_body(b.body_template[p], b.body_material[p], b.position[p] + shift, b.orientation[p]);
      }
  const Vec3 top = lo + Vec3(nx * size.x(), ny * size.y(), nz * size.z());
  for (const Wall& wall : b.walls) {
    Wall c = wall;
    c.position = wall.side == 0 ? lo[wall.axis] : top[wall.axis];
    c.velocity = 0;
    w.add_wall(c);
  }
  w.finalize();
  t.box = find_wall_box(w);
  t.d50 = base.d50;
  t.solid_volume = base.solid_volume * nx * ny * nz;
  return t;
}

void engine_case(const std::string& name, const Specimen& sp, long steps, int reps) {
  for (Wall& w : sp.world->walls) w.velocity = 0;
  time_case(name, sp, steps, reps, [&](Specimen& s) {
    for (long k = 0; k < steps; ++k) s.world->step();
  });
}

}  // namespace

int main(int argc, char** argv) {
  std::set<std::string> cases;
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0)
      quick = true;
    else
      cases.insert(argv[i]);
  }
  if (cases.empty()) cases = {"a", "b", "c"};
  const long scale = quick ? 10 : 1;
  omp_set_num_threads(2);
  if (cases.count("a")) {
    const Specimen sp = dense_packing(2300, p2());
    shear_case("a_clumps_P2_2300_b0.5", sp, 2300, p2(), ShearPath::true_triaxial, 2000 / scale, 3);
  }
  if (cases.count("b")) {
    omp_set_num_threads(2);
    const Specimen sp = dense_packing(20000, sphere());
    shear_case("b_spheres_20000_triaxial", sp, 20000, sphere(), ShearPath::triaxial_compression, 1000 / scale, 3);
  }
  if (cases.count("c")) {
    omp_set_num_threads(2);
    const Specimen s3 = dense_packing(1000, sphere());
    // a few hundred steps each: with the walls at rest a packing at kappa = 1e4 relaxes
    // its stress by creep within thousands of steps (1e-4 of strain unloads it)
    engine_case("c_spheres_1e3", s3, 600 / scale, 3);
    omp_set_num_threads(2);
    const Specimen s4 = dense_packing(10000, sphere());
    engine_case("c_spheres_1e4", s4, 300 / scale, 3);
    {
      const Specimen s5 = tiled(s4, 5, 2, 1);
      engine_case("c_spheres_1e5", s5, 30 / scale + 1, 3);
    }
    {
      const Specimen s6 = tiled(s4, 5, 5, 4);
      engine_case("c_spheres_1e6", s6, quick ? 2 : 6, 1);
    }
  }
  return 0;
}
