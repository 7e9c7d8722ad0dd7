// app/campaign.hpp -- a campaign: one run config plus an optional sweep.
//
//   "sweep": { "/stages/3/b": [0, 0.25, 0.5], "/specimen/seed": [1, 2] }
// Each key is a JSON pointer into the campaign; the runs are the cartesian product of
// the value lists, in key order, each named by its values ("b=0.25_seed=2"; "run" with
// no sweep). `granlab run` writes DIR/NAME/ per run and DIR/campaign.json, skips runs
// whose DIR/NAME/summary.json exists with an unchanged config.json, and runs the rest in
// parallel processes (one per core, the cores shared by OpenMP when fewer runs remain).
#pragma once

#include "config/json_reader.hpp"
#include "config/run_config.hpp"

#include <functional>
#include <string>
#include <vector>

namespace granlab {

struct CampaignRun {
  std::string name;
  Json config;  // the run's full config (sweep removed, values set)
  RunDef def;
};

// Expands and validates every run; ConfigError (naming the path in the campaign, or the
// swept pointer) on bad input.
std::vector<CampaignRun> expand_campaign(const Json& campaign);

// The runs (in the campaign's order) whose names match any of `patterns` (fnmatch: *
// and ?, no path rules): `granlab run --only`. ConfigError naming --only for a pattern
// that matches no run.
std::vector<CampaignRun> runs_matching(const std::vector<CampaignRun>& runs, const std::vector<std::string>& patterns);

struct CampaignOptions {
  int jobs = 0;            // parallel runs; 0: one per core
  int threads = 0;         // cores the campaign uses in all (threads x runs); 0: all
  bool progress = false;   // progress lines on stderr
  bool force = false;      // rerun complete runs too
  bool timers = false;     // print each run's time per phase of the step
  bool log_runs = true;    // a line per run done or skipped (a calibration prints its own)
  bool share_preparation = true;  // runs that differ only in their shear stage prepare once
  // a run alone prepares into DIR/.prepared too, for later campaigns in DIR to start from
  // (a calibration's evaluations: only the shear stage differs between them)
  bool keep_preparations = false;
  // >= 0: run only the run with this index in the campaign's order (a Slurm array task,
  // app/slurm.hpp): DIR held by a shared lock and the run by its own, so that the
  // array's tasks write one campaign folder side by side; its own preparation, or the
  // shared one when DIR/.prepared/ holds it
  long task = -1;
  // every run in a process of its own, a run alone too: for a caller that runs many
  // campaigns in one process (a calibration's evaluations), which must never run OpenMP
  // threads itself, since a process forked after its parent ran them can hang in them
  bool always_fork = false;
};

// The status of a campaign or run stopped by SIGTERM or SIGINT, its runs' checkpoints kept.
inline constexpr int kInterruptedStatus = 130;

// Runs the campaign; returns 0 when all runs completed (or were complete), 3 when a run
// went unstable, 1 when one failed otherwise, kInterruptedStatus when it was stopped
// (running it again continues from the checkpoints).
int run_campaign(const std::vector<CampaignRun>& runs, const Json& campaign, const std::string& dir,
                 const CampaignOptions& opt);

// What runs a batch of runs (run_campaign, or the MPI ranks' dispatcher: mpi_runner.hpp).
using CampaignRunner = std::function<int(const std::vector<CampaignRun>&, const Json&, const std::string&,
                                         const CampaignOptions&)>;

// For runners whose runs are tasks (MPI ranks): the runs (indices, ascending) that each
// prepare a specimen which two or more of the runs not complete in DIR would share (or
// one, with keep_preparations) and which DIR/.prepared/ does not hold yet. prepare_shared makes one of them there, as
// run_campaign does before the runs that share it; a task then starts from it. Returns
// 0, or 1 with the reason printed.
std::vector<size_t> shared_preparations(const std::vector<CampaignRun>& runs, const std::string& dir,
                                        const CampaignOptions& opt);
int prepare_shared(const std::vector<CampaignRun>& runs, size_t leader, const std::string& dir);

}  // namespace granlab
