// app/config/calibrate_config.hpp -- `granlab calibrate CALIBRATION.json`: the format,
// read into plain structs and validated once (nothing is run or written on bad input).
//
// {
//   "measured": {
//     "curves": "file.csv" | ["a.csv", ...],  // calibrate/measured.hpp; paths relative to
//     "programme": "programme.csv",           // the calibration file
//     "eps_v": "contraction_positive" | "dilation_positive",  // the files' sign of eps_v (required)
//     "tests": {"TMD21": "train", "TMD11": "validate", ...}   // the tests used, and their role
//   },
//   "model": {                                // the DECLARED model and how a test maps onto it
//     "campaign": { one run, as `granlab run` reads it (no sweep) } | "campaign_file": "run.json",
//     "sigma3": ["/stages/0/stress", ...],    // pointers set to the test's sigma_r0 (Pa)
//     "initial_state": {                      // optional: the test's initial density
//       "pointer": "/stages/0/void_ratio",    //   set to e0, or to a model value linear in the
//       "from": "e0" | "relative_density",    //   test's relative density Dr (from the programme's
//       "data_e_min": 0.677, "data_e_max": 1.054,  // Dr0_pct, else from e0 and the data's e range):
//       "model_at_loosest": 0.5, "model_at_densest": 0.0},  // value = loosest + Dr (densest - loosest):
//                                             //   a prepare stage's void ratio (the specimen's own
//                                             //   loosest and densest), or a compaction's friction
//     "stiffness": {"pointers": ["/material/kn", "/material/ks"], "kappa": 1e4, "d50": m}
//                                             // optional: scale those stiffnesses so that
//                                             // kappa = kn / (sigma3 d50) at every test's sigma3
//     "b": "/stages/3/b",                     // optional: set to the test's measured b =
//                                             // (s2 - s3) / (s1 - s3) (its sigma_2 column; 0
//                                             // without one); required when a test's measured b
//                                             // differs from the model's own by over 0.05
//     "axial_strain": "/stages/3/axial_strain",  // optional: set to fit.max_axial_strain
//     "seed": "/specimen/seed",               // the packing seed's pointer (default)
//     "fit_seeds": [5, 6],                    // every evaluation runs each test on these packings
//                                             // (default: the campaign's seed); its error is the
//                                             // mean model curve's over them, so that the fit
//                                             // follows the model's mean and not one
//                                             // realisation's chaos
//     "noise_seeds": [101, 102]               // the fitted model repeated on these packings too,
//   },                                        // for the seed-to-seed noise (default [101, 102])
//   "fit": {
//     "parameters": {"/material/friction": {"bounds": [0.1, 1.2], "start": 0.5}},
//     "objective": {"stress_ratio": "sigma1/sigma3" | "q/p",
//                   "weights": {"stress_ratio": 1, "eps_v": 1}},
//     "max_axial_strain": 0.1,                // the strain range compared (fraction)
//     "max_evaluations": 20, "algorithm": "bobyqa" | "sbplx", "tolerance": 0.01
//   },
//   "effects": {                              // the candidates the residual is traced to
//     "rolling_resistance": {
//       "set": {"/material/rolling_friction": 0.0},   // model changes that switch it on
//       "parameters": {"/material/rolling_friction":  // its parameters: bounds, the value it
//          {"bounds": [0, 0.6], "start": 0, "probe": 0.2}}}, // starts at, the step that probes it
//     "hertz_mindlin": {"set": {"/material": {...}}, "parameters": {...}}, ...
//   },
//   "effect_max_evaluations": 24,             // the refit with the traced effect (default 2x fit's)
//   "refit_alike": true,                      // candidates the trace does not tell from the top
//                                             // one are refitted too, and their errors over the
//                                             // seeds decide (default true; false: the
//                                             // projection's top alone)
//   "rounds": 1,                              // rounds of trace and refit at most (default 1): a
//                                             // round that names an effect is followed by another
//                                             // on the refitted model, among the candidates left,
//                                             // until one names none ("none" or "unexplained")
//   "features": ["phi_peak_deg", ...]         // the features the residual is traced in, names of
//                                             // feature_names() (default: default_features(), the
//                                             // six a laboratory report gives; "eps_v/eps_a_50",
//                                             // the volume's path before the peak, where the
//                                             // small-strain volume reading is trusted)
// }
// A declared parameter's pointer must name a number in the model; an effect's pointer
// must name a member of an object in the model (after its "set"), so that an effect may
// add a key the declared model leaves out.
#pragma once

