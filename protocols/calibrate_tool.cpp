// protocols/calibrate_tool.cpp -- see calibrate_tool.hpp.
#include "calibrate_tool.hpp"

#include "../calibrate/trace.hpp"
#include "calibrate_config.hpp"
#include "calibrate_report.hpp"
#include "campaign.hpp"
#include "output_folder.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

namespace granlab {

namespace {

// Model changes in the order they apply: pointer -> value.
using Settings = std::vector<std::pair<std::string, Json>>;

struct RunOutcome {
  std::string name;
  TriaxialCurve curve;
  Json summary;
};

// A run folder's shearing rows of macro.csv as a curve (eps1 from the start of shearing).
TriaxialCurve read_shear_curve(const fs::path& run) {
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

class Laboratory {
 public:
  Laboratory(const CalibrationDef& def, const std::map<std::string, MeasuredTest>& data, const fs::path& dir,
             const CalibrateOptions& opt)
      : def_(def), data_(data), runs_dir_(dir / "runs") {
    copt_.threads = opt.threads;
    copt_.jobs = opt.jobs;
    copt_.log_runs = false;
  }

  // The run of test `id` in the model with `s` applied, on packing `seed`.
  Json test_config(const Settings& s, const std::string& id, long seed) const {
    const MeasuredTest& t = data_.at(id);
    Json c = def_.campaign;
    for (const auto& [p, v] : s) c[Json::json_pointer(p)] = v;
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
    if (!def_.axial_strain_pointer.empty()) c[Json::json_pointer(def_.axial_strain_pointer)] = def_.max_axial_strain;
    c[Json::json_pointer(def_.seed_pointer)] = seed;
    return c;
  }

  // the model value of the test's initial state (initial_state.pointer)
  double initial_state_value(const MeasuredTest& t) const {
    const InitialStateDef& is = def_.initial_state;
    if (!is.from_relative_density) return t.e0;
    const double dr = std::isfinite(t.relative_density) ? t.relative_density
                                                        : (is.data_e_max - t.e0) / (is.data_e_max - is.data_e_min);
    return is.model_at_loosest + dr * (is.model_at_densest - is.model_at_loosest);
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
    run_campaign(runs, Json{{"calibration_runs", names}}, runs_dir_.string(), copt_);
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
      CurveError& err = e.error[t];
      for (size_t j = 0; j < seeds.size(); ++j) {
        e.runs[t].push_back(out[k++]);
        const auto& run = e.runs[t].back();
        if (!run) {
          failed = true;
          continue;
        }
        const CurveError one = curve_error(run->curve, data_.at(t).curve, def_.max_axial_strain, def_.ratio);
        err.stress_ratio += one.stress_ratio * one.stress_ratio / static_cast<double>(seeds.size());
        err.eps_v += one.eps_v * one.eps_v / static_cast<double>(seeds.size());
        err.points = one.points;
      }
      err.stress_ratio = std::sqrt(err.stress_ratio);
      err.eps_v = std::sqrt(err.eps_v);
      const double c = err.combined(def_.weight_ratio, def_.weight_eps_v);
      if (!std::isfinite(c)) failed = true;
      sum += c * c;
    }
    e.overall = failed ? INFINITY : std::sqrt(sum / static_cast<double>(tests.size()));
    return e;
  }

  // Fits `params` (applied after `fixed`) to the train tests; prints a line per evaluation.
  Evaluation fit(const std::string& label, const Settings& fixed, const std::vector<FitParameter>& params,
                 FitOptions opt, FitResult* result) {
    int n = 0;
    auto settings_of = [&](const std::vector<double>& x) {
      Settings s = fixed;
      for (size_t k = 0; k < params.size(); ++k) s.emplace_back(params[k].name, x[k]);
      return s;
    };
    auto error = [&](const std::vector<double>& x) {
      const Evaluation e = evaluate(settings_of(x), def_.train, def_.fit_seeds);
      std::string xs;
      for (size_t k = 0; k < x.size(); ++k) xs += (k ? ", " : "") + params[k].name + " " + fmt(x[k]);
      std::fprintf(stderr, "granlab calibrate: %s %d/%d: %s -> train error %.4f\n", label.c_str(), ++n,
                   opt.max_evaluations, xs.c_str(), e.overall);
      return e.overall;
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

std::vector<double> features_of(const std::optional<RunOutcome>& r, double max_strain) {
  if (!r) return std::vector<double>(kFeatureCount, NAN);
  try {
    return feature_vector(curve_features(r->curve, max_strain));
  } catch (const std::invalid_argument&) {
    return std::vector<double>(kFeatureCount, NAN);
  }
}

// The mean features of the first `n` runs (the fit seeds), over those that completed.
std::vector<double> mean_features(const std::vector<std::optional<RunOutcome>>& runs, size_t n, double max_strain) {
  std::vector<double> m(kFeatureCount, 0.0);
  std::vector<int> count(kFeatureCount, 0);
  for (size_t k = 0; k < std::min(n, runs.size()); ++k) {
    const std::vector<double> f = features_of(runs[k], max_strain);
    for (int j = 0; j < kFeatureCount; ++j)
      if (std::isfinite(f[j])) m[j] += f[j], ++count[j];
  }
  for (int j = 0; j < kFeatureCount; ++j) m[j] = count[j] ? m[j] / count[j] : NAN;
  return m;
}

Json errors_json(const Evaluation& e, double wr, double wv) {
  Json j = Json::object();
  for (const auto& [t, err] : e.error)
    j[t] = {{"stress_ratio_rms", err.stress_ratio}, {"eps_v_rms", err.eps_v}, {"combined", err.combined(wr, wv)}, {"points", err.points}};
  return {{"per_test", j}, {"overall", std::isfinite(e.overall) ? Json(e.overall) : Json(nullptr)}};
}

// The mean stress-ratio RMS error over the tests of an evaluation.
double ratio_rms(const Evaluation& e) {
  double s = 0;
  for (const auto& [t, err] : e.error) s += err.stress_ratio * err.stress_ratio;
  return e.error.empty() ? NAN : std::sqrt(s / static_cast<double>(e.error.size()));
}

Json settings_json(const Settings& s) {
  Json j = Json::object();
  for (const auto& [p, v] : s) j[p] = v;
  return j;
}

// Least-squares slope of y on x (NaN with fewer than two distinct x).
double slope(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(y[i])) continue;
    sx += x[i], sy += y[i], sxx += x[i] * x[i], sxy += x[i] * y[i], ++n;
  }
  const double den = n * sxx - sx * sx;
  return n >= 2 && den > 1e-12 * (n * sxx + 1e-300) ? (n * sxy - sx * sy) / den : NAN;
}

// A feature's noise floor: the resolution of a measured curve (digitised laboratory
// curves are good to 1-3 % of full scale, ../shared/data/README.md), below which a
// difference means nothing, whatever a few seeds' spread happens to be.
double noise_floor(int feature, double typical) {
  switch (feature) {
    case 0: return 0.05 * std::abs(typical);  // E50 / sigma3: 5 %
    case 2: return 1e-3;                      // strain at the peak: 0.1 %
    case 5: return 1e-3;                      // eps_v at the end: 0.1 %
    default: return 0.5;                      // angles: 0.5 deg
  }
}

}  // namespace

int run_calibration(const std::string& file, const std::string& dir_name, const CalibrateOptions& opt) {
  const CalibrationDef def = read_calibration(file);
  const auto data = read_measured(def.curve_files, def.programme_file, def.eps_v_sign);
  const fs::path dir = output_path(dir_name);
  open_collection_folder(dir, "calibration");
  const FolderLock lock(dir);
  Laboratory lab(def, data, dir, opt);
  Loop loop(def, data, lab);
  const double wr = def.weight_ratio, wv = def.weight_eps_v;
  Json out;
  out["calibration_file"] = fs::absolute(file).lexically_normal().string();
  out["version"] = GRANLAB_VERSION;

  // 1. the declared model, fitted
  std::vector<FitParameter> declared;
  for (const PointerParameter& p : def.declared) declared.push_back({p.pointer, p.lo, p.hi, p.start});
  FitResult fr;
  const Evaluation before = loop.fit("declared fit", {}, declared, def.fit, &fr);
  const Settings fitted = before.settings;

  // 2. the residual in features, against the noise of the fitted model over seeds
  std::vector<long> seeds = def.fit_seeds;
  seeds.insert(seeds.end(), def.noise_seeds.begin(), def.noise_seeds.end());
  std::fprintf(stderr, "granlab calibrate: the fitted model on %zu packing seeds (the noise)\n", seeds.size());
  const Evaluation noisy = loop.evaluate(fitted, def.train, seeds);
  const size_t nt = def.train.size();
  const int nf = kFeatureCount;
  // a test's features are read up to the same strain on both sides: the compared range,
  // or the measured curve's last strain when it ends before
  auto compared_strain = [&](const std::string& t) { return std::min(def.max_axial_strain, data.at(t).curve.eps_a.back()); };
  std::vector<std::vector<double>> meas(nt), model(nt);
  std::vector<double> var(nf, 0.0), typical(nf, 0.0);
  std::vector<int> var_n(nf, 0);
  for (size_t i = 0; i < nt; ++i) {
    const std::string& t = def.train[i];
    meas[i] = feature_vector(curve_features(data.at(t).curve, compared_strain(t)));
    std::vector<std::vector<double>> per_seed;
    for (const auto& r : noisy.runs.at(t)) per_seed.push_back(features_of(r, compared_strain(t)));
    model[i].assign(nf, 0.0);
    for (int f = 0; f < nf; ++f) {
      double s = 0, s2 = 0;
      int n = 0;
      for (const auto& v : per_seed)
        if (std::isfinite(v[f])) s += v[f], s2 += v[f] * v[f], ++n;
      model[i][f] = n ? s / n : NAN;
      if (n >= 2) var[f] += (s2 - s * s / n) / (n - 1), ++var_n[f];
      if (n) typical[f] += std::abs(s / n) / static_cast<double>(nt);
    }
  }
  std::vector<double> sigma(nf);  // the seed-to-seed standard deviation of each feature
  for (int f = 0; f < nf; ++f)
    sigma[f] = std::max(var_n[f] ? std::sqrt(var[f] / var_n[f]) : 0.0, noise_floor(f, typical[f]));
  // measured minus the model's mean over S seeds: the noise of one realisation (the
  // specimen tested) plus that of the mean
  const double spread = std::sqrt(1 + 1.0 / static_cast<double>(seeds.size()));
  Eigen::VectorXd r(static_cast<Eigen::Index>(nt * nf));
  Json features = Json::object();
  for (size_t i = 0; i < nt; ++i) {
    Json jt = Json::object();
    for (int f = 0; f < nf; ++f) {
      const double d = meas[i][f] - model[i][f];
      r[static_cast<Eigen::Index>(i * nf + f)] = std::isfinite(d) ? d / (sigma[f] * spread) : 0.0;
      jt[feature_names()[f]] = {{"measured", meas[i][f]}, {"model", model[i][f]}, {"residual", d},
                                {"in_noise_units", r[static_cast<Eigen::Index>(i * nf + f)]}};
    }
    features[def.train[i]] = jt;
  }
  Json noise = Json::object();
  for (int f = 0; f < nf; ++f) noise[feature_names()[f]] = sigma[f];
  // trends of the residual over the tests: per ln(sigma3) and per e0
  std::vector<double> lns3, e0s;
  for (const std::string& t : def.train) lns3.push_back(std::log(data.at(t).sigma3_0)), e0s.push_back(data.at(t).e0);
  Json trends = Json::object();
  for (int f = 0; f < nf; ++f) {
    std::vector<double> res(nt);
    for (size_t i = 0; i < nt; ++i) res[i] = meas[i][f] - model[i][f];
    const double a = slope(lns3, res), b = slope(e0s, res);
    trends[feature_names()[f]] = {{"per_ln_sigma3", std::isfinite(a) ? Json(a) : Json(nullptr)},
                                  {"per_e0", std::isfinite(b) ? Json(b) : Json(nullptr)}};
  }

  // 3. trace: sensitivities on the fit seeds (their mean features), in the residual's units
  auto features_at = [&](const Evaluation& a) {
    std::vector<std::vector<double>> v;
    for (const std::string& t : def.train) v.push_back(mean_features(a.runs.at(t), def.fit_seeds.size(), compared_strain(t)));
    return v;
  };
  const std::vector<std::vector<double>> base_f = features_at(noisy);
  auto column = [&](const Evaluation& a, const std::vector<std::vector<double>>& from) {
    const std::vector<std::vector<double>> fa = features_at(a);
    Eigen::VectorXd c(r.size());
    for (size_t i = 0; i < nt; ++i)
      for (int f = 0; f < nf; ++f) {
        const double d = fa[i][f] - from[i][f];
        c[static_cast<Eigen::Index>(i * nf + f)] = std::isfinite(d) ? d / (sigma[f] * spread) : 0.0;
      }
    return c;
  };
  std::fprintf(stderr, "granlab calibrate: sensitivities of the declared parameters and of %zu candidate effect(s)\n",
               def.effects.size());
  Eigen::MatrixXd dcols(r.size(), static_cast<Eigen::Index>(declared.size()));
  std::vector<double> dsteps(declared.size());
  for (size_t k = 0; k < declared.size(); ++k) {
    Settings s = fitted;
    const double x = s[k].second.get<double>(), range = declared[k].hi - declared[k].lo;
    dsteps[k] = x + 0.1 * range <= declared[k].hi ? 0.1 * range : -0.1 * range;
    s[k].second = x + dsteps[k];
    dcols.col(static_cast<Eigen::Index>(k)) = column(loop.evaluate(s, def.train, def.fit_seeds), base_f);
  }
  std::vector<TraceCandidate> candidates;
  Json probes = Json::object();
  for (const EffectDef& e : def.effects) {
    Settings on;
    for (auto it = e.set.begin(); it != e.set.end(); ++it) on.emplace_back(it.key(), it.value());
    on.insert(on.end(), fitted.begin(), fitted.end());
    for (const PointerParameter& p : e.parameters) on.emplace_back(p.pointer, p.start);
    const Evaluation switched = loop.evaluate(on, def.train, def.fit_seeds);
    TraceCandidate c;
    c.name = e.name;
    std::vector<Eigen::VectorXd> cols;
    Json jp = Json::array();
    if (!e.set.empty()) {
      cols.push_back(column(switched, base_f));
      jp.push_back({{"what", "switched on"}, {"settings", settings_json(on)}});
    }
    const auto switched_f = features_at(switched);
    for (size_t k = 0; k < e.parameters.size(); ++k) {
      Settings s = on;
      s[s.size() - e.parameters.size() + k].second = e.parameters[k].probe;
      cols.push_back(column(loop.evaluate(s, def.train, def.fit_seeds), switched_f));
      jp.push_back({{"what", e.parameters[k].pointer + " from " + Loop::fmt(e.parameters[k].start) + " to " +
                                 Loop::fmt(e.parameters[k].probe)},
                    {"settings", settings_json(s)}});
    }
    c.columns.resize(r.size(), static_cast<Eigen::Index>(cols.size()));
    for (size_t k = 0; k < cols.size(); ++k) c.columns.col(static_cast<Eigen::Index>(k)) = cols[k];
    probes[e.name] = jp;
    candidates.push_back(std::move(c));
  }
  // a refit keeps each declared parameter inside its bounds: weight w moves it by w step
  WeightBounds wb;
  for (size_t k = 0; k < declared.size(); ++k) {
    const double x = fitted[k].second.get<double>();
    const double a = (declared[k].lo - x) / dsteps[k], b = (declared[k].hi - x) / dsteps[k];
    wb.emplace_back(std::min(a, b), std::max(a, b));
  }
  const TraceResult tr = trace_residual(r, dcols, wb, candidates);
  Json ranking = Json::array();
  for (const TraceScore& s : tr.ranking)
    ranking.push_back({{"effect", s.name}, {"explained", s.explained}, {"uncertainty", s.uncertainty},
                       {"chi2_reduction", s.reduction}, {"significant", s.significant}});
  // candidates the data cannot tell from the top one: explained within twice the
  // combined uncertainty of the difference
  Json alike = Json::array();
  for (size_t k = 1; k < tr.ranking.size(); ++k) {
    const TraceScore &a = tr.ranking.front(), &b = tr.ranking[k];
    if (a.explained - b.explained <= 2 * std::hypot(a.uncertainty, b.uncertainty)) alike.push_back(b.name);
  }
  Json remaining = Json::array();
  for (Eigen::Index i = 0; i < r.size(); ++i)
    if (std::abs(r[i]) > 3) remaining.push_back(def.train[static_cast<size_t>(i) / nf] + ": " + feature_names()[i % nf]);

  // uncertainty of the declared fit: (J^T J)^-1 in noise units, per unit parameter
  Json declared_json = Json::object();
  {
    const Eigen::MatrixXd jtj = dcols.transpose() * dcols;
    const Eigen::MatrixXd cov = jtj.completeOrthogonalDecomposition().pseudoInverse();
    for (size_t k = 0; k < declared.size(); ++k)
      declared_json[declared[k].name] = {
          {"value", fr.x[k]},
          {"uncertainty", std::sqrt(std::max(0.0, cov(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)))) * std::abs(dsteps[k])}};
  }

