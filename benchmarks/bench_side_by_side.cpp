// benchmarks/bench_side_by_side.cpp -- granlab's half of the side-by-side with YADE
// (benchmarks/yade_side_by_side.sh runs both halves and prints the ratios).
//
// What it does:
//  1. builds the specimen with the laboratory (bench_common.hpp): N four-sphere clumps
//     (the library's P2) or N spheres, consolidated at 100 kPa between six walls;
//  2. puts it at rest (velocities and tangential springs zero, walls still) and writes
//     it to DIR/packing.json for YADE: every clump's sub-spheres (world frame), the
//     walls, the time step, the strain rate and the contact parameters;
//  3. shears it from that state with the laboratory's shear stage (true triaxial,
//     b = 0.5, sigma3 = 100 kPa held by the servo, X1 strained at the given rate) for
//     `steps` steps at 1 and 2 threads, three times each, and prints a line per thread
//     count with the median steps per second and the state at the end: the wall
//     stresses and the mean number of particle contacts per particle (walls excluded).
//
// With `at_rest` last it does instead the job of the LIGGGHTS side-by-side: a packing
// jammed without friction (at_rest below), exported, and stepped with every wall at rest.
//
// How: build/benchmarks/bench_side_by_side DIR clumps|spheres N STEPS [at_rest]
#include "bench_common.hpp"

#include "analysis/micro_measures.hpp"

#include <nlohmann/json.hpp>

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

using namespace granlab;
using namespace granlab::bench;