#include "../../calibrate/features.hpp"
#include "../../calibrate/fit.hpp"
#include "../../calibrate/measured.hpp"
#include "json_reader.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace granlab {

struct PointerParameter {
  std::string pointer;
  double lo = 0, hi = 1, start = 0.5;
  double probe = 0;  // effects: the value whose runs measure the sensitivity
  bool log = false;  // "scale": "log": fitted on a logarithmic scale
  // "scales": model values that follow the parameter, each at its ratio to it in the
  // model (a linear law's ks with its kn): pointer, ratio
  std::vector<std::pair<std::string, double>> scales;
};

struct EffectDef {
  std::string name;
  Json set = Json::object();  // pointer -> value
  std::vector<PointerParameter> parameters;
  // declared parameters this effect takes the place of (a Hertz material's young where a
  // linear law's kn is fitted): left out of the model while the effect is on
  std::vector<std::string> replaces;
  bool replaces_parameter(const std::string& pointer) const {
    return std::find(replaces.begin(), replaces.end(), pointer) != replaces.end();
  }
};

struct InitialStateDef {
  std::string pointer;  // empty: the model's own initial state for every test
  bool from_relative_density = false;
  double data_e_min = 0, data_e_max = 0;              // the data's e range (Dr from e0 when the programme has no Dr0)
  double model_at_loosest = 0, model_at_densest = 0;  // the model value at Dr = 0 and at Dr = 1
};

struct StiffnessDef {
  std::vector<std::string> pointers;  // empty: stiffness as in the model
  double kappa = 0;
  double d50 = 0;  // m; 0: the grading's d50
};

struct CalibrationDef {
  std::vector<std::string> curve_files;
  std::string programme_file;
  EpsVSign eps_v_sign = EpsVSign::dilation_positive;
  std::vector<std::string> train, validate;  // test ids
  Json campaign;
  std::vector<std::string> sigma3_pointers;
  InitialStateDef initial_state;
  StiffnessDef stiffness;
  std::string axial_strain_pointer;
  std::string b_pointer;               // empty: the model's own b for every test
  std::map<std::string, double> measured_b;  // each test's b, read from its curve
  std::vector<std::string> data_notes;       // what the measured files' reading left out (measured_notes)
  double model_b = NAN;                // the model's own b (NaN: its path has none)
  std::string seed_pointer = "/specimen/seed";
  std::vector<long> fit_seeds;  // default: the campaign's seed
  std::vector<long> noise_seeds = {101, 102};
  std::vector<PointerParameter> declared;
  // every fitted pointer whose value others follow (its "scales"), declared or an effect's
  std::map<std::string, std::vector<std::pair<std::string, double>>> scaled_with;
  StressRatio ratio = StressRatio::sigma1_over_sigma3;
  double weight_ratio = 1, weight_eps_v = 1;
  double max_axial_strain = 0.1;
  FitOptions fit;
  std::vector<EffectDef> effects;
  int effect_max_evaluations = 0;  // 0: twice fit.max_evaluations
  bool refit_alike = true;         // refit the candidates alike to the top as well
  int rounds = 1;                  // rounds of trace and refit at most
  std::vector<int> features = default_features();  // the traced features, indices into feature_names()
};

// Reads and validates a calibration file; its measured files are read too (DataError
// naming the file and line, ConfigError naming the JSON path).
CalibrationDef read_calibration(const std::string& file);

}  // namespace granlab
