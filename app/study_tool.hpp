// app/study_tool.hpp -- `granlab study DIR -o OUT`: the seed study's conclusions, point
// by point, from the campaigns of examples/seed_study/ (issue 18, item 6).
//
// `granlab study DIR... -o OUT`: each DIR holds the study's campaign folders, each
// written by `granlab run` or holding study records (below), and each optional (a
// campaign not run yet is reported as not run):
//   b_sweep/          true triaxial at b = 0 ... 1 over packing seeds (its b = 0 runs are
//                     the conventional triaxial compression, CTC)
//   plane_strain/     plane strain (PSC) on the same set-up
//   shapes/           P1 / P2 / P3 templates at one e0
//   confinement/      sigma3 100 / 500 / 1000 kPa
//   constant_volume/  seed 001's constant-volume plane strain
// The band of every complete run is read (and made, where missing or stale) by the
// campaign's report (app/report.hpp), so each campaign folder also gets its report.html
// with the rotation maps. Runs are grouped by their factor (b target, path, the
// template's sphericity, sigma3) with the packing seeds as replicates: every number is
// a median over seeds with its 5-95 % range (nearest-rank; for fewer than 20 seeds the
// smallest and largest).
//
// OUT (a new folder; written as OUT.partial and renamed when complete):
//   SEED_STUDY.md   one row per conclusion of seed 004 (section 4) and of seeds 000-003
//                   that granlab can test: the paper's claim, granlab's number with its
//                   range over seeds, the verdict and why. A trend is judged by its
//                   t statistic over the seeds' scatter (app/study_stats.hpp): agrees,
//                   does not agree, not resolved, or not tested (no scatter to judge by);
//                   a ratio whose sign agrees but whose size lies outside the published
//                   range "agrees in sign, not in size"; a campaign not run is "not run".
//   study.json      the same, with every group's statistics
//   records/CAMPAIGN/RUN.json  every run read, as a study record: its config, summary
//                   and band, and its shearing rows of eps1, sin_phi, eps_v, b and Zm
//                   (at most 600: every k-th and the last). A folder of records is read
//                   as a campaign folder is, so a study can go on from runs made on
//                   other machines (examples/seed_study/records/ keeps the seed study's);
//                   its table is the one the runs' folders give, its median curves those
//                   of the thinned rows. Of two runs of one name in the DIRs, the first
//                   DIR's is read.
//   figures/        each figure's data as CSV and, with gnuplot, as PNG: phi_b (phi_max
//                   against b with the Lade-Duncan and Matsuoka-Nakai curves calibrated
//                   at granlab's own b = 0), band_angle_b (with Mohr-Coulomb, Roscoe and
//                   Arthur), curves_b (phi_mob and eps_v against eps_a per b, medians
//                   over seeds), psc_b (b of plane strain against eps_a), zm_shape (Zm
//                   against eps_a per shape), confinement (phi, psi and band angle
//                   against sigma3)
#pragma once

#include <string>
#include <vector>

namespace granlab {

struct StudyOptions {
  bool plots = true;  // run gnuplot (figures and the campaigns' reports)
};

// Returns the number of conclusions judged (agrees, in sign or whole, or does not); ConfigError when a DIR
// holds none of the study's campaigns or OUT may not be written.
int write_seed_study(const std::vector<std::string>& dirs, const std::string& out, const StudyOptions& opt);

}  // namespace granlab
