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

// A prepared specimen shared by runs that differ only in their shear stage: DIR holds
// kPreparedFile (the state at the shear stage's start, a checkpoint named by `key`) and
// macro.csv (the preparation's records).
struct PreparedSpecimen {
  std::string dir;
  std::string key;
};
inline constexpr const char* kPreparedFile = "prepared.bin";

// Runs the stages before the shear stage and saves the specimen there into p.dir.
void prepare_to_folder(const RunDef& def, const Json& config, const PreparedSpecimen& p,
                       const std::function<void()>& tick = {});

// `progress` and `tick` as in RunCallbacks (lab/run.hpp). `from`: start from that
// prepared specimen (unless DIR.partial holds a checkpoint of this run); the run is the
// same, bit for bit, as one that prepared its own.
RunSummary run_to_folder(const RunDef& def, const Json& config, const std::string& dir,
                         const std::function<void(const Progress&)>& progress,
                         const std::function<void()>& tick = {}, const PreparedSpecimen* from = nullptr);

}  // namespace granlab
