// app/calibrate_tool.cpp -- see calibrate_tool.hpp.
#include "calibrate_tool.hpp"

#include "../calibrate/trace.hpp"
#include "config/calibrate_config.hpp"
#include "calibrate_lab.hpp"
#include "calibrate_report.hpp"
#include "campaign.hpp"
#include "output_folder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <tuple>

namespace granlab {

namespace {

using namespace calibration;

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
double noise_floor(int feature) {
  switch (feature) {
    case 0: return 0.02;                      // log10 of E50 / sigma3: 5 %
    case 2: return 1e-3;                      // strain at the peak: 0.1 %
    case 5: return 1e-3;                      // eps_v at the end: 0.1 %
    case 6: return 0.05;                      // eps_v / eps_a at E50: a Poisson's ratio of 0.025
    default: return 0.5;                      // angles: 0.5 deg
  }
}

// The model a round of the trace starts from: the declared one fitted (round 1), or the
// one with the effects named so far switched on and every parameter refitted.
struct FittedModel {
  Settings fixed;                    // the named effects' "set", in the order they were named
  std::vector<FitParameter> params;  // the declared parameters, then the named effects'
  std::vector<double> x;             // their fitted values
  Evaluation train;                  // on the train tests and fit seeds: fixed, then params at x
  std::vector<const EffectDef*> named;
  std::vector<Evaluation> visited;   // every evaluation of the fit that gave x
};

// The rise of chi2 over the fitted point's, among a fit's evaluations, within which a
// point's features are not told from it: two noise units on one parameter (the profile's
// 95 % bound for one parameter; for several, a cut through their region), or more where
// the evaluations' own scatter is larger (Tracer::range_within_noise).
constexpr double kRangeDeltaChi2 = 4;

// One round: a fitted model's residual, traced, and the traced effect added and refitted.
struct Round {
  Json json;                         // features, noise, trends, parameters, trace
  std::string verdict;               // an effect's name, "none" or "unexplained"
  std::optional<FittedModel> after;  // the model with the named effect, refitted
  Json after_json = nullptr;         // that refit: effect, parameters, evaluations, stop, settings
};

std::string joined(const std::vector<const EffectDef*>& effects, const char* sep) {
  std::string s;
  for (const EffectDef* e : effects) s += (s.empty() ? "" : sep) + e->name;
  return s;
}

// A line per fitted parameter: its value and the range of its evaluations within the noise
// (Tracer::range_within_noise).
void log_ranges(const Json& ranges, const std::vector<double>& x, const std::vector<FitParameter>& params) {
  for (size_t k = 0; k < params.size(); ++k) {
    if (!ranges.contains(params[k].name)) continue;
    const Json& g = ranges[params[k].name];
    auto side = [&](const char* key) {
      char b[48];
      if (g[key].is_number()) std::snprintf(b, sizeof b, "%.4g", g[key].get<double>());
      return g[key].is_number() ? std::string(b) : std::string("none");
    };
    std::fprintf(stderr,
                 "granlab calibrate: %s %.4g; the features within the noise from %.4g to %.4g (%d of %d evaluations; "
                 "told apart below: %s, above: %s)\n",
                 params[k].name.c_str(), x[k], g["low"].get<double>(), g["high"].get<double>(), g["evaluations"].get<int>(),
                 g["of"].get<int>(), side("told_apart_below").c_str(), side("told_apart_above").c_str());
  }
}

// Traces a fitted model's residual to the candidates (steps 2-4 of calibrate_tool.hpp).
class Tracer {
 public:
  Tracer(const CalibrationDef& def, const std::map<std::string, MeasuredTest>& data, Laboratory& lab, Loop& loop,
         std::vector<FitParameter> declared)
      : def_(def), data_(data), lab_(lab), loop_(loop), declared_(std::move(declared)) {
    seeds_ = def.fit_seeds;
    seeds_.insert(seeds_.end(), def.noise_seeds.begin(), def.noise_seeds.end());
  }

  Round trace(const FittedModel& m, const std::vector<const EffectDef*>& effects);

 private:
  // a test's features are read up to the same strain on both sides: the compared range,
  // or the measured curve's last strain when it ends before
  double compared_strain(const std::string& t) const {
    return std::min(def_.max_axial_strain, data_.at(t).curve.eps_a.back());
  }
  // the mean features of the fit seeds' runs, per train test
  std::vector<std::vector<double>> features_at(const Evaluation& a) const {
    std::vector<std::vector<double>> v;
    for (const std::string& t : def_.train)
      v.push_back(mean_features(a.runs.at(t), def_.fit_seeds.size(), data_.at(t).curve, compared_strain(t)));
    return v;
  }

