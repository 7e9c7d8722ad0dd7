// app/config/calibrate_config.cpp -- see calibrate_config.hpp.
#include "calibrate_config.hpp"

#include "run_config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace granlab {

namespace fs = std::filesystem;

namespace {

Json::json_pointer pointer_at(const JsonNode& n, const std::string& text) {
  try {
    return Json::json_pointer(text);
  } catch (const std::exception&) {
    n.fail("\"" + text + "\" is not a JSON pointer (e.g. /material/friction)");
  }
}

// The pointer names a number in `model` (declared parameters, sigma3, e0, strain).
void expect_number_at(const JsonNode& where, const Json& model, const std::string& text) {
  const Json::json_pointer p = pointer_at(where, text);
  if (!model.contains(p)) where.fail(text + " names nothing in the model");
  if (!model.at(p).is_number()) where.fail(text + " names a " + std::string(model.at(p).type_name()) + " in the model, not a number");
}

// The pointer names a member of an object, or an array element, in `model` (effects may add keys).
void expect_settable(const JsonNode& where, const Json& model, const std::string& text) {
  const Json::json_pointer p = pointer_at(where, text);
  if (p.empty() || !model.contains(p.parent_pointer()) || !(model.at(p.parent_pointer()).is_object() || model.contains(p)))
    where.fail(text + " names nothing in the model (its parent must be an object of the model)");
}

// `model`: the campaign, with an effect's "set" for an effect's parameter.
PointerParameter read_parameter(const JsonNode& n, const std::string& pointer, bool effect, const Json& model) {
  n.allow_only({"bounds", "start", "probe", "scale", "scales"});
  PointerParameter p;
  p.pointer = pointer;
  const JsonNode b = n.at("bounds");
  if (b.expect_array() != 2) b.fail("expected [lower, upper]");
  p.lo = b.at(size_t{0}).as_number();
  p.hi = b.at(size_t{1}).as_number();
  if (!(p.hi > p.lo)) b.fail("the bounds are reversed or equal (expected lower < upper)");
  p.log = n.choice("scale", "linear", {"linear", "log"}) == "log";
  if (p.log && !(p.lo > 0)) b.fail("a logarithmic scale needs a positive lower bound");
  p.start = n.number_in("start", 0.5 * (p.lo + p.hi), p.lo, p.hi);
  if (effect) {
    p.probe = n.number_in("probe", p.start == p.lo ? p.lo + 0.25 * (p.hi - p.lo) : p.start, p.lo, p.hi);
  } else if (n.has("probe")) {
    n.at("probe").fail("only an effect's parameter has a probe");
  }
  if (n.has("scales")) {
    const JsonNode sc = n.at("scales");
    const Json::json_pointer at(pointer);
    if (!model.contains(at) || !model.at(at).is_number() || !(model.at(at).get<double>() != 0))
      sc.fail("a parameter whose value in the model is missing, 0 or not a number scales nothing (the ratios are taken there)");
    const Json& own = model.at(at);
    for (size_t k = 0; k < sc.expect_array(); ++k) {
      const JsonNode q = sc.at(k);
      if (!q.json().is_string()) q.fail("expected a JSON pointer");
      const std::string text = q.json().get<std::string>();
      const Json::json_pointer jp = pointer_at(q, text);
      if (text == pointer) q.fail("a parameter does not scale itself");
      if (!model.contains(jp) || !model.at(jp).is_number()) q.fail(text + " names no number in the model");
      p.scales.emplace_back(text, model.at(jp).get<double>() / own.get<double>());
    }
  }
  return p;
}

// Records a parameter's "scales" for test_config; a pointer fitted twice must scale alike.
void note_scales(const JsonNode& n, const PointerParameter& p, CalibrationDef& d) {
  if (p.scales.empty()) return;
  const auto [it, fresh] = d.scaled_with.emplace(p.pointer, p.scales);
  if (!fresh && it->second != p.scales) n.at("scales").fail("differs from the \"scales\" given to " + p.pointer + " before");
}

std::vector<std::string> file_list(const JsonNode& n, const fs::path& base) {
  std::vector<std::string> files;
  auto add = [&](const JsonNode& f) {
    if (!f.json().is_string() || f.json().get<std::string>().empty()) f.fail("expected a file name");
    const fs::path p(f.json().get<std::string>());
    files.push_back((p.is_absolute() ? p : base / p).lexically_normal().string());
  };
  if (n.json().is_array()) {
    if (n.expect_array() == 0) n.fail("expected at least one file");
    for (size_t k = 0; k < n.json().size(); ++k) add(n.at(k));
  } else {
    add(n);
  }
  return files;
}

// The b the model shears at: the last shear stage's, when it holds one (a true triaxial
// path); NaN for a path whose b is an outcome (plane strain, constant volume).
double model_b(const Json& campaign) {
  const RunDef r = read_run(campaign);
  double b = NAN;
  for (const StageDef& st : r.stages)
    if (const auto* sh = std::get_if<ShearDef>(&st)) b = sh->true_triaxial() ? sh->b_target() : NAN;
  return b;
}

// model.b: each used test's b from its curve, and the pointer that sets it in the model.
// Without the pointer, a test sheared at another b than the model's is refused: its
// curves would be compared with a path it did not follow.
void read_b_mapping(const JsonNode& mo, const std::map<std::string, MeasuredTest>& measured, const JsonNode& tests,
                    CalibrationDef& d) {
  for (auto it = tests.json().begin(); it != tests.json().end(); ++it) {
    const double b = measured_b(measured.at(it.key()).curve);
    if (!std::isfinite(b) || b < -0.05 || b > 1.05)
      throw ConfigError(tests.child_path(it.key()), "its sigma_2 column gives no b within [0, 1] (measured " + std::to_string(b) + ")");
    d.measured_b[it.key()] = std::clamp(b, 0.0, 1.0);
  }
  const double own = d.model_b = model_b(d.campaign);
  if (mo.has("b")) {
    d.b_pointer = mo.string("b");
    expect_number_at(mo.at("b"), d.campaign, d.b_pointer);
    Json probe = d.campaign;
    probe[Json::json_pointer(d.b_pointer)] = 0.375;
    if (model_b(probe) != 0.375)
      mo.at("b").fail("setting it does not set the shear stage's b (expected the b of a \"true_triaxial\" shear stage)");
    return;
  }
  if (!std::isfinite(own)) return;
  for (const auto& [id, b] : d.measured_b)
    if (std::abs(b - own) > 0.05) {
      const bool has2 = !measured.at(id).curve.sigma2.empty();
      char msg[320];
      std::snprintf(msg, sizeof msg, "test %s was sheared at b = %.3f (%s), the model at b = %.3f: give \"b\", "
                    "the pointer to the model's shear-stage b, so that each test runs at its own", id.c_str(), b,
                    has2 ? "its sigma_2 column" : "no sigma_2 column: conventional triaxial compression", own);
      mo.fail(msg);
    }
}

}  // namespace