  // 4. the traced effect added and the model refitted
  const EffectDef* chosen = nullptr;
  for (const EffectDef& e : def.effects)
    if (e.name == tr.verdict) chosen = &e;
  Evaluation after = before;
  Json after_json = nullptr;
  if (chosen) {
    Settings fixed;
    for (auto it = chosen->set.begin(); it != chosen->set.end(); ++it) fixed.emplace_back(it.key(), it.value());
    // the declared parameters start again from the config's start: their fitted values
    // compensated for the missing effect, and would hold the refit there
    std::vector<FitParameter> params = declared;
    const TraceScore* score = nullptr;
    for (const TraceScore& s : tr.ranking)
      if (s.name == chosen->name) score = &s;
    const Eigen::Index offset = chosen->set.empty() ? 0 : 1;
    for (size_t k = 0; k < chosen->parameters.size(); ++k) {
      const PointerParameter& p = chosen->parameters[k];
      // where the projection points: start + weight (probe - start), inside the bounds
      const double w = score->coefficients[offset + static_cast<Eigen::Index>(k)];
      params.push_back({p.pointer, p.lo, p.hi, std::clamp(p.start + w * (p.probe - p.start), p.lo, p.hi)});
    }
    FitOptions o = def.fit;
    o.max_evaluations = def.effect_max_evaluations;
    FitResult fa;
    after = loop.fit("fit with " + chosen->name, fixed, params, o, &fa);
    Json values = Json::object();
    for (size_t k = 0; k < params.size(); ++k) values[params[k].name] = fa.x[k];
    after_json = {{"effect", chosen->name}, {"parameters", values}, {"evaluations", fa.evaluations}, {"stop", fa.stop},
                  {"settings", settings_json(after.settings)}};
  }

