// app/calibrate_lab.hpp -- the calibration's laboratory (used by calibrate_tool.cpp):
// a measured test mapped onto a run of the model (its sigma3, initial state, stiffness,
// strain and packing seed set through JSON pointers), batches of runs through the
// campaign runner cached by config hash, an evaluated model's errors against the
// measured curves, and the fit loop that prints a line per evaluation.
#pragma once

#include "../calibrate/features.hpp"
#include "config/calibrate_config.hpp"
#include "calibrate_tool.hpp"
#include "campaign.hpp"
#include "output_folder.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace granlab::calibration {

// Model changes in the order they apply: pointer -> value.
using Settings = std::vector<std::pair<std::string, Json>>;

// A batch of runs stopped by SIGTERM or SIGINT: the calibration stops (run_calibration).
struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("stopped by a signal") {}
};

struct RunOutcome {
  std::string name;
  TriaxialCurve curve;
  Json summary;
};

// A run folder's shearing rows of macro.csv as a curve (eps1 from the start of shearing).
inline TriaxialCurve read_shear_curve(const fs::path& run) {
  std::ifstream in(run / "macro.csv");
  std::string line;
  std::map<std::string, size_t> col;
  TriaxialCurve c;
  bool header = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ',')) cells.push_back(x);
    if (header) {
      for (size_t k = 0; k < cells.size(); ++k) col[cells[k]] = k;
      for (const char* k : {"stage", "eps1", "eps_v", "sigma1", "sigma2", "sigma3"})
        if (!col.count(k)) throw std::runtime_error((run / "macro.csv").string() + " has no column " + k);
      header = false;
      continue;
    }
    if (cells.size() < col.size() || cells[col["stage"]].rfind("shear", 0) != 0) continue;
    c.eps_a.push_back(std::stod(cells[col["eps1"]]));
    c.eps_v.push_back(std::stod(cells[col["eps_v"]]));
    c.sigma1.push_back(std::stod(cells[col["sigma1"]]));
    c.sigma2.push_back(std::stod(cells[col["sigma2"]]));
    c.sigma3.push_back(std::stod(cells[col["sigma3"]]));
  }
  return c;
}

// Whether every declared parameter points into the model's shear stage (its last stage):
// then the fit's evaluations differ from each other only in their shearing.
inline bool declared_in_shear_stage(const CalibrationDef& def) {
  const Json& stages = def.campaign.value("stages", Json::array());
  if (!stages.is_array() || stages.empty() || def.declared.empty()) return false;
  const std::string shear = "/stages/" + std::to_string(stages.size() - 1) + "/";
  for (const PointerParameter& p : def.declared) {
    if (p.pointer.rfind(shear, 0) != 0) return false;
    for (const auto& [q, ratio] : p.scales)
      if (q.rfind(shear, 0) != 0) return false;  // a value it scales outside the shear stage
  }
  return true;
}

class Laboratory {
 public:
  Laboratory(const CalibrationDef& def, const std::map<std::string, MeasuredTest>& data, const fs::path& dir,
             const CalibrateOptions& opt)
      : def_(def), data_(data), runs_dir_(dir / "runs") {
    copt_.threads = opt.threads;
    copt_.jobs = opt.jobs;
    copt_.log_runs = false;
    // the calibration's process runs campaign after campaign: a one-run batch in this
    // process would leave it OpenMP threads, and a later batch's forked runs could hang
    copt_.always_fork = true;
    // each test's specimen is prepared once, for every evaluation whose model changes only
    // its shear stage (a fitted shear-stage friction): DIR/runs/.prepared; kept only when
    // every declared parameter lies in the shear stage, since a kept specimen costs disk
    // (about 0.3 MB for 216 spheres) and serves nobody when the fit changes the preparation
    copt_.keep_preparations = declared_in_shear_stage(def);
    runner_ = opt.runner ? opt.runner : CampaignRunner(run_campaign);
  }

  // The run of test `id` in the model with `s` applied, on packing `seed`.
  Json test_config(const Settings& s, const std::string& id, long seed) const {
    const MeasuredTest& t = data_.at(id);
    Json c = def_.campaign;
    for (const auto& [p, v] : s) {
      c[Json::json_pointer(p)] = v;
      if (const auto f = def_.scaled_with.find(p); f != def_.scaled_with.end() && v.is_number())
        for (const auto& [q, ratio] : f->second) c[Json::json_pointer(q)] = ratio * v.get<double>();
    }
    for (const std::string& p : def_.sigma3_pointers) c[Json::json_pointer(p)] = t.sigma3_0;
    const InitialStateDef& is = def_.initial_state;
    if (!is.pointer.empty()) c[Json::json_pointer(is.pointer)] = initial_state_value(t);
    if (!def_.stiffness.pointers.empty()) {
      const Json::json_pointer first(def_.stiffness.pointers.front());
      if (c.contains(first) && c.at(first).is_number() && c.at(first).get<double>() > 0) {
        const double factor = def_.stiffness.kappa * t.sigma3_0 * def_.stiffness.d50 / c.at(first).get<double>();
        for (const std::string& p : def_.stiffness.pointers) {
          const Json::json_pointer jp(p);
          if (c.contains(jp) && c.at(jp).is_number()) c[jp] = c.at(jp).get<double>() * factor;
        }
      }
    }
    if (!def_.b_pointer.empty()) c[Json::json_pointer(def_.b_pointer)] = def_.measured_b.at(id);
    if (!def_.axial_strain_pointer.empty()) c[Json::json_pointer(def_.axial_strain_pointer)] = def_.max_axial_strain;
    c[Json::json_pointer(def_.seed_pointer)] = seed;
    return c;
  }