  // The residual of a model run on the fit and noise seeds (evaluation `e`, each feature's
  // seed-to-seed deviation over them `sigma`): each train test's traced features
  // (CalibrationDef::features), test by test, the measured minus the model's mean over
  // the seeds, in units of sigma times spread(). `features`, when given, receives every
  // feature of every train test, traced or not: measured, model, residual, in noise units.
  Eigen::VectorXd residual(const Evaluation& e, const std::vector<double>& sigma, Json* features) const {
    const std::vector<int>& traced_f = def_.features;
    const size_t nk = traced_f.size();
    Eigen::VectorXd r(rows());
    for (size_t i = 0; i < def_.train.size(); ++i) {
      const std::string& t = def_.train[i];
      const std::vector<double> meas = feature_vector(curve_features(data_.at(t).curve, compared_strain(t)));
      const std::vector<double> model = mean_features(e.runs.at(t), seeds_.size(), data_.at(t).curve, compared_strain(t));
      Json jt = Json::object();
      for (int f = 0; f < kFeatureCount; ++f) {
        const double d = meas[f] - model[f];
        const double in_noise = std::isfinite(d) ? d / (sigma[f] * spread()) : 0.0;
        const auto k = std::find(traced_f.begin(), traced_f.end(), f);
        if (k != traced_f.end()) r[static_cast<Eigen::Index>(i * nk + static_cast<size_t>(k - traced_f.begin()))] = in_noise;
        jt[feature_names()[f]] = {{"measured", meas[f]}, {"model", model[f]}, {"residual", d},
                                  {"in_noise_units", in_noise}, {"traced", k != traced_f.end()}};
      }
      if (features) (*features)[t] = jt;
    }
    return r;
  }
  // The entries of a residual beyond 3 noise units, as "test: feature".
  Json beyond_three(const Eigen::VectorXd& r) const {
    const size_t nk = def_.features.size();
    Json out = Json::array();
    for (Eigen::Index i = 0; i < r.size(); ++i)
      if (std::abs(r[i]) > 3)
        out.push_back(def_.train[static_cast<size_t>(i) / nk] + ": " + feature_names()[def_.features[static_cast<size_t>(i) % nk]]);
    return out;
  }
  // The seed-to-seed standard deviation of each feature over an evaluation's seeds (the
  // fit and noise seeds), pooled over the train tests, at least the feature's floor.
  std::vector<double> feature_sigma(const Evaluation& e) const {
    const int nf = kFeatureCount;
    std::vector<double> var(nf, 0.0);
    std::vector<int> var_n(nf, 0);
    for (const std::string& t : def_.train) {
      std::vector<std::vector<double>> per_seed;
      for (const auto& r : e.runs.at(t)) per_seed.push_back(features_of(r, data_.at(t).curve, compared_strain(t)));
      for (int f = 0; f < nf; ++f) {
        double s = 0, s2 = 0;
        int n = 0;
        for (const auto& v : per_seed)
          if (std::isfinite(v[f])) s += v[f], s2 += v[f] * v[f], ++n;
        // (at least 0: seeds that agree to the last bit, a peak at the same measured strain,
        // would round it below)
        if (n >= 2) var[f] += std::max(0.0, (s2 - s * s / n) / (n - 1)), ++var_n[f];
      }
    }
    std::vector<double> sigma(nf);
    for (int f = 0; f < nf; ++f) sigma[f] = std::max(var_n[f] ? std::sqrt(var[f] / var_n[f]) : 0.0, noise_floor(f));
    return sigma;
  }
  // measured minus the model's mean over S seeds: the noise of one realisation (the
  // specimen tested) plus that of the mean, in units of sigma
  double spread() const { return std::sqrt(1 + 1.0 / static_cast<double>(seeds_.size())); }
  // The residual's rows: each train test's traced features (CalibrationDef::features),
  // test by test.
  Eigen::Index rows() const { return static_cast<Eigen::Index>(def_.train.size() * def_.features.size()); }
  // The change of the fit seeds' mean features from `from` to evaluation `a`, in the
  // residual's units (0 where a feature is missing).
  Eigen::VectorXd column(const Evaluation& a, const std::vector<std::vector<double>>& from, const std::vector<double>& sigma) const {
    const std::vector<std::vector<double>> fa = features_at(a);
    const size_t nt = def_.train.size(), nk = def_.features.size();
    Eigen::VectorXd c(rows());
    for (size_t i = 0; i < nt; ++i)
      for (size_t k = 0; k < nk; ++k) {
        const int f = def_.features[k];
        const double d = fa[i][f] - from[i][f];
        c[static_cast<Eigen::Index>(i * nk + k)] = std::isfinite(d) ? d / (sigma[f] * spread()) : 0.0;
      }
    return c;
  }
  static double unit(const FitParameter& p, double x) { return p.log ? std::log(x) : x; }
  // The sensitivities of the features to `params` (at `fitted`, from index `first` on): each
  // parameter stepped by a tenth of its bounds, upwards unless that leaves them: by 0.1
  // (hi - lo), or on a log scale by the factor (hi / lo)^0.1 (a stiffness), and run on the
  // fit seeds; `base` the fit seeds' mean features at `fitted`. dsteps receives the step in
  // the parameter's units, or in ln x on a log scale.
  Eigen::MatrixXd parameter_columns(const Settings& fitted, size_t first, const std::vector<FitParameter>& params,
                                    const std::vector<std::vector<double>>& base, const std::vector<double>& sigma,
                                    std::vector<double>* dsteps) {
    Eigen::MatrixXd dcols(rows(), static_cast<Eigen::Index>(params.size()));
    dsteps->assign(params.size(), 0.0);
    for (size_t k = 0; k < params.size(); ++k) {
      Settings s = fitted;
      const double x = s[first + k].second.get<double>(), u = unit(params[k], x);
      const double range = unit(params[k], params[k].hi) - unit(params[k], params[k].lo);
      (*dsteps)[k] = u + 0.1 * range <= unit(params[k], params[k].hi) ? 0.1 * range : -0.1 * range;
      s[first + k].second = params[k].log ? x * std::exp((*dsteps)[k]) : x + (*dsteps)[k];
      dcols.col(static_cast<Eigen::Index>(k)) = column(loop_.evaluate(s, def_.train, def_.fit_seeds), base, sigma);
    }
    return dcols;
  }
  // chi2 of an evaluation's traced features: the fit seeds' mean against the measured, in
  // units of `sigma` times the spread of a mean over the fit seeds; inf where a run failed
  // or a feature is missing.
  double feature_chi2(const Evaluation& v, const std::vector<double>& sigma) const {
    if (!std::isfinite(v.overall)) return INFINITY;
    const double spread_fit = std::sqrt(1 + 1.0 / static_cast<double>(def_.fit_seeds.size()));
    const std::vector<std::vector<double>> model = features_at(v);
    double c = 0;
    for (size_t i = 0; i < def_.train.size(); ++i) {
      const std::string& t = def_.train[i];
      const std::vector<double> meas = feature_vector(curve_features(data_.at(t).curve, compared_strain(t)));
      for (int f : def_.features) {
        const double d = (meas[f] - model[i][f]) / (sigma[f] * spread_fit);
        if (!std::isfinite(d)) return INFINITY;
        c += d * d;
      }
    }
    return c;
  }
  // The values of each fitted parameter (from index `first` of the settings) among the
  // fit's evaluations whose features are no further from the measured ones than the
  // fitted point's (`fitted`, on the fit seeds) plus two noise units: chi2
  // (feature_chi2) within kRangeDeltaChi2 of the fitted point's. The uncertainty is the
  // slope at the fitted point; where the features flatten away from it (a friction past
  // which the peak no longer rises) the data allow far more, and this range says how far,
  // from the runs already made. A side is "bounded" when an evaluation beyond it was told
  // apart; else the range may reach further than the fit looked.
  //
  // An evaluation's chi2 scatters by itself: a small specimen's curve moves with any change
  // of a parameter as it does from one packing to the next. That scatter is read at the
  // fitted point from `over_seeds` (its runs on the fit and noise seeds): the chi2 of the
  // mean over each run of as many consecutive seeds as the fit has, cyclically; the bar is
  // raised to twice its standard deviation where that exceeds kRangeDeltaChi2.
  Json range_within_noise(const Evaluation& fitted, const Evaluation& over_seeds, const std::vector<Evaluation>& visited,
                          size_t first, const std::vector<FitParameter>& params, const std::vector<double>& sigma) const {
    Json out = Json::object();
    const size_t nfit = def_.fit_seeds.size(), nall = seeds_.size();
    double s = 0, s2 = 0;
    int n = 0;
    for (size_t start = 0; nall > nfit && start < nall; ++start) {
      Evaluation sub;
      sub.overall = over_seeds.overall;
      for (const auto& [t, runs] : over_seeds.runs)
        for (size_t j = 0; j < nfit && runs.size() == nall; ++j) sub.runs[t].push_back(runs[(start + j) % nall]);
      if (sub.runs.size() != def_.train.size()) break;
      const double c = feature_chi2(sub, sigma);
      if (std::isfinite(c)) s += c, s2 += c * c, ++n;
    }
    const double scatter = n >= 2 ? std::sqrt(std::max(0.0, (s2 - s * s / n) / (n - 1))) : NAN;
    const double delta = std::isfinite(scatter) ? std::max(kRangeDeltaChi2, 2 * scatter) : kRangeDeltaChi2;
    const double bar = feature_chi2(fitted, sigma) + delta;
    if (!std::isfinite(bar)) return out;
    std::vector<double> chi2;
    for (const Evaluation& v : visited) chi2.push_back(feature_chi2(v, sigma));
    for (size_t k = 0; k < params.size(); ++k) {
      const double x0 = fitted.settings[first + k].second.get<double>();
      double lo = x0, hi = x0;
      int within = 0, finite = 0;
      for (size_t j = 0; j < visited.size(); ++j) {
        if (!std::isfinite(chi2[j])) continue;
        const double x = visited[j].settings[first + k].second.get<double>();
        ++finite;
        if (chi2[j] <= bar) lo = std::min(lo, x), hi = std::max(hi, x), ++within;
      }
      // the nearest evaluations beyond the range, told apart: the range's true ends lie
      // between them and it
      double below = -INFINITY, above = INFINITY;
      for (size_t j = 0; j < visited.size(); ++j) {
        if (!std::isfinite(chi2[j])) continue;
        const double x = visited[j].settings[first + k].second.get<double>();
        if (x < lo) below = std::max(below, x);
        if (x > hi) above = std::min(above, x);
      }
      out[params[k].name] = {{"low", lo}, {"high", hi}, {"low_bounded", std::isfinite(below)}, {"high_bounded", std::isfinite(above)},
                             {"told_apart_below", std::isfinite(below) ? Json(below) : Json(nullptr)},
                             {"told_apart_above", std::isfinite(above) ? Json(above) : Json(nullptr)},
                             {"evaluations", within}, {"of", finite}, {"delta_chi2", delta},
                             {"chi2_scatter", std::isfinite(scatter) ? Json(scatter) : Json(nullptr)}};
    }
    return out;
  }
  // The uncertainty of fitted parameters at `x`: (J^T J)^-1 in noise units, per unit step
  // (column_sigma).
  static Json parameter_uncertainty(const Eigen::MatrixXd& dcols, const std::vector<FitParameter>& params,
                                    const std::vector<double>& x, const std::vector<double>& dsteps) {
    Json out = Json::object();
    const std::vector<double> per_step = column_sigma(dcols);
    for (size_t k = 0; k < params.size(); ++k) {
      // one standard deviation, in the parameter's units (on a log scale, to first order:
      // x times that of ln x); null where the data do not resolve the parameter
      const double sigma = per_step[k] * std::abs(dsteps[k]);
      const double u = params[k].log ? x[k] * sigma : sigma;
      out[params[k].name] = {{"value", x[k]}, {"uncertainty", std::isfinite(u) ? Json(u) : Json(nullptr)}};
    }
    return out;
  }

