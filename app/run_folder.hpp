// app/run_folder.hpp -- one laboratory run written into its folder: macro.csv, results.h5
// (+ results.xmf), summary.json, config.json and the manifest; written to DIR.partial
// and renamed to DIR on success (app/output_folder.hpp).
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