  // the model value of the test's initial state (initial_state.pointer)
  double initial_state_value(const MeasuredTest& t) const {
    const InitialStateDef& is = def_.initial_state;
    if (!is.from_relative_density) return t.e0;
    return is.model_at_loosest + relative_density(t) * (is.model_at_densest - is.model_at_loosest);
  }

  // the test's relative density: the programme's Dr0, else from its e0 and the data's e
  // range where the initial state gives one (NaN without either)
  double relative_density(const MeasuredTest& t) const {
    if (std::isfinite(t.relative_density)) return t.relative_density;
    const InitialStateDef& is = def_.initial_state;
    if (!is.from_relative_density) return NAN;
    return (is.data_e_max - t.e0) / (is.data_e_max - is.data_e_min);
  }

  // Runs every config (the finished ones are found in the cache); a failed run gives
  // no outcome.
  std::vector<std::optional<RunOutcome>> run(const std::vector<Json>& configs) {
    std::vector<CampaignRun> runs;
    std::vector<std::string> names;
    for (const Json& c : configs) {
      const std::string name = "run_" + text_hash(c.dump());
      names.push_back(name);
      bool dup = false;
      for (const CampaignRun& r : runs) dup = dup || r.name == name;
      if (dup) continue;
      CampaignRun r;
      r.name = name;
      r.config = c;
      r.def = read_run(c);
      runs.push_back(std::move(r));
    }
    std::fflush(nullptr);
    if (runner_(runs, Json{{"calibration_runs", names}}, runs_dir_.string(), copt_) >= kInterruptedStatus) throw Interrupted();
    std::vector<std::optional<RunOutcome>> out;
    for (const std::string& n : names) {
      const fs::path d = runs_dir_ / n;
      if (!fs::exists(d) || !check_manifest(d).empty()) {
        out.emplace_back();
        continue;
      }
      used_.insert(n);
      out.push_back(RunOutcome{n, read_shear_curve(d), read_json_file((d / "summary.json").string())});
    }
    return out;
  }

  const std::set<std::string>& used() const { return used_; }

 private:
  const CalibrationDef& def_;
  const std::map<std::string, MeasuredTest>& data_;
  fs::path runs_dir_;
  CampaignOptions copt_;
  CampaignRunner runner_;
  std::set<std::string> used_;
};

// One evaluated model: its runs on some tests and seeds, its errors and features.
struct Evaluation {
  Settings settings;
  std::map<std::string, std::vector<std::optional<RunOutcome>>> runs;  // test -> per seed
  std::map<std::string, CurveError> error;                            // test -> RMS over the seeds
  double overall = INFINITY;                                          // RMS of the combined errors
};

class Loop {
 public:
  Loop(const CalibrationDef& def, const std::map<std::string, MeasuredTest>& data, Laboratory& lab)
      : def_(def), data_(data), lab_(lab) {}

  Evaluation evaluate(const Settings& s, const std::vector<std::string>& tests, const std::vector<long>& seeds) {
    std::vector<Json> configs;
    for (const std::string& t : tests)
      for (long seed : seeds) configs.push_back(lab_.test_config(s, t, seed));
    const auto out = lab_.run(configs);
    Evaluation e;
    e.settings = s;
    double sum = 0;
    size_t k = 0;
    bool failed = false;
    for (const std::string& t : tests) {
      // the error of the mean model curve over the seeds: the measured specimen stands for
      // the ensemble of packings, and the model's scatter between seeds is no error of it
      for (size_t j = 0; j < seeds.size(); ++j) e.runs[t].push_back(out[k++]);
      std::vector<const TriaxialCurve*> curves;
      for (const auto& run : e.runs[t])
        if (run)
          curves.push_back(&run->curve);
        else
          failed = true;
      CurveError& err = e.error[t];
      if (!curves.empty()) err = curve_error(curves, data_.at(t).curve, def_.max_axial_strain, def_.ratio);
      const double c = err.combined(def_.weight_ratio, def_.weight_eps_v);
      if (!std::isfinite(c)) failed = true;
      sum += c * c;
    }
    e.overall = failed ? INFINITY : std::sqrt(sum / static_cast<double>(tests.size()));
    return e;
  }

