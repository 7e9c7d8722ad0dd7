// app/calibrate_report.cpp -- see calibrate_report.hpp.
#include "calibrate_report.hpp"

#include "gnuplot.hpp"
#include "report.hpp"

#include <cctype>
#include <cstdio>
#include <fstream>

namespace granlab {

namespace fs = std::filesystem;

namespace {

// A file stem for a test: its name with anything but letters, digits, '-' and '_' as '_'.
std::string stem_of(const std::string& name) {
  std::string s = "test_" + name;
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) c = '_';
  return s;
}

std::string num(const Json& v, const char* f = "%.4g") {
  if (!v.is_number() || !std::isfinite(v.get<double>())) return "-";  // null, or NaN before the JSON is written
  char b[48];
  std::snprintf(b, sizeof b, f, v.get<double>());
  return b;
}

// A fitted parameter's range within the noise (calibration.json's "within_noise"), with
// an open side marked; - where none was read.
std::string noise_range(const Json& g) {
  if (!g.is_object() || !g.contains("low")) return "-";
  std::string apart;
  for (const char* k : {"told_apart_below", "told_apart_above"})
    if (g.contains(k) && g[k].is_number()) apart += (apart.empty() ? "" : ", ") + num(g[k]);
  return std::string(g.value("low_bounded", true) ? "" : "&le; ") + num(g["low"]) + " to " +
         (g.value("high_bounded", true) ? "" : "&ge; ") + num(g["high"]) + (apart.empty() ? "" : " (told apart: " + apart + ")");
}

// A test's curves as columns: eps_a (%), ratio, eps_v (%), one file per curve.
void write_curve(const fs::path& file, const TriaxialCurve& c, StressRatio ratio, double max_strain) {
  std::ofstream out(file);
  out << "# eps_a_pct stress_ratio eps_v_pct (dilation positive)\n";
  for (size_t i = 0; i < c.size(); ++i)
    if (c.eps_a[i] <= max_strain * 1.0001)
      out << 100 * c.eps_a[i] << ' ' << stress_ratio(c, i, ratio) << ' ' << 100 * c.eps_v[i] << '\n';
  if (c.size() == 0) out << "NaN NaN NaN\n";
}

void plot_test(const fs::path& plots, const std::string& name, const CalibrationCurveSet& s, StressRatio ratio,
               double max_strain, const std::string& after) {
  const std::string stem = stem_of(name);
  write_curve(plots / (stem + "_measured.dat"), s.measured, ratio, max_strain);
  write_curve(plots / (stem + "_before.dat"), s.before, ratio, max_strain);
  write_curve(plots / (stem + "_after.dat"), s.after, ratio, max_strain);
  const std::string rl = ratio == StressRatio::q_over_p ? "q / p" : "sigma1 / sigma3";
  std::ofstream gp(plots / (stem + ".gp"));
  gp << "set terminal pngcairo size 1200,500 noenhanced\nset output " << gnuplot_quoted(stem + ".png") << "\n"
     << "set multiplot layout 1,2 title " << gnuplot_quoted(name + (s.train ? " (train)" : " (validate)")) << "\n"
     << "set grid\nset key bottom right\nset xlabel 'eps_a (%)'\nset ylabel " << gnuplot_quoted(rl) << "\n"
     << "plot " << gnuplot_quoted(stem + "_measured.dat") << " using 1:2 with points pt 7 ps 0.6 lc rgb '#000000' title 'measured', "
     << gnuplot_quoted(stem + "_before.dat") << " using 1:2 with lines lw 2 lc rgb '#d95f02' title 'declared model', "
     << gnuplot_quoted(stem + "_after.dat") << " using 1:2 with lines lw 2 lc rgb '#1b9e77' title " << gnuplot_quoted(after) << "\n"
     << "set ylabel 'eps_v (%), dilation positive'\nset key top left\n"
     << "plot " << gnuplot_quoted(stem + "_measured.dat") << " using 1:3 with points pt 7 ps 0.6 lc rgb '#000000' title 'measured', "
     << gnuplot_quoted(stem + "_before.dat") << " using 1:3 with lines lw 2 lc rgb '#d95f02' title 'declared model', "
     << gnuplot_quoted(stem + "_after.dat") << " using 1:3 with lines lw 2 lc rgb '#1b9e77' title " << gnuplot_quoted(after) << "\n"
     << "unset multiplot\n";
  gp.close();
  if (!run_gnuplot(plots, stem + ".gp")) std::fprintf(stderr, "granlab calibrate: gnuplot failed on %s.gp\n", stem.c_str());
}

// A round's trace: the verdict, the ranking, the refits and what stays beyond the noise.
void write_trace(std::ostream& h, const Json& t, const std::string& title) {
  h << "<h2>" << title << html_escaped(t.value("verdict", "?")) << "</h2>\n<p>Residual in noise units: mean r^2 "
    << num(t["chi2_mean"], "%.2f") << ", max |r| " << num(t["max_abs"], "%.2f") << " ("
    << (t.value("beyond_noise", false) ? "beyond" : "within") << " the seed-to-seed noise); a refit of the fitted "
    << "parameters could take " << num(t["declared_explained"], "%.2f") << " of it.</p>\n";
  if (t.value("found_by_projection", false))
    h << "<p>Within the noise as a whole, but a candidate's columns gather a significant part of it: that candidate "
         "is refitted, and named only if the refit's gain is beyond the seeds' scatter.</p>\n";
  if (t.value("found_by_refit", false))
    h << "<p>Beyond the noise, and no candidate clears the significance bar: the top one explains more than its own "
         "uncertainty, so it is refitted all the same, and named only if the refit's gain is beyond the seeds' scatter.</p>\n";
  h << "<table><tr><th>effect</th><th>explained</th><th>uncertainty</th><th>chi2 reduction</th><th>significant</th></tr>\n";
  for (const Json& s : t["ranking"])
    h << "<tr><td>" << html_escaped(s.value("effect", "")) << "</td><td>" << num(s["explained"], "%.3f") << "</td><td>"
      << num(s["uncertainty"], "%.3f") << "</td><td>" << num(s["chi2_reduction"], "%.1f") << "</td><td>"
      << (s.value("significant", false) ? "yes" : "no") << "</td></tr>\n";
  h << "</table>\n";
  if (t.contains("alike_to_the_top") && !t["alike_to_the_top"].empty()) {
    h << "<p>Not told apart from the top candidate by these data (explained within twice the uncertainty of the "
         "difference): ";
    for (const Json& x : t["alike_to_the_top"]) h << html_escaped(x.get<std::string>()) << "; ";
    h << "</p>\n";
  }
  if (t.value("decided_by", "") == "refit") {
    h << "<p>Refitted with each of them (train error after the refit): ";
    for (const Json& x : t["refits"]) h << html_escaped(x.value("effect", "")) << " " << num(x["train_error"], "%.4f") << "; ";
    if (t.value("refit_lowered_error", true) && t.contains("refit_choice") && t["refit_choice"].is_object()) {
      const Json& c = t["refit_choice"];
      h << "each refit that lowered the fitted model's train error was run on " << c["seeds"].size()
        << " packing seeds; " << html_escaped(c.value("rule", ""));
      const Json& margin = c["margin_to_projection_top"];
      if (!margin.is_number() || margin.get<double>() != 0.0)
        h << " (mean margin " << num(c["margin_to_projection_top"], "%.4f") << ", its standard error "
          << num(c["margin_noise"], "%.4f") << ")";
      h << ": " << html_escaped(t.value("verdict", "?"))
        << " (the projection's top: " << html_escaped(t.value("projection_top", "?")) << ").";
      if (!c.value("told_apart", true)) {
        h << " <b>Not told apart</b> from ";
        for (const Json& x : c["not_told_from"]) h << html_escaped(x.get<std::string>()) << "; ";
        h << "their refits' errors differ within the seeds' scatter: more packing seeds, a larger specimen or another "
             "test path would tell.";
      }
      h << "</p>\n";
    } else if (t.value("refit_lowered_error", true))
      h << "the one that lowered the fitted model's train error: " << html_escaped(t.value("verdict", "?"))
        << " (the projection's top: " << html_escaped(t.value("projection_top", "?")) << ").</p>\n";
    else
      h << "none lowered the fitted model's train error, so no effect is named (the projection's top: "
        << html_escaped(t.value("projection_top", "?")) << ").</p>\n";
  }
  const Json& g = t.value("gain_over_seeds", Json(nullptr));
  if (g.is_object()) {
    const bool beyond = g.value("beyond_noise", true);
    h << "<p>" << (beyond ? "The refit's gain is beyond the seeds' scatter" : "The refit lowered the train error, but not beyond the seeds' scatter")
      << ": its gain (" << html_escaped(g.value("test", "per seed")) << ") is " << num(g["margin"], "%.4f")
      << ", its standard error " << num(g["margin_noise"], "%.4f") << " (twice that is needed)";
    const Json& held = g.value("held_out", Json(nullptr));
    if (held.is_object())
      h << "; on the held-out seeds' mean curve the train tests' error goes " << num(held["error_before"], "%.4f") << " -> "
        << num(held["error_after"], "%.4f") << " (packings neither fit saw)";
    h << (beyond ? ".</p>\n" : ", so no effect is named.</p>\n");
  }
  const Json& after = t.value("residual_after", Json(nullptr));
  if (after.is_object()) {
    const bool beyond = after.value("beyond_noise", false);
    h << "<p>With " << html_escaped(t.value("verdict", "?")) << " refitted, the residual is " << (beyond ? "<b>beyond</b>" : "within")
      << " the noise (mean r^2 " << num(after["chi2_mean"], "%.2f") << ", max |r| " << num(after["max_abs"], "%.2f") << ")";
    if (!after.value("remaining", Json::array()).empty()) {
      h << "; beyond 3 noise units: ";
      const char* sep = "";
      for (const Json& x : after["remaining"]) h << sep << html_escaped(x.get<std::string>()), sep = "; ";
    }
    h << (beyond ? ". The named effect takes part of the residual, not all of it: what is left is another effect, among "
                   "the candidates left (another round) or not among them."
                 : ".")
      << "</p>\n";
  }
  if (!t["remaining"].empty()) {
    h << "<p>Beyond 3 noise units: ";
    for (const Json& x : t["remaining"]) h << html_escaped(x.get<std::string>()) << "; ";
    h << "</p>\n";
  }
}

}  // namespace

