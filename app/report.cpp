// app/report.cpp -- see report.hpp.
#include "report.hpp"

#include "gnuplot.hpp"
#include "output_folder.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

namespace granlab {
namespace fs = std::filesystem;

namespace {

struct RunInfo {
  fs::path dir;
  std::string name;
  Json summary, config, band;
  std::map<std::string, int> columns;   // macro.csv header
  std::vector<std::vector<std::string>> shear_rows;
};

bool complete_run(const fs::path& d) { return fs::exists(d / "summary.json") && fs::exists(d / "results.h5"); }

void read_macro(RunInfo& r) {
  std::ifstream in(r.dir / "macro.csv");
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (header) {
      for (size_t k = 0; k < cells.size(); ++k) r.columns[cells[k]] = static_cast<int>(k);
      header = false;
    } else if (cells.size() > 2 && cells[2].rfind("shear", 0) == 0) {
      r.shear_rows.push_back(std::move(cells));
    }
  }
}

std::string fmt(const Json& v, const char* f = "%.1f") {
  if (!v.is_number()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v.get<double>());
  return buf;
}

// The shear stage, the confining stress and the shapes of a run's config.
const Json* shear_stage(const Json& config) {
  if (!config.contains("stages")) return nullptr;
  for (const Json& s : config["stages"])
    if (s.value("type", "") == "shear") return &s;
  return nullptr;
}

double confining_stress(const Json& config) {
  double stress = NAN;
  if (config.contains("stages"))
    for (const Json& s : config["stages"])
      if (s.contains("stress") && s["stress"].is_number()) stress = s["stress"];
  return stress;
}

// "walls" or "membrane": what held sigma3 while shearing (the shear stage's sigma3_boundary),
// with "+ sigma2 membrane" where a membrane held the sigma2 faces as well.
std::string sigma3_faces(const Json& config) {
  const Json* s = shear_stage(config);
  if (!s) return "-";
  const std::string faces = s->value("sigma3_boundary", std::string("walls"));
  return s->value("sigma2_boundary", std::string("walls")) == "membrane" ? faces + " + sigma2 membrane" : faces;
}

// The grains' rolling friction mu_r (engine/material.hpp; 0: no rolling resistance).
std::string rolling_friction(const Json& config) {
  if (!config.contains("material") || !config["material"].is_object()) return "-";
  const Json& m = config["material"];
  return m.contains("rolling_friction") ? fmt(m["rolling_friction"], "%.2g") : "0";
}

std::string shapes(const Json& config) {
  std::vector<std::string> names;
  if (!config.contains("specimen")) return "-";
  const Json& sp = config["specimen"];
  if (sp.contains("mix")) {
    for (const Json& m : sp["mix"]) names.push_back(m.value("template", std::string("?")));
  } else if (sp.contains("templates")) {
    for (auto it = sp["templates"].begin(); it != sp["templates"].end(); ++it) names.push_back(it.key());
  }
  std::string out;
  for (const std::string& n : names) {
    if (!out.empty()) out.push_back('+');
    out.append(n);
  }
  return out.empty() ? "-" : out;
}

std::string target_b(const Json& config) {
  const Json* s = shear_stage(config);
  if (!s) return "-";
  const std::string path = s->value("path", std::string("?"));
  if (s->contains("b")) return fmt((*s)["b"], "%.2f");
  if (path == "triaxial_compression") return "0";
  if (path == "triaxial_extension") return "1";
  return path;
}

void plot_curves(const fs::path& dir, const std::vector<RunInfo>& runs) {
  const fs::path plots = dir / "plots";
  fs::create_directories(plots);
  const struct {
    const char* column;
    const char* label;
    const char* file;
  } curves[] = {{"sin_phi", "sin(phi_mob) = (s1 - s3)/(s1 + s3)", "sin_phi"},
                {"eps_v", "eps_v = (V - V0)/V0, dilation positive", "eps_v"},
                {"b", "b = (s2 - s3)/(s1 - s3)", "b"},
                {"Zm", "Zm (Thornton 2000)", "Zm"},
                {"Iuf", "Iuf (Ng 2006)", "Iuf"}};
  for (const RunInfo& r : runs) {
    std::ofstream dat(plots / (r.name + ".dat"));
    dat << "# eps1";
    for (const auto& c : curves) dat << ' ' << c.column;
    dat << "  (shearing rows of " << (r.dir / "macro.csv").string() << ")\n";
    for (const auto& row : r.shear_rows) {
      dat << row[r.columns.at("eps1")];
      for (const auto& c : curves) dat << ' ' << (r.columns.count(c.column) ? row[r.columns.at(c.column)] : "NaN");
      dat << '\n';
    }
  }
  int col = 2;
  for (const auto& c : curves) {
    const fs::path gp = plots / (std::string(c.file) + ".gp");
    std::ofstream g(gp);
    g << "set terminal pngcairo size 900,600 noenhanced\nset output '" << c.file << ".png'\n"
      << "set key outside right\nset grid\nset xlabel 'axial strain eps1'\nset ylabel '" << c.label << "'\nplot ";
    for (size_t k = 0; k < runs.size(); ++k)
      g << (k ? ", " : "") << gnuplot_quoted(runs[k].name + ".dat") << " using 1:" << col << " with lines lw 2 title "
        << gnuplot_quoted(runs[k].name);
    g << '\n';
    g.close();
    if (!run_gnuplot(plots, gp.filename().string())) std::fprintf(stderr, "granlab report: gnuplot failed on %s\n", gp.c_str());
    ++col;
  }
}

struct Row {
  std::vector<std::string> cells;
};

const std::vector<std::string>& table_header() {
  static const std::vector<std::string> h = {
      "run", "b target", "b measured", "sigma3 (kPa)", "sigma3 faces", "shape", "mu_r", "e0", "phi_max (deg)", "psi_max (deg)",
      "band angle (deg)", "slab (d50)", "FWHM (d50)", "confidence", "pattern", "Zm end", "Mohr-Coulomb", "Roscoe", "Arthur"};
  return h;
}

// The band a row shows: the chosen one when detected, else the X1-X3 view's weak band.
const Json& shown_band(const Json& band_json) {
  static const Json none = nullptr;
  if (!band_json.is_object()) return none;
  if (band_json.contains("band") && !band_json["band"].is_null()) return band_json["band"];
  const Json& v = band_json["views"]["X1-X3"];
  return v.value("status", "") == "weak" ? v : none;
}

std::string band_angle(const Json& band_json) {
  const Json& b = shown_band(band_json);
  if (b.is_null()) return "none";
  char buf[128];
  const bool weak = b.value("status", "") == "weak";
  // with the 5-95 % range over half-samples when the band came from a view
  char range[48] = "";
  if (b.contains("inclination_range_deg") && b["inclination_range_deg"].is_array())
    std::snprintf(range, sizeof range, " [%.0f-%.0f]", b["inclination_range_deg"][0].get<double>(),
                  b["inclination_range_deg"][1].get<double>());
  std::snprintf(buf, sizeof buf, "%.1f%s (%s%s)", b["inclination_deg"].get<double>(), range,
                weak ? "X1-X3" : b["from"].get<std::string>().c_str(), weak ? ", weak" : "");
  return buf;
}

// The pattern, flagged where the specimen is thinner across X2 than its band is wide
// (analysis/band.hpp): a prism there is the specimen's shape, not a finding.
std::string pattern_cell(const Json& band_json) {
  if (!band_json.is_object()) return "-";
  const std::string p = band_json.value("pattern", std::string("-"));
  return p == "prism" && !band_json.value("pattern_testable", true) ? p + " (X2 thinner than the band)" : p;
}

Row table_row(const RunInfo& r) {
  const Json& s = r.summary;
  const Json& b = r.band;
  const Json& shown = shown_band(b);
  const Json& th = b.contains("theory") ? b["theory"] : Json(nullptr);
  auto get = [](const Json& j, const char* k) { return j.is_object() && j.contains(k) ? j[k] : Json(nullptr); };
  std::string zm = "-";
  if (!r.shear_rows.empty() && r.columns.count("Zm")) zm = fmt(std::stod(r.shear_rows.back()[r.columns.at("Zm")]), "%.2f");
  const double sigma3 = confining_stress(r.config);
  return {{r.name, target_b(r.config), fmt(get(s, "mean_b"), "%.3f"),
           std::isnan(sigma3) ? "-" : fmt(sigma3 / 1e3, "%.0f"), sigma3_faces(r.config), shapes(r.config),
           rolling_friction(r.config), fmt(get(s, "e0"), "%.3f"),
           fmt(get(s, "phi_max_deg")), fmt(get(s, "psi_max_deg")),
           band_angle(b), fmt(get(shown, "thickness_d50")), fmt(get(shown, "width_fwhm_d50")), fmt(get(shown, "confidence"), "%.3f"),
           pattern_cell(b), zm, fmt(get(th, "mohr_coulomb_deg")),
           fmt(get(th, "roscoe_deg")), fmt(get(th, "arthur_deg"))}};
}

}  // namespace

