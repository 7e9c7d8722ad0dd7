// app/run_folder.hpp -- one laboratory run written into its folder: macro.csv, results.h5
// (+ results.xmf), summary.json, config.json and the manifest; written to DIR.partial
// and renamed to DIR on success (app/output_folder.hpp).
//
// Checkpoints: every output.checkpoint_every (wall seconds or steps) and at SIGTERM or
// SIGINT, DIR.partial/checkpoint.bin takes the run's whole state (lab/checkpoint.hpp)
// and the length of macro.csv, the records and the frames so far; written to a .tmp
// file and renamed, so a kill never leaves a torn one. At a signal the run stops there
// (RunInterrupted) and DIR.partial stays. A run started on a folder whose DIR.partial
// holds a checkpoint of the same config by the same build continues from it: macro.csv
// cut back to the checkpoint's length, the later frames dropped; the finished run is
// bit-identical to one never interrupted. results.h5 is written whole at the end (the
// frames wait in DIR.partial/frames/, each a complete file: analysis/hdf5_output.hpp).
#pragma once

#include "../lab/run.hpp"
#include "config/json_reader.hpp"

#include <functional>
#include <string>

namespace granlab {

// `progress` and `tick` as in RunCallbacks (lab/run.hpp).
RunSummary run_to_folder(const RunDef& def, const Json& config, const std::string& dir,
                         const std::function<void(const Progress&)>& progress,
                         const std::function<void()>& tick = {});

}  // namespace granlab