void write_calibration_report(const fs::path& dir, const Json& r, const CalibrationCurves& curves, StressRatio ratio,
                              double max_strain, bool plots) {
  const fs::path pd = dir / "plots";
  fs::create_directories(pd);
  std::ofstream h(dir / "report.html.tmp");
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>granlab calibration</title>\n<style>body{font-family:"
       "sans-serif;margin:2em} table{border-collapse:collapse;margin:1em 0} td,th{border:1px solid #999;padding:3px 8px;"
       "text-align:right} img{max-width:100%}</style></head><body>\n<h1>granlab calibration</h1>\n";
  h << "<p>" << html_escaped(r.value("calibration_file", "")) << "</p>\n";
  const Json& rounds = r.value("rounds", Json::array());
  write_trace(h, r["trace"], rounds.size() > 1 ? "Round 1, the declared model: " : "Verdict: ");
  for (size_t k = 1; k < rounds.size(); ++k) {
    std::string with;
    for (const Json& e : rounds[k]["with"]) with += (with.empty() ? "" : " and ") + html_escaped(e.get<std::string>());
    write_trace(h, rounds[k]["trace"], "Round " + std::to_string(k + 1) + ", the model with " + with + ": ");
  }
  if (rounds.size() > 1) {
    h << "<p>The rounds ended: " << html_escaped(r.value("stopped", "")) << ".</p>\n<table><tr><th>round</th><th>verdict</th>"
         "<th>train error before</th><th>after</th><th>validate error before</th><th>after</th></tr>\n";
    for (const Json& x : rounds)
      h << "<tr><td>" << x["round"].get<int>() << "</td><td>" << html_escaped(x.value("verdict", "")) << "</td><td>"
        << num(x["train_error"]["before"]) << "</td><td>" << num(x["train_error"]["after"]) << "</td><td>"
        << num(x["validate_error"]["before"]) << "</td><td>" << num(x["validate_error"]["after"]) << "</td></tr>\n";
    h << "</table>\n";
  }
  h << "<h2>Stress-ratio RMS error (normalised by the measured range)</h2>\n<table><tr><th></th><th>before</th><th>after</th></tr>\n";
  for (const char* set : {"train", "validate"})
    h << "<tr><td>" << set << "</td><td>" << num(r["stress_ratio_rms"][set]["before"]) << "</td><td>"
      << num(r["stress_ratio_rms"][set]["after"]) << "</td></tr>\n";
  h << "</table>\n<h2>Fitted parameters</h2>\n<p>The uncertainty is one standard deviation from the features' "
       "slopes at the fitted point; the range is that of the fit's evaluations whose features are within two noise "
       "units of the fitted point's (chi2 + 4, or more where chi2's own scatter over the seeds is larger), open (&le;, &ge;) where no evaluation beyond it was told apart; the nearest evaluations told apart in brackets (the range's true ends lie between).</p>\n"
       "<table><tr><th>declared</th><th>value</th><th>uncertainty</th><th>range within the noise</th></tr>\n";
  for (const auto& [k, v] : r["declared"]["parameters"].items())
    h << "<tr><td>" << html_escaped(k) << "</td><td>" << num(v["value"]) << "</td><td>" << num(v["uncertainty"]) << "</td><td>"
      << noise_range(v.value("within_noise", Json())) << "</td></tr>\n";
  h << "</table>\n";
  if (r["after"].is_object()) {
    std::string with;
    for (const Json& e : r.value("verdicts", Json::array({r["after"].value("effect", "")})))
      with += (with.empty() ? "" : " and ") + html_escaped(e.get<std::string>());
    h << "<table><tr><th>with " << with << "</th><th>value</th><th>uncertainty</th><th>range within the noise</th></tr>\n";
    const Json& u = r["after"].value("uncertainty", Json::object());
    const Json& g = r["after"].value("within_noise", Json::object());
    for (const auto& [k, v] : r["after"]["parameters"].items())
      h << "<tr><td>" << html_escaped(k) << "</td><td>" << num(v) << "</td><td>" << (u.contains(k) ? num(u[k]) : "-")
        << "</td><td>" << noise_range(g.value(k, Json())) << "</td></tr>\n";
    h << "</table>\n";
  }
  // each test on the model: the dimensionless groups the mapping keeps, the state reached
  h << "<h2>The tests on the model</h2>\n<p>" << html_escaped(r.value("mapping_note", "")) << " (the declared model's runs"
    << ", the first fit seed).</p>\n<table><tr><th>test</th><th>role</th><th>sigma3 (kPa)</th><th>e0 measured</th>"
       "<th>e0 model</th><th>Dr measured</th><th>Dr model</th><th>kappa</th><th>I</th><th>wave transit (%)</th></tr>\n";
  const Json mapping = r.value("mapping", Json::object());
  for (const auto& [test, m] : mapping.items())
    h << "<tr><td>" << html_escaped(test) << "</td><td>" << html_escaped(m.value("role", "")) << "</td><td>"
      << num(m["sigma3_Pa"].is_number() ? Json(m["sigma3_Pa"].get<double>() / 1e3) : Json(nullptr)) << "</td><td>"
      << num(m["e0_measured"]) << "</td><td>" << num(m["e0_model"]) << "</td><td>" << num(m["relative_density_measured"])
      << "</td><td>" << num(m["relative_density_model"]) << "</td><td>" << num(m["kappa"], "%.3g") << "</td><td>"
      << num(m["inertial_number"], "%.2g") << "</td><td>"
      << num(m.contains("wave_transit_strain") && m["wave_transit_strain"].is_number() ? Json(100 * m["wave_transit_strain"].get<double>()) : Json(nullptr), "%.2g")
      << "</td></tr>\n";
  h << "</table>\n";
  // what the data and the mapping leave the user to know (rows left out, readings within
  // the model's start transient)
  const Json notes = r.value("data_notes", Json::array());
  if (!notes.empty()) {
    h << "<ul>\n";
    for (const Json& n : notes) h << "<li>" << html_escaped(n.get<std::string>()) << "</li>\n";
    h << "</ul>\n";
  }
  h << "<h2>Feature residuals (measured - model; train tests)</h2>\n<table><tr><th>test</th>";
  const Json& first_test = r["features"].empty() ? Json::object() : r["features"].begin().value();
  for (const std::string& f : feature_names()) {
    const bool traced = !first_test.contains(f) || first_test[f].value("traced", true);
    h << "<th>" << html_escaped(f) << (traced ? "" : " (not traced)") << "</th>";
  }
  h << "</tr>\n";
  for (const auto& [test, fs_] : r["features"].items()) {
    h << "<tr><td>" << html_escaped(test) << "</td>";
    for (const std::string& f : feature_names())
      h << "<td>" << num(fs_[f]["residual"]) << " (" << num(fs_[f]["in_noise_units"], "%.1f") << ")</td>";
    h << "</tr>\n";
  }
  h << "</table>\n<p>In brackets: in units of the seed-to-seed noise.</p>\n<h2>Curves</h2>\n";
  for (const auto& [name, s] : curves) {
    if (plots)
      plot_test(pd, name, s, ratio, max_strain,
                r.value("verdicts", Json::array()).size() > 1 ? "with the traced effects" : "with the traced effect");
    const std::string stem = stem_of(name);
    h << "<h3>" << html_escaped(name) << (s.train ? " (train)" : " (validate)") << "</h3>\n<img src=\"plots/" << stem
      << ".png\" alt=\"" << html_escaped(name) << "\">\n";
  }
  h << "</body></html>\n";
  h.close();
  fs::rename(dir / "report.html.tmp", dir / "report.html");
}

}  // namespace granlab