  const CalibrationDef& def_;
  const std::map<std::string, MeasuredTest>& data_;
  Laboratory& lab_;
  Loop& loop_;
  std::vector<FitParameter> declared_;
  std::vector<long> seeds_;  // the fit seeds, then the noise seeds
};

Round Tracer::trace(const FittedModel& m, const std::vector<const EffectDef*>& effects) {
  const Settings& fitted = m.train.settings;
  const size_t first = m.fixed.size();  // where the fitted parameters start in `fitted`
  Round out;

  // 2. the residual in features, against the noise of the fitted model over seeds
  std::fprintf(stderr, "granlab calibrate: the fitted model on %zu packing seeds (the noise)\n", seeds_.size());
  const Evaluation noisy = loop_.evaluate(fitted, def_.train, seeds_);
  const std::vector<double> sigma = feature_sigma(noisy);  // the seed-to-seed standard deviation of each feature
  const double spread = this->spread();
  const std::vector<int>& traced_f = def_.features;
  const size_t nt = def_.train.size();
  const int nf = kFeatureCount;
  Json features = Json::object();
  const Eigen::VectorXd r = residual(noisy, sigma, &features);
  Json noise = Json::object();
  for (int f = 0; f < nf; ++f) noise[feature_names()[f]] = sigma[f];
  // trends of the residual over the tests: per ln(sigma3) and per e0
  std::vector<double> lns3, e0s;
  for (const std::string& t : def_.train) lns3.push_back(std::log(data_.at(t).sigma3_0)), e0s.push_back(data_.at(t).e0);
  Json trends = Json::object();
  for (int f = 0; f < nf; ++f) {
    std::vector<double> res(nt);
    for (size_t i = 0; i < nt; ++i) res[i] = features[def_.train[i]][feature_names()[f]]["residual"].get<double>();
    const double a = slope(lns3, res), b = slope(e0s, res);
    trends[feature_names()[f]] = {{"per_ln_sigma3", std::isfinite(a) ? Json(a) : Json(nullptr)},
                                  {"per_e0", std::isfinite(b) ? Json(b) : Json(nullptr)}};
  }

  // 3. trace: sensitivities on the fit seeds (their mean features), in the residual's units
  const std::vector<std::vector<double>> base_f = features_at(noisy);
  auto column = [&](const Evaluation& a, const std::vector<std::vector<double>>& from) { return this->column(a, from, sigma); };
  // a candidate's model: the named effects, its own switch, the fitted parameters, then its
  // own parameters at their start (less the declared parameters it replaces)
  auto switched_on = [&](const EffectDef& e) {
    Settings on = m.fixed;
    for (auto it = e.set.begin(); it != e.set.end(); ++it) on.emplace_back(it.key(), it.value());
    for (size_t k = first; k < fitted.size(); ++k)
      if (!e.replaces_parameter(fitted[k].first)) on.push_back(fitted[k]);
    for (const PointerParameter& p : e.parameters) on.emplace_back(p.pointer, p.start);
    return on;
  };
  std::vector<const EffectDef*> traced;  // the candidates probed
  Json left_out = Json::array();
  // each candidate was checked alone against the declared model; with effects named
  // before it, the combination may not be a valid run (a "set" that replaces what an
  // earlier effect changed): why not, or empty
  auto invalid_with_named = [&](const EffectDef& e) -> std::string {
    if (m.named.empty()) return {};
    Settings probe = switched_on(e);
    for (size_t k = 0; k < e.parameters.size(); ++k) probe[probe.size() - e.parameters.size() + k].second = e.parameters[k].probe;
    try {
      read_run(lab_.test_config(probe, def_.train.front(), def_.fit_seeds.front()));
    } catch (const ConfigError& err) {
      return err.what();
    }
    return {};
  };
  for (const EffectDef* e : effects) {
    const std::string why = invalid_with_named(*e);
    if (why.empty()) {
      traced.push_back(e);
      continue;
    }
    std::fprintf(stderr, "granlab calibrate: %s left out: with %s the model is not a valid run (%s)\n", e->name.c_str(),
                 joined(m.named, " and ").c_str(), why.c_str());
    left_out.push_back({{"effect", e->name}, {"why", why}});
  }
  std::fprintf(stderr, "granlab calibrate: sensitivities of the fitted parameters and of %zu candidate effect(s)\n",
               traced.size());
  const std::vector<FitParameter>& params = m.params;
  std::vector<double> dsteps;
  const Eigen::MatrixXd dcols = parameter_columns(fitted, first, params, base_f, sigma, &dsteps);
  std::vector<TraceCandidate> candidates;
  Json probes = Json::object();
  for (const EffectDef* e : traced) {
    const Settings on = switched_on(*e);
    const Evaluation switched = loop_.evaluate(on, def_.train, def_.fit_seeds);
    TraceCandidate c;
    c.name = e->name;
    std::vector<Eigen::VectorXd> cols;
    Json jp = Json::array();
    if (!e->set.empty()) {
      cols.push_back(column(switched, base_f));
      jp.push_back({{"what", "switched on"}, {"settings", settings_json(on)}});
    }
    const auto switched_f = features_at(switched);
    for (size_t k = 0; k < e->parameters.size(); ++k) {
      Settings s = on;
      s[s.size() - e->parameters.size() + k].second = e->parameters[k].probe;
      cols.push_back(column(loop_.evaluate(s, def_.train, def_.fit_seeds), switched_f));
      jp.push_back({{"what", e->parameters[k].pointer + " from " + Loop::fmt(e->parameters[k].start) + " to " +
                                 Loop::fmt(e->parameters[k].probe)},
                    {"settings", settings_json(s)}});
    }
    c.columns.resize(r.size(), static_cast<Eigen::Index>(cols.size()));
    for (size_t k = 0; k < cols.size(); ++k) c.columns.col(static_cast<Eigen::Index>(k)) = cols[k];
    probes[e->name] = jp;
    candidates.push_back(std::move(c));
  }
  // a refit keeps each fitted parameter inside its bounds: weight w moves it by w step
  WeightBounds wb;
  for (size_t k = 0; k < params.size(); ++k) {
    const double u = unit(params[k], fitted[first + k].second.get<double>());
    const double a = (unit(params[k], params[k].lo) - u) / dsteps[k], b = (unit(params[k], params[k].hi) - u) / dsteps[k];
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
  const Json remaining = beyond_three(r);

  Json params_json = parameter_uncertainty(dcols, params, m.x, dsteps);
  const Json ranges = range_within_noise(m.train, noisy, m.visited, first, params, sigma);
  for (auto it = ranges.begin(); it != ranges.end(); ++it) params_json[it.key()]["within_noise"] = it.value();
  log_ranges(ranges, m.x, params);

  // 4. the traced effect added and the model refitted. The projection is linear, from
  // one probe per parameter: candidates it does not tell from the top one (alike: the
  // difference of their explained fractions within its noise, whether or not a candidate
  // clears the significance bar alone) are refitted as well, and the refits' errors
  // decide between them (the validate tests never choose).
  struct Refit {
    const EffectDef* effect = nullptr;
    FittedModel model;
    Json json;
  };
  auto refit = [&](const EffectDef& chosen) {
    Refit x;
    x.effect = &chosen;
    x.model.fixed = m.fixed;
    for (auto it = chosen.set.begin(); it != chosen.set.end(); ++it) x.model.fixed.emplace_back(it.key(), it.value());
    // the declared parameters start again from the config's start: their fitted values
    // compensated for the missing effect, and would hold the refit there; an effect named
    // in an earlier round starts from its fitted value, the size its own round found. A
    // declared parameter the effect replaces is left out.
    std::vector<FitParameter>& ps = x.model.params;
    for (size_t k = 0; k < params.size(); ++k) {
      if (chosen.replaces_parameter(params[k].name)) continue;
      const auto declared = std::find_if(declared_.begin(), declared_.end(),
                                         [&](const FitParameter& d) { return d.name == params[k].name; });
      ps.push_back(declared != declared_.end() ? *declared : params[k]);
      if (declared == declared_.end()) ps.back().start = std::clamp(m.x[k], params[k].lo, params[k].hi);
    }
    const TraceScore* score = nullptr;
    for (const TraceScore& s : tr.ranking)
      if (s.name == chosen.name) score = &s;
    const Eigen::Index offset = chosen.set.empty() ? 0 : 1;
    for (size_t k = 0; k < chosen.parameters.size(); ++k) {
      const PointerParameter& p = chosen.parameters[k];
      // where the projection points: start + weight (probe - start), inside the bounds (on
      // a log scale: start (probe / start)^weight)
      const double w = score->coefficients[offset + static_cast<Eigen::Index>(k)];
      const double to = p.log && p.start > 0 && p.probe > 0 ? p.start * std::pow(p.probe / p.start, w) : p.start + w * (p.probe - p.start);
      ps.push_back({p.pointer, p.lo, p.hi, std::clamp(to, p.lo, p.hi), p.log});
    }
    x.model.named = m.named;
    x.model.named.push_back(&chosen);
    FitOptions o = def_.fit;
    o.max_evaluations = def_.effect_max_evaluations;
    FitResult fa;
    x.model.train = loop_.fit("fit with " + joined(x.model.named, " + "), x.model.fixed, ps, o, &fa, &x.model.visited);
    x.model.x = fa.x;
    Json values = Json::object();
    for (size_t k = 0; k < ps.size(); ++k) values[ps[k].name] = fa.x[k];
    x.json = {{"effect", chosen.name}, {"parameters", values}, {"evaluations", fa.evaluations}, {"stop", fa.stop},
                {"settings", settings_json(x.model.train.settings)}};
    return x;
  };
  auto effect_named = [&](const std::string& name) -> const EffectDef* {
    for (const EffectDef* e : traced)
      if (e->name == name) return e;
    return nullptr;
  };
  // Beyond the noise with no candidate significant: the projection's top is refitted all
  // the same where its columns explain more than their own uncertainty. The projection is
  // one probe on the fit seeds, and at a small specimen's size that probe carries the
  // packing's scatter (a switched candidate, a membrane or a clump shape, has no parameter
  // to average it over); the refit on the held-out seeds decides, as for any other.
  const bool by_refit = !effect_named(tr.verdict) && tr.beyond_noise && !tr.ranking.empty() &&
                        tr.ranking.front().explained > tr.ranking.front().uncertainty;
  std::vector<Refit> refits;
  if (const EffectDef* top = by_refit ? effect_named(tr.ranking.front().name) : effect_named(tr.verdict)) {
    if (by_refit)
      std::fprintf(stderr, "granlab calibrate: no candidate significant; the top, %s (explained %.3f +- %.3f), refitted to be judged on the held-out seeds\n",
                   top->name.c_str(), tr.ranking.front().explained, tr.ranking.front().uncertainty);
    refits.push_back(refit(*top));
    if (def_.refit_alike)
      for (const Json& name : alike) refits.push_back(refit(*effect_named(name.get<std::string>())));
  }
  // An effect is named only if its refit lowers the fitted model's train error: a refit
  // that ends where that model is (its parameters back at their off values, the same
  // error) says the effect is not needed, and the residual stays unexplained. Between
  // several that do, each refit's point is run on the noise seeds as well, and the lowest
  // mean error over the seeds replaces the projection's top only where it is beyond the
  // seeds' scatter of the difference (choose_refit); otherwise the projection's top stands.
  auto train_error = [](const Refit& x) { return std::isfinite(x.model.train.overall) ? x.model.train.overall : INFINITY; };
  // in the ranking's order: its first stands for the projection's top (the top itself
  // unless its refit did not lower the error)
  std::vector<size_t> lowering;
  for (size_t k = 0; k < refits.size(); ++k)
    if (train_error(refits[k]) < m.train.overall) lowering.push_back(k);
  const bool lowered = !lowering.empty();
  size_t best = 0;
  for (size_t k = 1; k < refits.size(); ++k)
    if (train_error(refits[k]) < train_error(refits[best])) best = k;
  std::map<size_t, Evaluation> over_seeds;  // a refit's point on the fit and noise seeds
  Json choice_json = nullptr;
  if (lowering.size() == 1) best = lowering.front();
  if (lowering.size() > 1) {
    std::fprintf(stderr, "granlab calibrate: %zu refits lower the train error; their points on %zu packing seeds\n",
                 lowering.size(), seeds_.size());
    std::vector<std::vector<double>> errs;
    for (size_t k : lowering) {
      over_seeds.emplace(k, loop_.evaluate(refits[k].model.train.settings, def_.train, seeds_));
      errs.push_back(loop_.seed_errors(over_seeds.at(k)));
    }
    const RefitChoice ch = choose_refit(errs);
    best = lowering[ch.chosen];
    const bool by_noise = ch.chosen == 0 && ch.margin > 0;  // a lower mean error elsewhere, within its noise
    const auto lowest = std::min_element(ch.mean_error.begin(), ch.mean_error.end()) - ch.mean_error.begin();
    choice_json = {{"seeds", seeds_}, {"candidates", lowering.size()},
                   {"lowest_mean_error", refits[lowering[static_cast<size_t>(lowest)]].effect->name},
                   {"margin_to_projection_top", std::isfinite(ch.margin) ? Json(ch.margin) : Json(nullptr)},
                   {"margin_noise", ch.margin_noise},
                   {"rule", by_noise ? "the projection's top stands: the lower mean error is within twice its standard error over the seeds"
                                     : ch.chosen == 0 ? "the projection's top has the lowest mean error over the seeds"
                                                      : "the lowest mean error over the seeds, beyond twice its standard error"}};
    Json alike_after = Json::array();
    for (size_t k : ch.not_told_from) alike_after.push_back(refits[lowering[k]].effect->name);
    choice_json["told_apart"] = alike_after.empty();
    choice_json["not_told_from"] = alike_after;
    std::fprintf(stderr, "granlab calibrate: %s (margin %.4f, its noise %.4f)\n", choice_json["rule"].get<std::string>().c_str(),
                 ch.margin, ch.margin_noise);
    if (!alike_after.empty())
      std::fprintf(stderr, "granlab calibrate: %s is not told from %s by these data either: their refits' errors differ "
                   "within the seeds' scatter (more packing seeds, a larger specimen or another path would tell)\n",
                   refits[best].effect->name.c_str(), alike_after.dump().c_str());
  }
  const EffectDef* chosen = lowered ? refits[best].effect : nullptr;
  // The refit named must lower the error beyond the seeds' scatter, on packings neither
  // fit saw: with a parameter more, a refit on the fit seeds always does a little better.
  // Its point and the fitted model's are run on the fit and noise seeds. The gain is the
  // error of the mean curve over the noise seeds (held out), the fitted model's minus the
  // refit's, and it must exceed twice its jackknife standard error over those seeds: the
  // error the calibration reports is a mean curve's, and a single packing's error adds that
  // packing's scatter to both sides (at 1,000 spheres it was as large as the gain). With
  // fewer than two noise seeds: the mean paired gain per seed over all the seeds (with one
  // seed, any gain). Otherwise the effect is not named and the residual stays unexplained.
  Json gain_json = nullptr;
  Json residual_after = nullptr;  // the named effect's refitted model's residual
  if (chosen) {
    const std::vector<double> from = loop_.seed_errors(noisy);
    if (!over_seeds.count(best)) over_seeds.emplace(best, loop_.evaluate(refits[best].model.train.settings, def_.train, seeds_));
    const Evaluation& refit_eval = over_seeds.at(best);
    const std::vector<double> to = loop_.seed_errors(refit_eval);
    const size_t first_held = def_.fit_seeds.size();
    const size_t held = seeds_.size() - first_held;
    const bool held_out = held >= 2;
    double gain = 0, gain_noise = 0;
    Json held_json = nullptr;
    if (held_out) {
      auto indices = [&](const std::vector<size_t>& sub) {
        std::vector<size_t> j;
        for (size_t k : sub) j.push_back(first_held + k);
        return j;
      };
      std::tie(gain, gain_noise) = jackknife(held, [&](const std::vector<size_t>& sub) {
        const double a = loop_.subset_error(noisy, indices(sub)), b = loop_.subset_error(refit_eval, indices(sub));
        return std::isfinite(a) ? a - b : INFINITY;
      });
      std::vector<size_t> all(held);
      for (size_t k = 0; k < held; ++k) all[k] = k;
      const double eb = loop_.subset_error(noisy, indices(all)), ea = loop_.subset_error(refit_eval, indices(all));
      held_json = {{"seeds", def_.noise_seeds}, {"error_before", std::isfinite(eb) ? Json(eb) : Json(nullptr)},
                   {"error_after", std::isfinite(ea) ? Json(ea) : Json(nullptr)}};
    } else {
      std::tie(gain, gain_noise) = paired_margin(from, to);
    }
    const bool beyond = gain > 2 * gain_noise && gain > 0;
    auto finite = [](const std::vector<double>& v) {
      Json j = Json::array();
      for (double x : v) j.push_back(std::isfinite(x) ? Json(x) : Json(nullptr));
      return j;
    };
    const auto [per_seed, per_seed_noise] = paired_margin(from, to);
    gain_json = {{"test", held_out ? "the mean curve over the held-out noise seeds, its standard error by the jackknife over them"
                                   : "the mean paired gain per seed over the fit and noise seeds"},
                 {"seeds", seeds_}, {"errors_before", finite(from)}, {"errors_after", finite(to)},
                 {"per_seed_margin", std::isfinite(per_seed) ? Json(per_seed) : Json(nullptr)},
                 {"per_seed_margin_noise", per_seed_noise}, {"held_out", held_json},
                 {"margin", std::isfinite(gain) ? Json(gain) : Json(nullptr)}, {"margin_noise", gain_noise},
                 {"beyond_noise", beyond}};
    if (!beyond) {
      std::fprintf(stderr, "granlab calibrate: the refit with %s lowers the train error (%.4f -> %.4f) but not beyond the "
                   "seeds' scatter (its gain %s %.4f, the standard error %.4f): not named\n",
                   chosen->name.c_str(), m.train.overall, train_error(refits[best]),
                   held_out ? "on the held-out seeds' mean curve" : "per seed", gain, gain_noise);
      chosen = nullptr;
    } else {
      // the named effect's refitted parameters, their uncertainty as the declared fit's: the
      // sensitivities at the refit's point on the fit seeds, in its own noise over the fit
      // and noise seeds (the runs a next round starts from: it reads the same)
      std::fprintf(stderr, "granlab calibrate: sensitivities of the refit's %zu parameters at its point\n",
                   refits[best].model.params.size());
      const FittedModel& a = refits[best].model;
      std::vector<double> steps;
      const std::vector<double> sigma_after = feature_sigma(refit_eval);
      const Eigen::MatrixXd cols = parameter_columns(a.train.settings, a.fixed.size(), a.params, features_at(refit_eval),
                                                     sigma_after, &steps);
      const Json with_values = parameter_uncertainty(cols, a.params, a.x, steps);
      Json u = Json::object();
      for (auto it = with_values.begin(); it != with_values.end(); ++it) u[it.key()] = it.value()["uncertainty"];
      refits[best].json["uncertainty"] = u;
      const Json ranges = range_within_noise(a.train, refit_eval, a.visited, a.fixed.size(), a.params, sigma_after);
      refits[best].json["within_noise"] = ranges;
      log_ranges(ranges, a.x, a.params);
      // what the named effect leaves: the refitted model's residual on the same seeds, in
      // its own noise (a next round starts from this residual, read from the same runs)
      const Eigen::VectorXd ra = residual(refit_eval, sigma_after, nullptr);
      const ResidualSize size = residual_size(ra);
      residual_after = {{"chi2_mean", size.chi2_mean}, {"max_abs", size.max_abs}, {"beyond_noise", size.beyond_noise},
                        {"remaining", beyond_three(ra)}};
      std::fprintf(stderr, "granlab calibrate: the residual with %s: mean r^2 %.2f, max |r| %.2f, %s\n", chosen->name.c_str(),
                   size.chi2_mean, size.max_abs, size.beyond_noise ? "beyond the noise" : "within the noise");
    }
  }
  // a refit that does not earn its name leaves the residual unexplained, or within the
  // noise where only the projection had found the candidate
  out.verdict = chosen ? chosen->name : refits.empty() ? tr.verdict : tr.beyond_noise ? "unexplained" : "none";
  if (chosen) {
    out.after = refits[best].model;
    out.after_json = refits[best].json;
  }
  Json refits_json = Json::array();
  for (size_t k = 0; k < refits.size(); ++k) {
    const Refit& x = refits[k];
    Json j = {{"effect", x.effect->name}, {"train_error", std::isfinite(x.model.train.overall) ? Json(x.model.train.overall) : Json(nullptr)},
              {"parameters", x.json["parameters"]}, {"evaluations", x.json["evaluations"]}};
    if (over_seeds.count(k)) {
      Json e = Json::array();
      for (double v : loop_.seed_errors(over_seeds.at(k))) e.push_back(std::isfinite(v) ? Json(v) : Json(nullptr));
      j["seed_errors"] = e;
    }
    refits_json.push_back(j);
  }
  if (lowering.size() > 1 && chosen)
    std::fprintf(stderr, "granlab calibrate: the trace did not tell %zu candidates apart; refitted, %s is named\n",
                 refits.size(), out.verdict.c_str());
  else if (lowering.size() > 1)
    std::fprintf(stderr, "granlab calibrate: the trace did not tell %zu candidates apart; refitted, none is named: %s\n",
                 refits.size(), out.verdict.c_str());
  if (!refits.empty() && !lowered)
    std::fprintf(stderr, "granlab calibrate: no refit lowered the fitted model's train error (%.4f; the best refit, %s, %.4f): %s\n",
                 m.train.overall, refits[best].effect->name.c_str(), train_error(refits[best]), out.verdict.c_str());

  Json trace = {{"chi2_mean", tr.chi2_mean}, {"max_abs", tr.max_abs}, {"beyond_noise", tr.beyond_noise},
                {"found_by_projection", tr.found_by_projection}, {"found_by_refit", by_refit},
                {"declared_explained", tr.declared_explained}, {"ranking", ranking}, {"verdict", out.verdict},
                {"projection_top", tr.verdict}, {"decided_by", refits.size() > 1 || by_refit || (!refits.empty() && !lowered) ? "refit" : "projection"},
                {"refit_lowered_error", refits.empty() ? Json(nullptr) : Json(lowered)}, {"refit_choice", choice_json},
                {"gain_over_seeds", gain_json}, {"residual_after", residual_after},
                {"refits", refits_json}, {"remaining", remaining}, {"alike_to_the_top", alike}, {"probes", probes}};
  if (!left_out.empty()) trace["left_out"] = left_out;
  Json traced_names = Json::array();
  for (int f : traced_f) traced_names.push_back(feature_names()[f]);
  trace["features"] = traced_names;
  out.json = {{"features", features}, {"noise", {{"seeds", seeds_}, {"feature_sigma", noise}, {"residual_scale", spread}}},
                {"trends", trends}, {"parameters", params_json}, {"trace", trace}};
  return out;
}

}  // namespace

static int calibrate_into(const std::string& file, const std::string& dir_name, const CalibrateOptions& opt) {
  const CalibrationDef def = read_calibration(file);
  const auto data = read_measured(def.curve_files, def.programme_file, def.eps_v_sign);
  for (const std::string& n : def.data_notes) std::fprintf(stderr, "granlab calibrate: %s\n", n.c_str());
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
  for (const PointerParameter& p : def.declared) declared.push_back({p.pointer, p.lo, p.hi, p.start, p.log});
  FitResult fr;
  std::vector<Evaluation> visited;
  const Evaluation before = loop.fit("declared fit", {}, declared, def.fit, &fr, &visited);

  // 2-4, round after round: the residual traced, the effect named added and everything
  // refitted, then the refitted model's residual traced among the candidates left, while
  // a round names an effect (its refit's gain beyond the seeds' scatter) and `rounds` allows
  Tracer tracer(def, data, lab, loop, declared);
  FittedModel model{{}, declared, fr.x, before, {}, std::move(visited)};
  std::vector<const EffectDef*> left;
  for (const EffectDef& e : def.effects) left.push_back(&e);
  std::vector<Round> rounds;
  std::vector<Evaluation> validated;  // each round's starting model on the validate tests, then the last one's
  auto validate = [&](const Evaluation& e) {
    if (def.validate.empty()) return Evaluation{};
    std::fprintf(stderr, "granlab calibrate: the validate tests\n");
    return loop.evaluate(e.settings, def.validate, def.fit_seeds);
  };
  std::string stopped;
  for (;;) {
    if (def.rounds > 1)
      std::fprintf(stderr, "granlab calibrate: round %zu of the trace%s%s\n", rounds.size() + 1,
                   model.named.empty() ? "" : ", the model with ", joined(model.named, " and ").c_str());
    if (rounds.empty() || rounds.back().after) validated.push_back(validate(model.train));
    rounds.push_back(tracer.trace(model, left));
    const Round& rd = rounds.back();
    if (!rd.after) {
      stopped = rd.verdict == "none" ? "the residual is within the noise" : "no candidate left explains the residual";
      break;
    }
    model = *rd.after;
    left.erase(std::find(left.begin(), left.end(), model.named.back()));
    if (rounds.size() >= static_cast<size_t>(def.rounds)) {
      stopped = "the rounds asked for are done";
      validated.push_back(validate(model.train));
      break;
    }
    if (left.empty()) {
      stopped = "every candidate is named";
      validated.push_back(validate(model.train));
      break;
    }
  }
  const Evaluation& after = model.train;

  // 5. errors before and after, train and validate
  const Evaluation& vb = validated.front();
  const Evaluation& va = validated.back();
  const Json& first = rounds.front().json;
  out["declared"] = {{"parameters", first["parameters"]}, {"evaluations", fr.evaluations}, {"stop", fr.stop},
                     {"settings", settings_json(before.settings)}};
  out["errors"] = {{"before", {{"train", errors_json(before, wr, wv)}, {"validate", errors_json(vb, wr, wv)}}},
                   {"after", {{"train", errors_json(after, wr, wv)}, {"validate", errors_json(va, wr, wv)}}}};
  out["stress_ratio_rms"] = {{"train", {{"before", ratio_rms(before)}, {"after", ratio_rms(after)}}},
                             {"validate", {{"before", ratio_rms(vb)}, {"after", ratio_rms(va)}}}};
  out["noise"] = first["noise"];
  out["features"] = first["features"];
  out["trends"] = first["trends"];
  out["trace"] = first["trace"];
  // the last refit that named an effect: every parameter of the final model
  out["after"] = nullptr;
  for (const Round& rd : rounds)
    if (rd.after) out["after"] = rd.after_json;
  Json verdicts = Json::array();
  for (const EffectDef* e : model.named) verdicts.push_back(e->name);
  out["verdicts"] = verdicts;
  // every round: the model it started from, its verdict and the errors before and after
  // it (train on the fit seeds, validate); a later round's residual and trace in full
  Json rounds_json = Json::array();
  for (size_t k = 0; k < rounds.size(); ++k) {
    const Round& rd = rounds[k];
    const Evaluation& from = k == 0 ? before : rounds[k - 1].after->train;
    const Evaluation& to = rd.after ? rd.after->train : from;
    const Evaluation& vfrom = validated[k];
    const Evaluation& vto = rd.after ? validated[k + 1] : vfrom;
    Json named_before = Json::array();
    for (size_t j = 0; j < k; ++j) named_before.push_back(rounds[j].verdict);
    Json j = {{"round", k + 1}, {"with", named_before}, {"verdict", rd.verdict},
              {"train_error", {{"before", from.overall}, {"after", to.overall}}},
              {"validate_error", {{"before", vfrom.overall}, {"after", vto.overall}}},
              {"stress_ratio_rms", {{"train", {{"before", ratio_rms(from)}, {"after", ratio_rms(to)}}},
                                    {"validate", {{"before", ratio_rms(vfrom)}, {"after", ratio_rms(vto)}}}}},
              {"after", rd.after_json}};
    if (k > 0) j.update(rd.json);
    for (const char* e : {"train_error", "validate_error"})
      for (const char* w : {"before", "after"})
        if (!std::isfinite(j[e][w].get<double>())) j[e][w] = nullptr;
    rounds_json.push_back(j);
  }
  out["rounds"] = rounds_json;
  out["stopped"] = stopped;
  // what the final model leaves unexplained: the last round's residual after its named
  // effect's refit, or the residual it traced where it named none (an effect the
  // candidates stand in for only in part leaves one beyond the noise)
  const Json& last = rounds.back().json["trace"];
  out["residual_final"] = last["residual_after"].is_object()
                              ? last["residual_after"]
                              : Json{{"chi2_mean", last["chi2_mean"]}, {"max_abs", last["max_abs"]},
                                     {"beyond_noise", last["beyond_noise"]}, {"remaining", last["remaining"]}};

  // the mapping of every test onto the model, from the runs themselves, and where the
  // measured readings lie within the model's start transient
  Json mapping = Json::object();
  std::vector<std::string> transient_notes;
  auto map_runs = [&](const Evaluation& e, const char* role) {
    for (const auto& [t, runs] : e.runs) {
      const auto& r0 = runs.front();
      mapping[t] = {{"role", role}, {"sigma3_Pa", data.at(t).sigma3_0}, {"e0_measured", data.at(t).e0},
                    {"initial_state_value", def.initial_state.pointer.empty() ? Json(nullptr) : Json(lab.initial_state_value(data.at(t)))},
                    {"rows_left_out", data.at(t).rows_left_out}, {"b_measured", def.measured_b.at(t)}, {"b_model", def.b_pointer.empty() ? def.model_b : def.measured_b.at(t)},
                    {"e0_model", r0 ? r0->summary.value("e0", NAN) : NAN},
                    {"relative_density_measured", std::isfinite(lab.relative_density(data.at(t))) ? Json(lab.relative_density(data.at(t))) : Json(nullptr)},
                    // a prepare stage's Dr reached and its densest and loosest e (null without one)
                    {"relative_density_model", r0 ? r0->summary.value("prepared_relative_density", Json(nullptr)) : Json(nullptr)},
                    {"e_range_model", r0 ? r0->summary.value("prepared_e_range", Json(nullptr)) : Json(nullptr)},
                    {"kappa", r0 ? r0->summary.value("kappa", NAN) : NAN},
                    {"inertial_number", r0 ? r0->summary.value("inertial_number", NAN) : NAN},
                    {"wave_transit_strain", r0 ? r0->summary.value("wave_transit_strain", NAN) : NAN},
                    {"run_before", r0 ? Json(r0->name) : Json(nullptr)}};
      if (r0) {
        const std::string n = start_transient_note(t, data.at(t).curve, r0->summary.value("wave_transit_strain", 0.0),
                                                   r0->summary.value("shear_ramp_strain", 0.0), def.max_axial_strain);
        if (!n.empty()) transient_notes.push_back(n);
      }
    }
  };
  map_runs(before, "train");
  map_runs(vb, "validate");
  out["mapping"] = mapping;
  out["mapping_note"] = "the laboratory's grains are far smaller than the model's: the model keeps the dimensionless "
                        "groups (kappa = Kn / (p d50), the inertial number I, and e0 or Dr), not the sizes";
  std::vector<std::string> notes = def.data_notes;
  for (const std::string& n : transient_notes) {
    std::fprintf(stderr, "granlab calibrate: %s\n", n.c_str());
    notes.push_back(n);
  }
  out["data_notes"] = notes;
  out["runs"] = lab.used();

  // the report draws what the error compares: the mean curve over the fit seeds
  auto drawn = [](const Evaluation& e, const std::string& t) {
    std::vector<const TriaxialCurve*> runs;
    for (const auto& r : e.runs.at(t))
      if (r) runs.push_back(&r->curve);
    return mean_curve(runs);
  };
  CalibrationCurves curves;
  for (const auto& [t, m] : data) {
    const bool train = std::find(def.train.begin(), def.train.end(), t) != def.train.end();
    const Evaluation& b = train ? before : vb;
    const Evaluation& a = train ? after : va;
    if (!b.runs.count(t)) continue;
    curves[t] = {m.curve, drawn(b, t), drawn(a, t), train};
  }
  write_calibration_report(dir, out, curves, def.ratio, def.max_axial_strain, opt.plots);
  const fs::path tmp = dir / "calibration.json.tmp";
  std::ofstream(tmp) << out.dump(2) << '\n';
  fs::rename(tmp, dir / "calibration.json");
  const std::string verdict = model.named.empty() ? rounds.back().verdict : joined(model.named, " then ");
  const Json& left_over = out["residual_final"];
  std::string rest;
  for (const Json& x : left_over["remaining"]) rest += (rest.empty() ? " (" : "; ") + x.get<std::string>();
  if (!rest.empty()) rest += ")";
  std::fprintf(stderr, "granlab calibrate: verdict %s, the residual left %s%s; stress-ratio RMS train %.4f -> %.4f, validate %.4f -> %.4f -> %s\n",
               verdict.c_str(), left_over["beyond_noise"].get<bool>() ? "beyond the noise" : "within the noise", rest.c_str(),
               ratio_rms(before), ratio_rms(after), ratio_rms(vb), ratio_rms(va), (dir / "calibration.json").c_str());
  return 0;
}

int run_calibration(const std::string& file, const std::string& dir_name, const CalibrateOptions& opt) {
  try {
    return calibrate_into(file, dir_name, opt);
  } catch (const calibration::Interrupted&) {
    std::fprintf(stderr, "granlab calibrate: stopped by a signal: the finished runs are kept in %s, a stopped one with its "
                 "checkpoint, and nothing else was written; the same command again continues from them\n",
                 (output_path(dir_name) / "runs").c_str());
    return kInterruptedStatus;
  }
}

}  // namespace granlab
