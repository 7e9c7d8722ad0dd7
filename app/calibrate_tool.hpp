// app/calibrate_tool.hpp -- `granlab calibrate CALIBRATION.json -o DIR`: the
// closed loop that holds the model against measured curves.
//
//   1. fit the declared parameters to the train tests (calibrate/fit.hpp), every
//      evaluation one run per test through the campaign runner, in parallel, each run
//      cached in DIR/runs/ under the hash of its config (a killed or repeated
//      calibration reuses every finished run);
//   2. the residual: per test the RMS error of the stress ratio and eps_v curves, and the
//      features of calibrate/features.hpp, measured minus model (the model's mean over
//      its fit seed and the noise seeds), with their trends over sigma3 and e0; the
//      seed-to-seed spread of each feature is its noise;
//   3. trace (calibrate/trace.hpp): the sensitivity of the features to each candidate
//      effect and to the declared parameters at the fitted point, on the fit seed; the
//      ranking and the verdict: an effect's name, "none" or "unexplained";
//   4. a named effect is added and the model refitted with its parameters and the
//      declared ones free, starting where the projection points; with "rounds" above
//      1, steps 2-4 again on the refitted model among the candidates left, while a
//      round names an effect;
//   5. errors before and after, on the train and the validate tests.
// DIR receives calibration.json (everything above, every run used, the dimensionless
// mapping of every test: sigma3, e0 targets and reached, kappa, I), report.html with
// PNG plots (measured against model curves before and after, for every test) and
// runs/. Format of CALIBRATION.json: app/config/calibrate_config.hpp.
#pragma once

#include "campaign.hpp"

#include <string>

namespace granlab {

struct CalibrateOptions {
  int threads = 0;       // cores in all (0: all)
  int jobs = 0;          // runs at a time (0: one per core)
  bool plots = true;     // gnuplot pictures in the report
  // what runs each batch of evaluations: empty for run_campaign on this machine, or the
  // MPI ranks' dispatcher (mpi_runner.hpp): the same runs, the same bytes
  CampaignRunner runner;
};

// Returns 0 when done. Bad input: ConfigError or DataError before anything is written.
// Stopped by SIGTERM or SIGINT while its runs run: kInterruptedStatus, every finished run
// kept in DIR/runs and each stopped one with its checkpoint, calibration.json untouched
// (an earlier one stays); the same command again continues from them. A batch the signal
// stopped is never read as runs that failed: the fit would go on from a missing
// evaluation and end somewhere no uninterrupted calibration does.
int run_calibration(const std::string& file, const std::string& dir, const CalibrateOptions& opt);

}  // namespace granlab
