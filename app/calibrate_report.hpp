// app/calibrate_report.hpp -- the page of a calibration: DIR/report.html with, for
// every test, the measured curves against the model's before and after the traced
// effect (DIR/plots/TEST.png: the stress ratio and eps_v against eps_a; the .dat and .gp
// files kept beside them), the errors, the feature residuals and the ranking.
#pragma once

#include "../calibrate/features.hpp"
#include "config/json_reader.hpp"

#include <filesystem>
#include <map>
#include <string>

namespace granlab {

struct CalibrationCurveSet {
  TriaxialCurve measured, before, after;
  bool train = true;
};
using CalibrationCurves = std::map<std::string, CalibrationCurveSet>;

void write_calibration_report(const std::filesystem::path& dir, const Json& result, const CalibrationCurves& curves,
                              StressRatio ratio, double max_strain, bool plots);

}  // namespace granlab