  // 5. errors before and after, train and validate
  std::fprintf(stderr, "granlab calibrate: the validate tests\n");
  const Evaluation vb = def.validate.empty() ? Evaluation{} : loop.evaluate(before.settings, def.validate, def.fit_seeds);
  const Evaluation va = !chosen || def.validate.empty() ? vb : loop.evaluate(after.settings, def.validate, def.fit_seeds);

  out["declared"] = {{"parameters", declared_json}, {"evaluations", fr.evaluations}, {"stop", fr.stop},
                     {"settings", settings_json(fitted)}};
  out["errors"] = {{"before", {{"train", errors_json(before, wr, wv)}, {"validate", errors_json(vb, wr, wv)}}},
                   {"after", {{"train", errors_json(after, wr, wv)}, {"validate", errors_json(va, wr, wv)}}}};
  out["stress_ratio_rms"] = {{"train", {{"before", ratio_rms(before)}, {"after", ratio_rms(after)}}},
                             {"validate", {{"before", ratio_rms(vb)}, {"after", ratio_rms(va)}}}};
  out["noise"] = {{"seeds", seeds}, {"feature_sigma", noise}, {"residual_scale", spread}};
  out["features"] = features;
  out["trends"] = trends;
  out["trace"] = {{"chi2_mean", tr.chi2_mean}, {"max_abs", tr.max_abs}, {"beyond_noise", tr.beyond_noise},
                  {"declared_explained", tr.declared_explained}, {"ranking", ranking}, {"verdict", tr.verdict},
                  {"remaining", remaining}, {"alike_to_the_top", alike}, {"probes", probes}};
  out["after"] = after_json;

