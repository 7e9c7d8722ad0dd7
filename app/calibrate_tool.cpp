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
    default: return 0.5;                      // angles: 0.5 deg
  }
}

}  // namespace

int run_calibration(const std::string& file, const std::string& dir_name, const CalibrateOptions& opt) {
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
  std::vector<double> var(nf, 0.0);
  std::vector<int> var_n(nf, 0);
  for (size_t i = 0; i < nt; ++i) {
    const std::string& t = def.train[i];
    meas[i] = feature_vector(curve_features(data.at(t).curve, compared_strain(t)));
    std::vector<std::vector<double>> per_seed;
    for (const auto& r : noisy.runs.at(t)) per_seed.push_back(features_of(r, data.at(t).curve, compared_strain(t)));
    model[i].assign(nf, 0.0);
    for (int f = 0; f < nf; ++f) {
      double s = 0, s2 = 0;
      int n = 0;
      for (const auto& v : per_seed)
        if (std::isfinite(v[f])) s += v[f], s2 += v[f] * v[f], ++n;
      model[i][f] = n ? s / n : NAN;
      if (n >= 2) var[f] += (s2 - s * s / n) / (n - 1), ++var_n[f];
    }
  }
  std::vector<double> sigma(nf);  // the seed-to-seed standard deviation of each feature
  for (int f = 0; f < nf; ++f)
    sigma[f] = std::max(var_n[f] ? std::sqrt(var[f] / var_n[f]) : 0.0, noise_floor(f));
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
    for (const std::string& t : def.train) v.push_back(mean_features(a.runs.at(t), def.fit_seeds.size(), data.at(t).curve, compared_strain(t)));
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

  // 4. the traced effect added and the model refitted. The projection is linear, from
  // one probe per parameter: candidates it does not tell from the top one (alike, and
  // significant themselves) are refitted as well, and the lowest train error of the
  // refits decides between them (the validate tests never choose).
  struct Refit {
    const EffectDef* effect = nullptr;
    Evaluation after;
    Json json;
  };
  auto refit = [&](const EffectDef& chosen) {
    Settings fixed;
    for (auto it = chosen.set.begin(); it != chosen.set.end(); ++it) fixed.emplace_back(it.key(), it.value());
    // the declared parameters start again from the config's start: their fitted values
    // compensated for the missing effect, and would hold the refit there
    std::vector<FitParameter> params = declared;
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
      params.push_back({p.pointer, p.lo, p.hi, std::clamp(to, p.lo, p.hi), p.log});
    }
    FitOptions o = def.fit;
    o.max_evaluations = def.effect_max_evaluations;
    FitResult fa;
    Refit r;
    r.effect = &chosen;
    r.after = loop.fit("fit with " + chosen.name, fixed, params, o, &fa);
    Json values = Json::object();
    for (size_t k = 0; k < params.size(); ++k) values[params[k].name] = fa.x[k];
    r.json = {{"effect", chosen.name}, {"parameters", values}, {"evaluations", fa.evaluations}, {"stop", fa.stop},
              {"settings", settings_json(r.after.settings)}};
    return r;
  };
  auto effect_named = [&](const std::string& name) -> const EffectDef* {
    for (const EffectDef& e : def.effects)
      if (e.name == name) return &e;
    return nullptr;
  };
  std::vector<Refit> refits;
  if (const EffectDef* top = effect_named(tr.verdict)) {
    refits.push_back(refit(*top));
    if (def.refit_alike)
      for (const Json& name : alike)
        for (const TraceScore& s : tr.ranking)
          if (s.name == name.get<std::string>() && s.significant) refits.push_back(refit(*effect_named(s.name)));
  }
  // An effect is named only if its refit lowers the declared fit's train error: a refit
  // that ends where the declared model is (its parameters back at their off values, the
  // same error) says the effect is not needed, and the residual stays unexplained. Between
  // several that do, each refit's point is run on the noise seeds as well, and the lowest
  // mean error over the seeds replaces the projection's top only where it is beyond the
  // seeds' scatter of the difference (choose_refit); otherwise the projection's top stands.
  auto train_error = [](const Refit& r) { return std::isfinite(r.after.overall) ? r.after.overall : INFINITY; };
  // in the ranking's order: its first stands for the projection's top (the top itself
  // unless its refit did not lower the error)
  std::vector<size_t> lowering;
  for (size_t k = 0; k < refits.size(); ++k)
    if (train_error(refits[k]) < before.overall) lowering.push_back(k);
  const bool lowered = !lowering.empty();
  size_t best = 0;
  for (size_t k = 1; k < refits.size(); ++k)
    if (train_error(refits[k]) < train_error(refits[best])) best = k;
  std::map<size_t, std::vector<double>> over_seeds;
  Json choice_json = nullptr;
  if (lowering.size() == 1) best = lowering.front();
  if (lowering.size() > 1) {
    std::fprintf(stderr, "granlab calibrate: %zu refits lower the train error; their points on %zu packing seeds\n",
                 lowering.size(), seeds.size());
    std::vector<std::vector<double>> errs;
    for (size_t k : lowering) {
      errs.push_back(loop.seed_errors(loop.evaluate(refits[k].after.settings, def.train, seeds)));
      over_seeds[k] = errs.back();
    }
    const RefitChoice ch = choose_refit(errs);
    best = lowering[ch.chosen];
    const bool by_noise = ch.chosen == 0 && ch.margin > 0;  // a lower mean error elsewhere, within its noise
    const auto lowest = std::min_element(ch.mean_error.begin(), ch.mean_error.end()) - ch.mean_error.begin();
    choice_json = {{"seeds", seeds}, {"candidates", lowering.size()},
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
  const std::string verdict = chosen ? chosen->name : refits.empty() ? tr.verdict : "unexplained";
  Evaluation after = chosen ? refits[best].after : before;
  Json after_json = chosen ? refits[best].json : Json(nullptr);
  Json refits_json = Json::array();
  for (size_t k = 0; k < refits.size(); ++k) {
    const Refit& r = refits[k];
    Json j = {{"effect", r.effect->name}, {"train_error", std::isfinite(r.after.overall) ? Json(r.after.overall) : Json(nullptr)},
              {"parameters", r.json["parameters"]}, {"evaluations", r.json["evaluations"]}};
    if (over_seeds.count(k)) {
      Json e = Json::array();
      for (double v : over_seeds[k]) e.push_back(std::isfinite(v) ? Json(v) : Json(nullptr));
      j["seed_errors"] = e;
    }
    refits_json.push_back(j);
  }
  if (lowering.size() > 1)
    std::fprintf(stderr, "granlab calibrate: the trace did not tell %zu candidates apart; refitted, %s is named\n",
                 refits.size(), verdict.c_str());
  if (!refits.empty() && !lowered)
    std::fprintf(stderr, "granlab calibrate: no refit lowered the declared fit's train error (%.4f; the best refit, %s, %.4f): unexplained\n",
                 before.overall, refits[best].effect->name.c_str(), train_error(refits[best]));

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
                  {"declared_explained", tr.declared_explained}, {"ranking", ranking}, {"verdict", verdict},
                  {"projection_top", tr.verdict}, {"decided_by", refits.size() > 1 || (!refits.empty() && !lowered) ? "refit" : "projection"},
                  {"refit_lowered_error", refits.empty() ? Json(nullptr) : Json(lowered)}, {"refit_choice", choice_json},
                  {"refits", refits_json}, {"remaining", remaining}, {"alike_to_the_top", alike}, {"probes", probes}};
  out["after"] = after_json;

  // the mapping of every test onto the model, from the runs themselves
  Json mapping = Json::object();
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
                    {"run_before", r0 ? Json(r0->name) : Json(nullptr)}};
    }
  };
  map_runs(before, "train");
  map_runs(vb, "validate");
  out["mapping"] = mapping;
  out["mapping_note"] = "the laboratory's grains are far smaller than the model's: the model keeps the dimensionless "
                        "groups (kappa = Kn / (p d50), the inertial number I, and e0 or Dr), not the sizes";
  out["data_notes"] = def.data_notes;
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
  std::fprintf(stderr, "granlab calibrate: verdict %s; stress-ratio RMS train %.4f -> %.4f, validate %.4f -> %.4f -> %s\n",
               verdict.c_str(), ratio_rms(before), ratio_rms(after), ratio_rms(vb), ratio_rms(va),
               (dir / "calibration.json").c_str());
  return 0;
}

}  // namespace granlab