CalibrationDef read_calibration(const std::string& file) {
  const Json j = read_json_file(file);
  const fs::path base = fs::path(file).parent_path();
  const JsonNode root(j, "");
  root.allow_only({"description", "measured", "model", "fit", "effects", "effect_max_evaluations", "refit_alike", "rounds",
                   "features"});
  CalibrationDef d;

  const JsonNode m = root.at("measured");
  m.allow_only({"curves", "programme", "eps_v", "tests"});
  d.curve_files = file_list(m.at("curves"), base);
  d.programme_file = file_list(m.at("programme"), base).front();
  if (!m.has("eps_v")) m.at("eps_v");  // required: the sign is declared, never guessed
  d.eps_v_sign = m.choice("eps_v", "", {"contraction_positive", "dilation_positive"}) == "dilation_positive"
                     ? EpsVSign::dilation_positive
                     : EpsVSign::contraction_positive;
  const JsonNode tests = m.at("tests");
  tests.expect_object();
  for (auto it = tests.json().begin(); it != tests.json().end(); ++it) {
    const JsonNode role(it.value(), tests.child_path(it.key()));
    if (!role.json().is_string() || (role.json() != "train" && role.json() != "validate"))
      role.fail("expected \"train\" or \"validate\"");
    (role.json() == "train" ? d.train : d.validate).push_back(it.key());
  }
  if (d.train.empty()) tests.fail("no test is marked \"train\"");
  const auto measured = read_measured(d.curve_files, d.programme_file, d.eps_v_sign);
  d.data_notes = measured_notes(measured);
  for (auto it = tests.json().begin(); it != tests.json().end(); ++it)
    if (!measured.count(it.key())) throw ConfigError(tests.child_path(it.key()), "no such test in the curve files");

  const JsonNode mo = root.at("model");
  mo.allow_only({"campaign", "campaign_file", "sigma3", "initial_state", "stiffness", "b", "axial_strain", "seed", "fit_seeds",
                 "noise_seeds"});
  if (mo.has("campaign") == mo.has("campaign_file")) mo.fail("give either \"campaign\" or \"campaign_file\"");
  d.campaign = mo.has("campaign") ? mo.at("campaign").json() : read_json_file(file_list(mo.at("campaign_file"), base).front());
  if (d.campaign.is_object() && d.campaign.contains("sweep"))
    mo.fail("the model is one run: it has no sweep (the calibration sets the tests' values itself)");
  try {
    read_run(d.campaign);
  } catch (const ConfigError& e) {
    throw ConfigError("/model/campaign" + e.path, e.detail);
  }
  const JsonNode s3 = mo.at("sigma3");
  for (size_t k = 0; k < s3.expect_array(); ++k) {
    const JsonNode p = s3.at(k);
    if (!p.json().is_string()) p.fail("expected a JSON pointer");
    expect_number_at(p, d.campaign, p.json().get<std::string>());
    d.sigma3_pointers.push_back(p.json().get<std::string>());
  }
  if (d.sigma3_pointers.empty()) s3.fail("expected at least one pointer");
  if (mo.has("initial_state")) {
    const JsonNode is = mo.at("initial_state");
    is.allow_only({"pointer", "from", "data_e_min", "data_e_max", "model_at_loosest", "model_at_densest"});
    d.initial_state.pointer = is.string("pointer");
    expect_number_at(is.at("pointer"), d.campaign, d.initial_state.pointer);
    d.initial_state.from_relative_density = is.choice("from", "e0", {"e0", "relative_density"}) == "relative_density";
    if (d.initial_state.from_relative_density) {
      d.initial_state.data_e_min = is.number_in("data_e_min", 0, 0, 10, true);
      d.initial_state.data_e_max = is.number_in("data_e_max", 0, d.initial_state.data_e_min, 10, true);
      d.initial_state.model_at_loosest = is.number("model_at_loosest");
      d.initial_state.model_at_densest = is.number("model_at_densest");
    }
  }
  if (mo.has("stiffness")) {
    const JsonNode st = mo.at("stiffness");
    st.allow_only({"pointers", "kappa", "d50"});
    const JsonNode ps = st.at("pointers");
    for (size_t k = 0; k < ps.expect_array(); ++k) {
      if (!ps.at(k).json().is_string()) ps.at(k).fail("expected a JSON pointer");
      expect_number_at(ps.at(k), d.campaign, ps.at(k).json().get<std::string>());
      d.stiffness.pointers.push_back(ps.at(k).json().get<std::string>());
    }
    if (d.stiffness.pointers.empty()) ps.fail("expected at least one pointer");
    d.stiffness.kappa = st.number_in("kappa", 0, 0, 1e12, true);
    if (st.has("d50")) {
      d.stiffness.d50 = st.number_in("d50", 0, 0, 1, true, false);
    } else {
      const RunDef r = read_run(d.campaign);
      for (size_t k = 1; k < r.specimen.grading.size() && d.stiffness.d50 == 0; ++k) {
        const auto& [d0, p0] = r.specimen.grading[k - 1];
        const auto& [d1, p1] = r.specimen.grading[k];
        if (p1 >= 50) d.stiffness.d50 = d0 + (p1 > p0 ? (50 - p0) / (p1 - p0) : 1.0) * (d1 - d0);
      }
    }
  }
  read_b_mapping(mo, measured, tests, d);
  if (mo.has("axial_strain")) {
    d.axial_strain_pointer = mo.string("axial_strain");
    expect_number_at(mo.at("axial_strain"), d.campaign, d.axial_strain_pointer);
  }
  d.seed_pointer = mo.string("seed", d.seed_pointer);
  expect_number_at(mo.has("seed") ? mo.at("seed") : mo, d.campaign, d.seed_pointer);
  auto seeds = [&](const char* key, std::vector<long>& out) {
    if (!mo.has(key)) return;
    const JsonNode ns = mo.at(key);
    out.clear();
    for (size_t k = 0; k < ns.expect_array(); ++k) {
      const double v = ns.at(k).as_number();
      if (v != std::floor(v) || v < 0 || v > 4e18) ns.at(k).fail("expected a packing seed (a whole number >= 0)");
      out.push_back(static_cast<long>(v));
    }
    if (out.empty()) ns.fail("expected at least one seed");
  };
  d.fit_seeds = {d.campaign.at(Json::json_pointer(d.seed_pointer)).get<long>()};
  seeds("fit_seeds", d.fit_seeds);
  seeds("noise_seeds", d.noise_seeds);
  for (long a : d.noise_seeds)
    for (long b : d.fit_seeds)
      if (a == b) mo.at("noise_seeds").fail("a noise seed is a fit seed too: the noise needs packings the fit did not see");

  const JsonNode fit = root.at("fit");
  fit.allow_only({"parameters", "objective", "max_axial_strain", "max_evaluations", "algorithm", "tolerance"});
  const JsonNode ps = fit.at("parameters");
  ps.expect_object();
  for (auto it = ps.json().begin(); it != ps.json().end(); ++it) {
    const JsonNode p(it.value(), ps.child_path(it.key()));
    expect_number_at(p, d.campaign, it.key());
    d.declared.push_back(read_parameter(p, it.key(), false, d.campaign));
    note_scales(p, d.declared.back(), d);
  }
  if (d.declared.empty()) ps.fail("expected at least one parameter to fit");
  if (fit.has("objective")) {
    const JsonNode o = fit.at("objective");
    o.allow_only({"stress_ratio", "weights"});
    d.ratio = o.choice("stress_ratio", "sigma1/sigma3", {"sigma1/sigma3", "q/p"}) == "q/p" ? StressRatio::q_over_p
                                                                                        : StressRatio::sigma1_over_sigma3;
    if (o.has("weights")) {
      const JsonNode w = o.at("weights");
      w.allow_only({"stress_ratio", "eps_v"});
      d.weight_ratio = w.number_in("stress_ratio", 1, 0, 1e6);
      d.weight_eps_v = w.number_in("eps_v", 1, 0, 1e6);
      if (d.weight_ratio + d.weight_eps_v <= 0) w.fail("the weights add up to 0");
    }
  }
  d.max_axial_strain = fit.number_in("max_axial_strain", d.max_axial_strain, 0, 1, true);
  d.fit.max_evaluations = static_cast<int>(fit.integer("max_evaluations", d.fit.max_evaluations, 1, 10000));
  d.fit.algorithm = fit.choice("algorithm", d.fit.algorithm, {"bobyqa", "sbplx"});
  d.fit.tolerance = fit.number_in("tolerance", d.fit.tolerance, 0, 1, true);

  if (root.has("effects")) {
    const JsonNode es = root.at("effects");
    es.expect_object();
    for (auto it = es.json().begin(); it != es.json().end(); ++it) {
      const JsonNode e(it.value(), es.child_path(it.key()));
      e.allow_only({"set", "parameters", "replaces", "description"});
      EffectDef ef;
      ef.name = it.key();
      if (ef.name == "none" || ef.name == "unexplained") e.fail("\"none\" and \"unexplained\" are verdicts, not effect names");
      Json model = d.campaign;
      if (e.has("set")) {
        const JsonNode set = e.at("set");
        set.expect_object();
        for (auto s = set.json().begin(); s != set.json().end(); ++s) {
          expect_settable(JsonNode(s.value(), set.child_path(s.key())), model, s.key());
          model[Json::json_pointer(s.key())] = s.value();
        }
        ef.set = set.json();
      }
      if (e.has("parameters")) {
        const JsonNode eps = e.at("parameters");
        eps.expect_object();
        for (auto p = eps.json().begin(); p != eps.json().end(); ++p) {
          const JsonNode pn(p.value(), eps.child_path(p.key()));
          expect_settable(pn, model, p.key());
          ef.parameters.push_back(read_parameter(pn, p.key(), true, model));
          note_scales(pn, ef.parameters.back(), d);
        }
      }
      if (ef.set.empty() && ef.parameters.empty()) e.fail("an effect changes the model: give \"set\" or \"parameters\"");
      if (e.has("replaces")) {
        const JsonNode rs = e.at("replaces");
        const size_t n = rs.expect_array();
        for (size_t k = 0; k < n; ++k) {
          const JsonNode r = rs.at(k);
          if (!r.json().is_string()) r.fail("expected a declared parameter's pointer, a string");
          const std::string pointer = r.json().get<std::string>();
          if (std::none_of(d.declared.begin(), d.declared.end(), [&](const PointerParameter& p) { return p.pointer == pointer; }))
            r.fail("expected a declared parameter's pointer (fit/parameters); " + pointer + " is not one");
          if (ef.replaces_parameter(pointer)) r.fail("names " + pointer + " twice");
          ef.replaces.push_back(pointer);
        }
        if (ef.replaces.size() == d.declared.size())
          rs.fail("replaces every declared parameter: at least one is fitted with the effect");
      }
      for (const PointerParameter& p : d.declared)
        if (!ef.replaces_parameter(p.pointer) && !model.contains(Json::json_pointer(p.pointer)))
          e.fail("its \"set\" removes the declared parameter " + p.pointer + " (name it in \"replaces\" if the effect takes its place)");
      try {
        for (const PointerParameter& p : ef.parameters) model[Json::json_pointer(p.pointer)] = p.probe;
        read_run(model);
      } catch (const ConfigError& err) {
        e.fail("the model with this effect is not a valid run: " + std::string(err.what()));
      }
      d.effects.push_back(std::move(ef));
    }
  }
  d.effect_max_evaluations =
      static_cast<int>(root.integer("effect_max_evaluations", 2 * d.fit.max_evaluations, 1, 10000));
  d.refit_alike = root.boolean("refit_alike", true);
  d.rounds = static_cast<int>(root.integer("rounds", 1, 1, 1000));
  const std::vector<std::string>& names = feature_names();
  if (root.has("features")) {
    d.features.clear();
    const JsonNode fs = root.at("features");
    if (fs.expect_array() == 0) fs.fail("expected at least one feature");
    for (size_t k = 0; k < fs.expect_array(); ++k) {
      const JsonNode f = fs.at(k);
      const auto it = f.json().is_string() ? std::find(names.begin(), names.end(), f.json().get<std::string>()) : names.end();
      if (it == names.end()) {
        std::string list;
        for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
        f.fail("expected one of " + list);
      }
      const int index = static_cast<int>(it - names.begin());
      if (std::find(d.features.begin(), d.features.end(), index) != d.features.end()) f.fail("named twice");
      d.features.push_back(index);
    }
  }
  // every test used must have a curve to compare: three records in the compared range
  for (const auto* role : {&d.train, &d.validate})
    for (const std::string& id : *role) {
      const TriaxialCurve& c = measured.at(id).curve;
      int n = 0;
      for (double e : c.eps_a) n += e >= 0 && e <= d.max_axial_strain;
      if (n < 3)
        throw ConfigError("/measured/tests/" + id, "has " + std::to_string(n) + " record(s) with 0 <= eps_a <= " +
                                                      std::to_string(d.max_axial_strain) + " (fit/max_axial_strain): at least 3 are needed");
      if (c.eps_a.back() < 0.005)
        std::fprintf(stderr, "granlab calibrate: test %s ends at eps_a = %.3g %%: is its eps_a_pct column in percent?\n",
                     id.c_str(), 100 * c.eps_a.back());
    }
  return d;
}

}  // namespace granlab