std::string html_escaped(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

int write_report(const std::string& dir_name, const ReportOptions& opt) {
  const fs::path dir(dir_name);
  if (!written_by_granlab(dir))
    throw ConfigError(dir_name, "was not written by granlab (no " + std::string(kMarkerFile) +
                                    " marker): the report goes only into a campaign or run folder granlab wrote");
  std::vector<fs::path> run_dirs;
  if (complete_run(dir)) {
    run_dirs.push_back(dir);
  } else if (fs::is_directory(dir)) {
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_directory() && complete_run(e.path())) run_dirs.push_back(e.path());
  }
  std::sort(run_dirs.begin(), run_dirs.end());
  if (run_dirs.empty()) throw ConfigError(dir_name, "holds no complete run (summary.json and results.h5)");

  std::vector<RunInfo> runs;
  for (const fs::path& d : run_dirs) {
    RunInfo r;
    r.dir = d;
    r.name = d.filename().string();
    r.summary = read_json_file((d / "summary.json").string());
    if (fs::exists(d / "config.json")) r.config = read_json_file((d / "config.json").string());
    read_macro(r);
    const fs::path band_json = d / "band" / "band.json";
    bool fresh = fs::exists(band_json) && fs::last_write_time(band_json) >= fs::last_write_time(d / "results.h5");
    if (fresh) {
      // one written by another version of the detection, or by its plain search, is
      // not the report's reading either
      r.band = read_json_file(band_json.string());
      fresh = r.band.value("detector", 1) == kBandDetectorVersion && r.band.value("height_profile_removed", false);
    }
    if (opt.redo_bands || !fresh) {
      r.band = Json();
      BandToolOptions b;
      b.plots = opt.plots;
      b.since = opt.band_since;
      try {
        r.band = run_band_analysis(d.string(), (d / "band").string(), b);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "granlab report: no band analysis for %s: %s\n", r.name.c_str(), e.what());
      }
    }
    runs.push_back(std::move(r));
  }
  if (opt.plots) plot_curves(dir, runs);

  // the page, in Markdown and in HTML
  const std::string title = html_escaped(output_path(dir_name).filename().string());
  std::ofstream md(dir / "report.md");
  std::ofstream html(dir / "report.html");
  md << "# granlab report: " << title << "\n\n"
     << runs.size() << " run(s). Band: the X1-X3 view's band when one is found, else the 3D plane (band.json per run); "
     << "a weak band (beyond chance, z >= 5, but explaining less than 5 % of the rotation-rank variance) is marked weak; "
     << "angles to the sigma3 (X3) direction, with [the 5-95 % range of the angle over random halves of the grains]. "
     << "Theory: Mohr-Coulomb 45 + phi/2, Roscoe 45 + psi/2, Arthur 45 + (phi + psi)/4 "
     << "from phi_max and psi_max.\n\n|";
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>granlab report: " << title
       << "</title>\n<style>body{font-family:sans-serif;margin:2em} table{border-collapse:collapse} "
          "td,th{border:1px solid #999;padding:3px 8px;text-align:right} img{max-width:48%;margin:4px}</style></head>"
          "<body>\n<h1>granlab report: "
       << title << "</h1>\n<p>" << runs.size()
       << " run(s). Band: the X1-X3 view's band when one is found, else the 3D plane; angles to the sigma3 (X3) "
          "direction, with [the 5-95 % range of the angle over random halves of the grains]. Theory: Mohr-Coulomb 45 + phi/2, Roscoe 45 + psi/2, Arthur 45 + (phi + psi)/4.</p>\n<table><tr>";
  for (const std::string& h : table_header()) md << ' ' << h << " |", html << "<th>" << h << "</th>";
  md << "\n|";
  for (size_t k = 0; k < table_header().size(); ++k) md << "---|";
  md << '\n';
  html << "</tr>\n";
  for (const RunInfo& r : runs) {
    const Row row = table_row(r);
    md << '|';
    html << "<tr>";
    for (const std::string& c : row.cells) md << ' ' << c << " |", html << "<td>" << html_escaped(c) << "</td>";
    md << '\n';
    html << "</tr>\n";
  }
  html << "</table>\n";
  if (opt.plots) {
    md << "\n## Curves\n\n";
    html << "<h2>Curves</h2>\n";
    for (const char* f : {"sin_phi", "eps_v", "b", "Zm", "Iuf"}) {
      md << "![" << f << "](plots/" << f << ".png)\n";
      html << "<img src=\"plots/" << f << ".png\" alt=\"" << f << "\">\n";
    }
    md << "\n## Rotation maps (X1-X3 view)\n\n";
    html << "<h2>Rotation maps (X1-X3 view)</h2>\n";
    for (const RunInfo& r : runs) {
      const fs::path img = fs::relative(r.dir / "band" / "rotation_X1-X3.png", dir);
      if (!fs::exists(dir / img)) continue;
      md << "![" << r.name << "](" << img.string() << ")\n";
      html << "<img src=\"" << html_escaped(img.string()) << "\" alt=\"" << html_escaped(r.name) << "\">\n";
    }
  }
  html << "</body></html>\n";
  return static_cast<int>(runs.size());
}

}  // namespace granlab
