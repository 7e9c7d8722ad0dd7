// app/report.hpp -- `granlab report DIR`: the page a researcher reads after a
// campaign (or one run): curves of every run overlaid, the band of each run, one table.
//
// DIR is a campaign folder (one sub-folder per run, as `granlab run -o DIR` writes) or a
// single run folder. For every complete run (summary.json and results.h5 present) the
// band analysis (band_tool.hpp) is run into RUN/band/ unless band.json there is newer
// than results.h5 and came from this version of the detection (its "detector", with
// the height profile removed). Then
//   DIR/plots/sin_phi.png, eps_v.png, b.png, Zm.png, Iuf.png   shearing rows of every
//              run's macro.csv against eps1, overlaid (gnuplot; the .gp and .dat kept)
//   DIR/report.md and DIR/report.html   the table, one row per run: b (target and
//              measured), sigma3, sigma3 faces, shape, mu_r, e0, phi_max, psi_max,
//              band angle, thickness, confidence, pattern, Zm at the end, the theory
//              angles (Mohr-Coulomb, Roscoe, Arthur); then the curves and each run's
//              X1-X3 rotation map.
#pragma once

#include "band_tool.hpp"

#include <string>

namespace granlab {

struct ReportOptions {
  bool plots = true;   // run gnuplot
  bool redo_bands = false;
  int band_since = -1; // passed to the band analysis of every run
};

// Text from a config, a folder name or data as it stands in an HTML page (<, >, &, quotes escaped).
std::string html_escaped(const std::string& s);

// Returns the number of runs in the report; throws ConfigError when DIR holds none.
int write_report(const std::string& dir, const ReportOptions& opt);

}  // namespace granlab