  // The error of each seed's runs alone (RMS of the combined errors over the tests), per
  // seed in the evaluation's order; inf where a run failed.
  std::vector<double> seed_errors(const Evaluation& e) const {
    std::vector<double> out;
    for (size_t j = 0;; ++j) {
      double sum = 0;
      size_t n = 0;
      for (const auto& [t, runs] : e.runs) {
        if (j >= runs.size()) return out;
        const double c = runs[j] ? curve_error(runs[j]->curve, data_.at(t).curve, def_.max_axial_strain, def_.ratio)
                                       .combined(def_.weight_ratio, def_.weight_eps_v)
                                 : INFINITY;
        sum += std::isfinite(c) ? c * c : INFINITY;
        ++n;
      }
      if (n == 0) return out;
      out.push_back(std::sqrt(sum / static_cast<double>(n)));
    }
  }

  // The error of the mean model curve over the seeds at `seeds` (indices into the
  // evaluation's seeds), RMS of the combined errors over the tests, as `evaluate` reads it
  // on all of them; inf where one of those runs failed.
  double subset_error(const Evaluation& e, const std::vector<size_t>& seeds) const {
    double sum = 0;
    for (const auto& [t, runs] : e.runs) {
      std::vector<const TriaxialCurve*> curves;
      for (size_t j : seeds) {
        if (j >= runs.size() || !runs[j]) return INFINITY;
        curves.push_back(&runs[j]->curve);
      }
      if (curves.empty()) return INFINITY;
      const double c = curve_error(curves, data_.at(t).curve, def_.max_axial_strain, def_.ratio)
                           .combined(def_.weight_ratio, def_.weight_eps_v);
      if (!std::isfinite(c)) return INFINITY;
      sum += c * c;
    }
    return e.runs.empty() ? INFINITY : std::sqrt(sum / static_cast<double>(e.runs.size()));
  }

  // Fits `params` (applied after `fixed`) to the train tests; prints a line per evaluation.
  // `visited`, when given, receives every evaluation the fit made (its runs are cached: the
  // features' range within the noise is read from them, Tracer::range_within_noise).
  Evaluation fit(const std::string& label, const Settings& fixed, const std::vector<FitParameter>& params,
                 FitOptions opt, FitResult* result, std::vector<Evaluation>* visited = nullptr) {
    int n = 0;
    auto settings_of = [&](const std::vector<double>& x) {
      Settings s = fixed;
      for (size_t k = 0; k < params.size(); ++k) s.emplace_back(params[k].name, x[k]);
      return s;
    };
    auto error = [&](const std::vector<double>& x) {
      Evaluation e = evaluate(settings_of(x), def_.train, def_.fit_seeds);
      const double overall = e.overall;
      if (visited) visited->push_back(std::move(e));
      std::string xs;
      for (size_t k = 0; k < x.size(); ++k) xs += (k ? ", " : "") + params[k].name + " " + fmt(x[k]);
      std::fprintf(stderr, "granlab calibrate: %s %d/%d: %s -> train error %.4f\n", label.c_str(), ++n,
                   opt.max_evaluations, xs.c_str(), overall);
      return overall;
    };
    *result = fit_parameters(params, error, opt);
    return evaluate(settings_of(result->x), def_.train, def_.fit_seeds);
  }

  static std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", v);
    return b;
  }

 private:
  const CalibrationDef& def_;
  const std::map<std::string, MeasuredTest>& data_;
  Laboratory& lab_;
};

// The features of a model run, read on the measured curve's strains (sampled_at).
inline std::vector<double> features_of(const std::optional<RunOutcome>& r, const TriaxialCurve& measured, double max_strain) {
  if (!r) return std::vector<double>(kFeatureCount, NAN);
  try {
    return feature_vector(curve_features(sampled_at(r->curve, measured.eps_a), max_strain));
  } catch (const std::invalid_argument&) {
    return std::vector<double>(kFeatureCount, NAN);
  }
}

// The mean features of the first `n` runs (the fit seeds), over those that completed.
inline std::vector<double> mean_features(const std::vector<std::optional<RunOutcome>>& runs, size_t n,
                                         const TriaxialCurve& measured, double max_strain) {
  std::vector<double> m(kFeatureCount, 0.0);
  std::vector<int> count(kFeatureCount, 0);
  for (size_t k = 0; k < std::min(n, runs.size()); ++k) {
    const std::vector<double> f = features_of(runs[k], measured, max_strain);
    for (int j = 0; j < kFeatureCount; ++j)
      if (std::isfinite(f[j])) m[j] += f[j], ++count[j];
  }
  for (int j = 0; j < kFeatureCount; ++j) m[j] = count[j] ? m[j] / count[j] : NAN;
  return m;
}

}  // namespace granlab::calibration
