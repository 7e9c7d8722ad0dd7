// benchmarks/bench_common.hpp -- the specimen and timing helpers the benchmarks share.
//
// Every specimen is built by the laboratory's own builder and stages (lab/run.hpp), from
// C++ defs: loose cube, compaction at I = 1e-2 with frictionless grains, servo
// consolidation to 100 kPa; linear contacts Kn = 2e6 N/m (kappa = Kn / (p d50) = 1e4),
// Ks = 1.3e6 N/m, friction 0.5, damping ratio 0.1, local damping 0.1, grains 1.6-2.4 mm,
// smooth walls.
#pragma once

#include "lab/run.hpp"

#include <cstdio>
#include <fstream>
#include <string>

namespace granlab::bench {

inline double peak_rss_mb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}

// The library's P2 (seed 004 table 1) and a sphere, in radius-1 units.
inline ClumpTemplate p2() {
  return make_clump_template("grain", {{Vec3(0.425742, 0, 0.187372), 1}, {Vec3(-0.425742, 0, 0.187372), 1},
                                       {Vec3(0, 0.377031, -0.187372), 1}, {Vec3(0, -0.377031, -0.187372), 1}});
}
inline ClumpTemplate sphere() { return make_clump_template("grain", {{Vec3::Zero(), 1}}); }

// The benchmark material and specimen of n grains of `shape`, without stages.
inline RunDef bench_run(int n, const ClumpTemplate& shape) {
  RunDef r;
  r.material.name = "grain";
  r.material.kn = 2.0e6;
  r.material.ks = 1.3e6;
  r.material.friction = 0.5;
  r.material.damping_ratio = 0.1;
  Material wall = r.material;
  wall.name = "wall";
  wall.friction = 0;
  r.wall_material = wall;
  r.damping = {GlobalDamping::local, 0.1};
  r.specimen.particles = n;
  r.specimen.templates = {{"grain", shape}};
  r.specimen.grading = {{0.0016, 0}, {0.0024, 100}};
  r.output.frames = 0;
  return r;
}

// A consolidated dense packing of n grains; `jammed_frictionless`: compacted and
// consolidated with every pair's friction 0 and then given it back, so that no contact
// holds a tangential spring (a packing that stays jammed when its springs are reset).
// `rolling_friction`: the grains' mu_r, off while compacting (as the seed study's
// localising set-up, examples/seed_study/plane_strain_rolling_03.json).
inline Specimen dense_packing(int n, const ClumpTemplate& shape, bool jammed_frictionless = false,
                              double rolling_friction = 0) {
  RunDef def = bench_run(n, shape);
  def.material.rolling_friction = rolling_friction;
  CompactionDef compaction;
  compaction.stress = 1e5;
  compaction.rate.inertial_number = 1e-2;
  compaction.friction = 0.0;
  if (rolling_friction > 0) compaction.rolling_friction = 0.0;
  ConsolidationDef consolidation;
  consolidation.stress = 1e5;
  consolidation.tolerance = 0.01;
  consolidation.max_unbalanced = 0.05;
  def.stages = {compaction, consolidation};
  Specimen sp = build_specimen(def);
  const std::vector<ContactParams> with_friction = sp.world->pair_params;
  if (jammed_frictionless)
    for (ContactParams& p : sp.world->pair_params) p.friction = 0;
  const RunSummary s = run_stages(def, sp, {});
  sp.world->pair_params = with_friction;
  std::fprintf(stderr, "prepared %d grains in %ld steps (%.0f s), e = %.3f\n", n, s.steps, s.wall_seconds,
               s.final_void_ratio);
  return sp;
}

// The laboratory's shear stage (sigma3 = 100 kPa held) for `steps` steps at `rate`
// (1/s; 0: at I = 1e-3), true triaxial at b = 0.5 or another path.
inline RunDef shear_stage(int n, const ClumpTemplate& shape, ShearPath path, long steps, double rate = 0) {
  RunDef def = bench_run(n, shape);
  ShearDef shear;
  shear.path = path;
  if (path == ShearPath::true_triaxial) shear.b = 0.5;
  shear.sigma3 = 1e5;
  if (rate > 0) shear.rate.strain_rate = rate;
  shear.axial_strain = 0.5;
  shear.max_steps = steps;
  def.stages = {shear};
  return def;
}

}  // namespace granlab::bench