namespace {

void put_at_rest(World& w) {
  for (Vec3& v : w.velocity) v.setZero();
  for (Vec3& l : w.ang_momentum) l.setZero();
  for (Vec3& o : w.ang_velocity) o.setZero();
  for (Contact& c : w.pairs) c.spring.setZero();
  for (Contact& c : w.wall_contacts) c.spring.setZero();
  for (Wall& x : w.walls) x.velocity = 0;
}

double mean_particle_contacts(const World& w) {
  const std::vector<int> z = particle_contact_numbers(w);
  double sum = 0;
  for (int k : z) sum += k;
  return sum / static_cast<double>(z.size());
}

void export_packing(const Specimen& sp, const std::string& file, double rate, const Material& m) {
  const World& w = *sp.world;
  nlohmann::json j;
  j["dt"] = w.settings.dt;
  j["strain_rate"] = rate;
  j["sigma3"] = 1e5;
  j["b"] = 0.5;
  j["kn"] = m.kn;
  j["ks"] = m.ks;
  j["friction"] = m.friction;
  j["wall_friction"] = 0.0;
  j["density"] = m.density;
  j["damping_ratio"] = m.damping_ratio;
  j["local_damping"] = w.settings.damping_coefficient;
  j["skin"] = w.settings.skin;
  std::vector<double> masses = w.mass;
  std::nth_element(masses.begin(), masses.begin() + masses.size() / 2, masses.end());
  j["median_mass"] = masses[masses.size() / 2];
  Vec3 lo, hi;
  for (int k = 0; k < 3; ++k) lo[k] = w.walls[sp.box.lo[k]].position, hi[k] = w.walls[sp.box.hi[k]].position;
  j["walls"] = {{"lo", {lo.x(), lo.y(), lo.z()}}, {"hi", {hi.x(), hi.y(), hi.z()}}};
  j["clumps"] = nlohmann::json::array();
  for (int i = 0; i < w.body_count(); ++i) {
    nlohmann::json spheres = nlohmann::json::array();
    const uint32_t s1 = i + 1 < w.body_count() ? w.first_sub[i + 1] : static_cast<uint32_t>(w.sub_count());
    for (uint32_t s = w.first_sub[i]; s < s1; ++s)
      spheres.push_back({w.sub_position[s].x(), w.sub_position[s].y(), w.sub_position[s].z(), w.sub_radius[s]});
    j["clumps"].push_back(spheres);
  }
  std::ofstream(file) << j.dump() << '\n';
}

// The at-rest job of the LIGGGHTS side-by-side (benchmarks/liggghts_side_by_side.sh): a
// packing jammed without friction and given friction 0.5 (its contacts carry no
// tangential spring, so the export, which cannot carry them, loses nothing, and stepped
// with the walls at rest it stays jammed at its pressure; a packing consolidated with
// friction and its springs reset collapses at fixed volume instead: contacts per particle
// 3.2 -> 0.1 in 10,000 steps), exported, then stepped `steps` steps with every wall at
// rest at 1 and 2 threads.
int at_rest(const std::filesystem::path& dir, bool clumps, int n, long steps) {
  Specimen prepared = dense_packing(n, clumps ? p2() : sphere(), true);
  put_at_rest(*prepared.world);
  export_packing(prepared, (dir / "packing.json").string(), 0, prepared.world->materials[0]);
  const double z0 = mean_particle_contacts(*prepared.world);
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    std::vector<double> times;
    double z = 0;
    Vec3 sigma = Vec3::Zero();
    for (int rep = 0; rep < 3; ++rep) {
      World w = *prepared.world;
      const auto t0 = std::chrono::steady_clock::now();
      for (long k = 0; k < steps; ++k) w.step();
      times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      z = mean_particle_contacts(w);
      sigma = wall_stresses(w, prepared.box);
    }
    std::sort(times.begin(), times.end());
    const double t = times[1];
    std::printf("code=granlab case=%s_%d_at_rest threads=%d steps=%ld seconds=%.3f steps_per_s=%.1f contacts_per_particle=%.3f "
                "(at the start %.3f) mean_wall_stress=%.0f\n",
                clumps ? "clumps" : "spheres", n, threads, steps, t, steps / t, z, z0, sigma.mean());
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 6 && std::strcmp(argv[5], "at_rest") == 0) {
    std::filesystem::create_directories(argv[1]);
    return at_rest(argv[1], std::strcmp(argv[2], "clumps") == 0, std::atoi(argv[3]), std::atol(argv[4]));
  }
  if (argc != 5) {
    std::fprintf(stderr, "usage: bench_side_by_side DIR clumps|spheres N STEPS [at_rest]\n");
    return 2;
  }
  const std::filesystem::path dir(argv[1]);
  const bool clumps = std::strcmp(argv[2], "clumps") == 0;
  const int n = std::atoi(argv[3]);
  const long steps = std::atol(argv[4]);
  std::filesystem::create_directories(dir);
  omp_set_num_threads(2);
  const ClumpTemplate shape = clumps ? p2() : sphere();
  Specimen prepared = dense_packing(n, shape);
  put_at_rest(*prepared.world);
  const double rho = prepared.world->materials[0].density;
  const double rate = 1e-3 / (prepared.d50 * std::sqrt(rho / 1e5));  // I = 1e-3 at 100 kPa
  export_packing(prepared, (dir / "packing.json").string(), rate, prepared.world->materials[0]);
  const RunDef def = shear_stage(n, shape, ShearPath::true_triaxial, steps, rate);

  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    std::vector<double> times;
    Vec3 sigma = Vec3::Zero();
    double z = 0;
    for (int rep = 0; rep < 3; ++rep) {
      Specimen sp = prepared.copy();
      const auto t0 = std::chrono::steady_clock::now();
      run_stages(def, sp, {});
      times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      sigma = wall_stresses(*sp.world, sp.box);
      z = mean_particle_contacts(*sp.world);
    }
    std::sort(times.begin(), times.end());
    const double t = times[1];
    std::printf("code=granlab case=%s_%d threads=%d steps=%ld seconds=%.3f steps_per_s=%.1f sigma1=%.0f sigma2=%.0f "
                "sigma3=%.0f contacts_per_particle=%.3f\n",
                clumps ? "clumps" : "spheres", n, threads, steps, t, steps / t, sigma[0], sigma[1], sigma[2], z);
    std::fflush(stdout);
  }
  // the state it starts from, for the comparison with YADE's first step
  const Vec3 start = wall_stresses(*prepared.world, prepared.box);
  std::printf("code=granlab case=%s_%d start sigma1=%.0f sigma2=%.0f sigma3=%.0f contacts_per_particle=%.3f\n",
              clumps ? "clumps" : "spheres", n, start[0], start[1], start[2], mean_particle_contacts(*prepared.world));
  return 0;
}