  // the mapping of every test onto the model, from the runs themselves
  Json mapping = Json::object();
  auto map_runs = [&](const Evaluation& e, const char* role) {
    for (const auto& [t, runs] : e.runs) {
      const auto& r0 = runs.front();
      mapping[t] = {{"role", role}, {"sigma3_Pa", data.at(t).sigma3_0}, {"e0_measured", data.at(t).e0},
                    {"initial_state_value", def.initial_state.pointer.empty() ? Json(nullptr) : Json(lab.initial_state_value(data.at(t)))},
                    {"e0_model", r0 ? r0->summary.value("e0", NAN) : NAN},
                    {"kappa", r0 ? r0->summary.value("kappa", NAN) : NAN},
                    {"inertial_number", r0 ? r0->summary.value("inertial_number", NAN) : NAN},
                    {"run_before", r0 ? Json(r0->name) : Json(nullptr)}};
    }
  };
  map_runs(before, "train");
  map_runs(vb, "validate");
  out["mapping"] = mapping;
  out["mapping_note"] = "the laboratory's grains are far smaller than the model's: the model keeps the dimensionless "
                        "groups (kappa = Kn / (p d50), the inertial number I, and e0 or Dr), not the sizes";
  out["runs"] = lab.used();

  CalibrationCurves curves;
  for (const auto& [t, m] : data) {
    const bool train = std::find(def.train.begin(), def.train.end(), t) != def.train.end();
    const Evaluation& b = train ? before : vb;
    const Evaluation& a = train ? after : va;
    if (!b.runs.count(t)) continue;
    curves[t] = {m.curve, b.runs.at(t).front() ? b.runs.at(t).front()->curve : TriaxialCurve{},
                 a.runs.at(t).front() ? a.runs.at(t).front()->curve : TriaxialCurve{}, train};
  }
  write_calibration_report(dir, out, curves, def.ratio, def.max_axial_strain, opt.plots);
  const fs::path tmp = dir / "calibration.json.tmp";
  std::ofstream(tmp) << out.dump(2) << '\n';
  fs::rename(tmp, dir / "calibration.json");
  std::fprintf(stderr, "granlab calibrate: verdict %s; stress-ratio RMS train %.4f -> %.4f, validate %.4f -> %.4f -> %s\n",
               tr.verdict.c_str(), ratio_rms(before), ratio_rms(after), ratio_rms(vb), ratio_rms(va),
               (dir / "calibration.json").c_str());
  return 0;
}

}  // namespace granlab
