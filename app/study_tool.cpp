// app/study_tool.cpp -- see study_tool.hpp.
#include "study_tool.hpp"

#include "../analysis/failure_criteria.hpp"
#include "../analysis/shape.hpp"
#include "../calibrate/features.hpp"
#include "config/run_config.hpp"
#include "gnuplot.hpp"
#include "output_folder.hpp"
#include "report.hpp"
#include "study_stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

namespace granlab {

using namespace study;

namespace {

constexpr double kDeg = 180 / std::numbers::pi;
const char* const kCampaigns[] = {"b_sweep", "plane_strain", "shapes", "confinement", "constant_volume"};

// The shearing rows of a run's macro.csv, by column.
using Columns = std::map<std::string, std::vector<double>>;

Columns read_shear_rows(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::vector<std::string> names;
  Columns out;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (names.empty()) {
      names = cells;
      continue;
    }
    if (cells.size() != names.size() || cells[2].rfind("shear", 0) != 0) continue;
    for (size_t k = 0; k < cells.size(); ++k)
      if (k != 2) out[names[k]].push_back(std::strtod(cells[k].c_str(), nullptr));
  }
  return out;
}

struct StudyRun {
  std::string campaign, name;
  Json config, summary, band;
  Columns rows;
  double b_target = NAN, sigma3 = NAN, sphericity = NAN;
  uint64_t packing_seed = 0;
  std::string shape;
  bool detected = false;
  double band_deg = NAN;
  std::string pattern = "none";
  // whether the band's record says the specimen can show a pyramid (analysis/band.hpp:
  // X2 spans at least the X1-X3 band's width); records from before it say nothing
  std::optional<bool> pattern_testable;
  double x2_span_d50 = NAN;

  double get(const char* key) const {
    return summary.contains(key) && summary[key].is_number() ? summary[key].get<double>() : NAN;
  }
  double last(const char* column) const {
    const auto it = rows.find(column);
    return it == rows.end() || it->second.empty() ? NAN : it->second.back();
  }
  // phi_mob at the end of shearing, deg
  double phi_end() const { return std::asin(std::clamp(last("sin_phi"), -1.0, 1.0)) * kDeg; }
  // phi_mob (deg) averaged over a window of `window` axial strain centred on each record
  // row whose window lies inside the shearing: the largest such mean (a peak read through
  // the curve's fluctuations), and the RMS of phi_mob about those means (how large the
  // fluctuations are). NaN without the rows or a window inside them.
  struct Smoothed {
    double peak = NAN, fluctuation = NAN;
  };
  Smoothed smoothed(double window) const {
    Smoothed out;
    const auto e = rows.find("eps1"), sp = rows.find("sin_phi");
    if (e == rows.end() || sp == rows.end() || e->second.size() != sp->second.size() || e->second.empty()) return out;
    const std::vector<double>& x = e->second;
    std::vector<double> phi(x.size());
    for (size_t i = 0; i < x.size(); ++i) phi[i] = std::asin(std::clamp(sp->second[i], -1.0, 1.0)) * kDeg;
    double ss = 0;
    int n = 0;
    for (size_t i = 0; i < x.size(); ++i) {
      if (x[i] - window / 2 < x.front() || x[i] + window / 2 > x.back()) continue;
      double sum = 0;
      int m = 0;
      for (size_t j = 0; j < x.size(); ++j)
        if (std::abs(x[j] - x[i]) <= window / 2) sum += phi[j], ++m;
      const double mean = sum / m;
      out.peak = std::isfinite(out.peak) ? std::max(out.peak, mean) : mean;
      ss += (phi[i] - mean) * (phi[i] - mean), ++n;
    }
    if (n > 0) out.fluctuation = std::sqrt(ss / n);
    return out;
  }
  double ratio(const char* measure) const {
    if (!detected || !band.contains("inside_outside")) return NAN;
    const Json& io = band["inside_outside"];
    return io.contains(measure) && io[measure].contains("ratio") && io[measure]["ratio"].is_number()
               ? io[measure]["ratio"].get<double>()
               : NAN;
  }
};

// What a run's config says of its factors (typed, through the run reader).
void read_factors(StudyRun& r, const Json& config) {
  const RunDef def = read_run(config);
  for (const StageDef& s : def.stages) {
    if (const auto* c = std::get_if<ConsolidationDef>(&s)) r.sigma3 = c->stress;
    if (const auto* sh = std::get_if<ShearDef>(&s)) {
      if (sh->sigma3) r.sigma3 = *sh->sigma3;
      if (sh->true_triaxial()) r.b_target = sh->b_target();
    }
  }
  const SpecimenDef& sp = def.specimen;
  r.packing_seed = sp.seed;
  std::string name = sp.templates.empty() ? "" : sp.templates.front().first;
  double most = -1;
  for (const TemplateShare& m : sp.mix)
    if (m.fraction > most) most = m.fraction, name = m.name;
  for (const auto& [n, t] : sp.templates)
    if (n == name) {
      r.sphericity = shape_indices(t.spheres).sphericity;
    }
  r.shape = name;
}

void read_band(StudyRun& r) {
  const Json& b = r.band;
  if (!b.is_object()) return;
  r.pattern = b.value("pattern", std::string("none"));
  if (b.contains("pattern_testable") && b["pattern_testable"].is_boolean()) r.pattern_testable = b["pattern_testable"].get<bool>();
  if (b.contains("extent_d50") && b["extent_d50"].is_array() && b["extent_d50"].size() == 3 && b["extent_d50"][1].is_number())
    r.x2_span_d50 = b["extent_d50"][1].get<double>();
  if (b.contains("band") && b["band"].is_object() && b["band"].value("status", "") == "detected") {
    r.detected = true;
    r.band_deg = b["band"]["inclination_deg"].get<double>();
  }
}

// A run's record: what the study reads of it (its config, summary, band and the
// shearing rows of kRecordColumns, at most kRecordRows of them: every k-th and the last),
// one JSON file that outlives the run folder's machine.
constexpr const char* kRecordFormat = "granlab study record 1";
const char* const kRecordColumns[] = {"eps1", "sin_phi", "eps_v", "b", "Zm"};
constexpr size_t kRecordRows = 600;

// A run's shearing rows as its record keeps them: the columns of kRecordColumns, every
// k-th row and the last, at most kRecordRows (a record's own rows are kept whole). A run
// folder's rows are read through it too, so that the study reads the same rows from a
// run folder as from its record.
Columns record_rows(const Columns& all) {
  Columns rows;
  const auto e = all.find("eps1");
  const size_t n = e == all.end() ? 0 : e->second.size();
  const size_t every = std::max<size_t>(1, (n + kRecordRows - 1) / kRecordRows);
  for (const char* c : kRecordColumns) {
    const auto it = all.find(c);
    if (it == all.end()) continue;
    std::vector<double>& v = rows[c];
    for (size_t i = 0; i < n && i < it->second.size(); ++i)
      if (i % every == 0 || i + 1 == n) v.push_back(it->second[i]);
  }
  return rows;
}

Json record_of(const StudyRun& r) {
  Json rows = Json::object();
  for (const auto& [c, v] : record_rows(r.rows)) rows[c] = v;
  return {{"format", kRecordFormat}, {"campaign", r.campaign}, {"run", r.name}, {"config", r.config},
          {"summary", r.summary}, {"band", r.band}, {"shear_rows", rows}};
}

bool is_record(const fs::path& f) {
  if (!fs::is_regular_file(f) || f.extension() != ".json") return false;
  try {
    const Json j = read_json_file(f.string());
    return j.is_object() && j.value("format", "") == kRecordFormat;
  } catch (const std::exception&) {
    return false;
  }
}

bool is_run_folder(const fs::path& d) {
  return fs::is_directory(d) && fs::exists(d / "summary.json") && fs::exists(d / "results.h5");
}

void finish(StudyRun& r) {
  read_factors(r, r.config);
  read_band(r);
}

StudyRun run_from_record(const fs::path& f, const std::string& campaign) {
  const Json j = read_json_file(f.string());
  StudyRun r;
  r.campaign = campaign;
  r.name = f.stem().string();
  for (const char* key : {"config", "summary", "band", "shear_rows"})
    if (!j.contains(key) || !j[key].is_object()) throw ConfigError(f.string(), std::string("a study record without its \"") + key + "\"");
  r.config = j["config"], r.summary = j["summary"], r.band = j["band"];
  for (const auto& [column, v] : j["shear_rows"].items()) r.rows[column] = v.get<std::vector<double>>();
  finish(r);
  return r;
}

// A campaign folder of `granlab run` (its runs' bands made by its report) or of study
// records; `runs` gains those whose name it does not hold yet.
void read_campaign(const fs::path& dir, const std::string& campaign, const StudyOptions& opt, std::vector<StudyRun>& runs) {
  auto taken = [&](const std::string& name) {
    return std::any_of(runs.begin(), runs.end(), [&](const StudyRun& r) { return r.name == name; });
  };
  bool any_run = false;
  for (const auto& e : fs::directory_iterator(dir)) any_run = any_run || is_run_folder(e.path());
  if (any_run) {
    ReportOptions ro;
    ro.plots = opt.plots;
    write_report(dir.string(), ro);  // every complete run's band into RUN/band/, and the campaign's page
  }
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(dir)) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  for (const fs::path& d : entries) {
    if (is_record(d)) {
      if (!taken(d.stem().string())) runs.push_back(run_from_record(d, campaign));
      continue;
    }
    if (!(fs::is_directory(d) && fs::exists(d / "summary.json") && fs::exists(d / "band" / "band.json")) ||
        taken(d.filename().string()))
      continue;
    StudyRun r;
    r.campaign = campaign;
    r.name = d.filename().string();
    r.summary = read_json_file((d / "summary.json").string());
    r.band = read_json_file((d / "band" / "band.json").string());
    r.config = read_json_file((d / "config.json").string());
    r.rows = record_rows(read_shear_rows(d / "macro.csv"));
    finish(r);
    runs.push_back(std::move(r));
  }
}

// ---- runs in groups -------------------------------------------------------------------

using Group = std::vector<const StudyRun*>;

std::map<double, Group> group_by(const std::vector<StudyRun>& runs, const std::function<double(const StudyRun&)>& key) {
  std::map<double, Group> g;
  for (const StudyRun& r : runs)
    if (std::isfinite(key(r))) g[key(r)].push_back(&r);
  return g;
}

std::vector<double> values(const Group& g, const std::function<double(const StudyRun&)>& f) {
  std::vector<double> v;
  for (const StudyRun* r : g) v.push_back(f(*r));
  return v;
}

double phi_of(const StudyRun& r) { return r.get("phi_max_deg"); }
double psi_of(const StudyRun& r) { return r.get("psi_max_deg"); }
double band_of(const StudyRun& r) { return r.band_deg; }

// A peak read off a curve that fluctuates is raised by the fluctuations: a stick-slip
// spike sets phi_max. Where the fluctuations grow with b, so does that bias. The phi(b)
// row therefore also reads each curve averaged over kSmoothWindow of axial strain (the
// largest such mean, and the RMS of phi_mob about it), and tests the rise and the fall
// on those peaks as on phi_max. Kept in groups.b_sweep (phi_smoothed_deg,
// fluctuation_deg) and in phi_b.csv, with windows of half and twice it there.
constexpr double kSmoothWindow = 0.01;
double smoothed_peak_of(const StudyRun& r) { return r.smoothed(kSmoothWindow).peak; }
double fluctuation_of(const StudyRun& r) { return r.smoothed(kSmoothWindow).fluctuation; }

// Medians over a group's runs of a column against eps1, on a common grid of eps1.
struct MedianCurve {
  std::vector<double> eps;
  std::vector<Spread> at;
};

MedianCurve median_curve(const Group& g, const char* column, const std::function<double(double)>& map = nullptr) {
  MedianCurve m;
  double end = 1e9;
  for (const StudyRun* r : g) {
    const auto e = r->rows.find("eps1");
    if (e == r->rows.end() || e->second.empty() || !r->rows.count(column)) return m;
    end = std::min(end, e->second.back());
  }
  if (g.empty() || !(end > 0)) return m;
  const int steps = std::max(2, static_cast<int>(std::floor(end / 0.0025)));
  for (int k = 0; k <= steps; ++k) {
    const double eps = end * k / steps;
    std::vector<double> v;
    for (const StudyRun* r : g) {
      const double y = interpolate(r->rows.at("eps1"), r->rows.at(column), eps);
      v.push_back(map ? map(y) : y);
    }
    m.eps.push_back(eps);
    m.at.push_back(spread_of(v));
  }
  return m;
}

// ---- the page -------------------------------------------------------------------------

struct Claim {
  std::string source, claim, granlab, published;
  Verdict verdict;
};

// The conclusions the study tests, in the order of SEED_STUDY.md: the campaign that tests
// each ("" for every campaign's bands), the paper and the claim as it states it.
struct ClaimText {
  const char* id;
  const char* campaign;
  const char* source;
  const char* claim;
  const char* paper;
};

const ClaimText kClaims[] = {
    {"phi_b", "b_sweep", "seed 004, sec. 4 (fig. 9)", "phi_max rises from b = 0 to about b = 0.5, then falls toward b = 1",
     "a rise to b about 0.5, then a fall (fig. 9; Ochiai & Lade 1983)"},
    {"psi_b", "b_sweep", "seed 004, sec. 4 (fig. 8b)", "dilation grows with b", "fig. 8b"},
    {"band_b", "b_sweep", "seed 004, sec. 4 (fig. 13)", "the band's inclination grows with b (b = 0.5 slightly below 0.25)",
     "fig. 13; Lade & Wang 2001"},
    {"pattern", "b_sweep", "seed 004, sec. 4 (figs. 10-11)", "3D band: pyramid at b = 0, prism at every other b and in plane strain",
     "figs. 10-11"},
    {"lade_duncan", "b_sweep", "issue 18's goal", "phi(b) within 3 deg RMS of Lade-Duncan, peak at 0.25 <= b <= 0.75, phi(1) below it",
     "Lade & Duncan 1975, Matsuoka & Nakai 1974"},
    {"psc_phi", "plane_strain", "seed 004, sec. 4 (figs. 14-15)", "plane strain (PSC): higher phi_max than triaxial compression (CTC)",
     "figs. 14-15"},
    {"psc_psi", "plane_strain", "seed 004, sec. 4 (figs. 14-15)", "PSC: more dilation than CTC", "fig. 14b"},
    {"psc_band", "plane_strain", "seed 004, sec. 4", "PSC: the band inclined more than in CTC", "sec. 4"},
    {"psc_b", "plane_strain", "seed 004, fig. 15", "PSC: the measured b is about 0.3", "fig. 15"},
    {"shape_band", "shapes", "seed 004, sec. 4", "lower sphericity, higher angularity: the band steeper", "sec. 4"},
    {"shape_phi", "shapes", "seed 004, fig. 18", "lower sphericity: higher phi_max", "fig. 18"},
    {"shape_psi", "shapes", "seed 004, fig. 19", "lower sphericity: more dilation", "fig. 19"},
    {"shape_zm", "shapes", "seed 004, fig. 20", "lower sphericity: higher Zm", "fig. 20"},
    {"p_phi", "confinement", "seed 004, sec. 3.4 (fig. 21)", "higher sigma3: lower phi_max", "fig. 21"},
    {"p_psi", "confinement", "seed 004, sec. 3.4 (fig. 21b)", "higher sigma3: less dilation", "fig. 21b"},
    {"p_band", "confinement", "seed 004, sec. 3.4 (fig. 22)", "higher sigma3: a flatter band", "fig. 22"},
    {"io_rotation", "", "seed 000", "particles rotate more inside the band", "5-17x inside"},
    {"io_dissipation", "", "seed 000", "more friction dissipation inside the band", "12-96x inside"},
    {"io_contacts", "", "seeds 000, 002", "fewer contacts per particle inside the band", "0.81-0.97 of outside"},
    {"io_void", "", "seed 002", "a looser packing (higher void ratio) inside the band", "higher inside"},
    {"io_antisymmetric", "", "seed 001", "the antisymmetric stress (contact couples, Love-Weber) larger inside the band",
     "\"significantly increase within the shear band\""},
    {"io_d2min", "", "Falk & Langer 1998; seed 001 (Peters & Walizer 2013)",
     "non-affine motion (D2min over the shearing) concentrated in the band", "higher inside"},
    {"cv", "constant_volume", "seed 001 (constant-volume plane strain)",
     "a band at 3.2-3.6 % axial strain, then softening; phi 45.6 deg", "band at 3.2-3.6 %, phi 45.6 deg"},
    {"localising", "", "issue 18, item 2",
     "a localising set-up: a detected band in at least 80 % of at least 8 packing seeds (its own test, plane strain)",
     "bands in plane strain (seed 004 figs. 14-17) and in every test"},
};

const ClaimText& claim_text(const std::string& id) {
  for (const ClaimText& c : kClaims)
    if (id == c.id) return c;
  throw std::logic_error("granlab study: no claim " + id);
}

void plot(const fs::path& dir, const std::string& name, const std::string& body, bool on) {
  const fs::path gp = dir / (name + ".gp");
  std::ofstream(gp) << "set terminal pngcairo size 900,600 noenhanced\nset output '" << name << ".png'\n"
                    << "set datafile separator ','\nset key outside right\nset grid\n"
                    << body << '\n';
  if (on && !run_gnuplot(dir, gp.filename().string()))
    std::fprintf(stderr, "granlab study: gnuplot failed on %s\n", gp.c_str());
}

class Study {
 public:
  Study(std::map<std::string, std::vector<StudyRun>> c, fs::path figures, bool plots)
      : c_(std::move(c)), fig_(std::move(figures)), plots_(plots) {}

  std::vector<Claim> claims;
  Json groups = Json::object();

  void b_sweep();
  void plane_strain();
  void shapes();
  void confinement();
  void inside_outside();
  void constant_volume();
  void localising();

 private:
  const std::vector<StudyRun>& runs(const char* campaign) const {
    static const std::vector<StudyRun> none;
    const auto it = c_.find(campaign);
    return it == c_.end() ? none : it->second;
  }
  // Marks every claim of `campaign` not run when it has no complete run.
  bool missing(const char* campaign) {
    if (!runs(campaign).empty()) return false;
    for (const ClaimText& c : kClaims)
      if (std::string(c.campaign) == campaign) add(c.id, "-", {"not run", std::string("no complete run in ") + campaign + "/"});
    return true;
  }
  void add(const std::string& id, const std::string& granlab, const Verdict& v) {
    const ClaimText& t = claim_text(id);
    claims.push_back({t.source, t.claim, granlab, t.paper, v});
  }
  std::string band_split(const std::map<double, Group>& by_b);
  std::string smoothed_reading(const std::map<double, Group>& by_b);
  Group ctc() const {
    Group g;
    for (const StudyRun& r : runs("b_sweep"))
      if (r.b_target == 0) g.push_back(&r);
    return g;
  }

  std::map<std::string, std::vector<StudyRun>> c_;
  fs::path fig_;
  bool plots_;
};

// The laboratory's reading of fig. 9 (Ochiai & Lade 1983) is that a band, forming before
// the peak at high b, lowers phi_max there. Tested where the runs allow: the runs with a
// detected band against those without at the same b (stratified_compare over b), and
// phi_max over the banded runs alone per b, whether they rise or fall with b. Kept as
// groups.b_sweep_band_split; returned as text for the phi(b) row.
std::string Study::band_split(const std::map<double, Group>& by_b) {
  std::vector<std::pair<std::vector<double>, std::vector<double>>> strata;
  std::string banded;
  Json split = Json::array();
  for (const auto& [b, g] : by_b) {
    auto& [with, without] = strata.emplace_back();
    for (const StudyRun* r : g) (r->detected ? with : without).push_back(phi_of(*r));
    const Spread sw = spread_of(with);
    if (sw.n > 0) banded += (banded.empty() ? "" : "; ") + text(sw) + " at b " + num(b, "%.2g");
    split.push_back({{"b", b}, {"with_band", to_json(sw)}, {"without_band", to_json(spread_of(without))}});
  }
  groups["b_sweep_band_split"] = split;
  std::string out;
  const Verdict v = stratified_compare(strata, -1, "phi_max difference (deg)");
  const bool both_sides = std::any_of(strata.begin(), strata.end(), [](const auto& st) { return !st.first.empty() && !st.second.empty(); });
  if (both_sides)  // some b has runs with and without a band
    out += "; runs with a detected band against those without at the same b: " + v.why;
  if (!banded.empty()) out += "; phi_max of the runs with a band alone: " + banded;
  return out;
}


std::string Study::smoothed_reading(const std::map<double, Group>& by_b) {
  std::string peaks, flucts;
  double best_b = NAN, best = -1e9, mid_b = NAN, mid = -1e9;
  for (const auto& [b, g] : by_b) {
    const Spread p = spread_of(values(g, smoothed_peak_of)), f = spread_of(values(g, fluctuation_of));
    if (p.n == 0) continue;
    peaks += (peaks.empty() ? "" : "; ") + text(p) + " at b " + num(b, "%.2g");
    flucts += (flucts.empty() ? "" : ", ") + num(f.median, "%.2g");
    if (p.median > best) best = p.median, best_b = b;
    if (b >= 0.25 && b <= 0.75 && p.median > mid) mid = p.median, mid_b = b;
  }
  if (peaks.empty()) return "";
  std::string out = "; each curve averaged over " + num(100 * kSmoothWindow, "%.2g") +
                    " % of axial strain (phi_mob's RMS about that mean, median per b: " + flucts + " deg): peak " + peaks +
                    ", largest median at b " + num(best_b, "%.2g");
  if (by_b.count(0) && by_b.count(1) && std::isfinite(mid_b)) {
    const Verdict v = both(compare(values(by_b.at(mid_b), smoothed_peak_of), values(by_b.at(0), smoothed_peak_of), +1, "rise to b " + num(mid_b, "%.2g")),
                           compare(values(by_b.at(mid_b), smoothed_peak_of), values(by_b.at(1), smoothed_peak_of), +1, "excess over b = 1"));
    out += ": " + v.why + " (" + v.word + ")";
  }
  return out;
}

void Study::b_sweep() {
  if (missing("b_sweep")) return;
  const auto& all = runs("b_sweep");
  const auto by_b = group_by(all, [](const StudyRun& r) { return r.b_target; });
  std::map<double, Spread> phi, psi, angle;
  std::string phis, psis, angles;
  for (const auto& [b, g] : by_b) {
    phi[b] = spread_of(values(g, phi_of));
    psi[b] = spread_of(values(g, psi_of));
    angle[b] = spread_of(values(g, band_of));
    const std::string at = " at b " + num(b, "%.2g");
    phis += (phis.empty() ? "" : "; ") + text(phi[b]) + at;
    psis += (psis.empty() ? "" : "; ") + text(psi[b]) + at;
    angles += (angles.empty() ? "" : "; ") + text(angle[b]) + at;
    groups["b_sweep"].push_back({{"b", b}, {"phi_max_deg", to_json(phi[b])}, {"psi_max_deg", to_json(psi[b])},
                                 {"band_deg", to_json(angle[b])}, {"runs", g.size()},
                                 {"phi_smoothed_deg", to_json(spread_of(values(g, smoothed_peak_of)))},
                                 {"fluctuation_deg", to_json(spread_of(values(g, fluctuation_of)))}});
  }
  // the rise to an interior peak and the fall past it
  double peak_b = NAN, peak = -1e9;
  for (const auto& [b, s] : phi)
    if (b >= 0.25 && b <= 0.75 && s.median > peak) peak = s.median, peak_b = b;
  double top_b = NAN, top = -1e9;
  for (const auto& [b, s] : phi)
    if (s.median > top) top = s.median, top_b = b;
  Verdict v1{"not tested", "needs runs at b = 0, at b = 1 and between 0.25 and 0.75"};
  if (by_b.count(0) && by_b.count(1) && std::isfinite(peak_b)) {
    v1 = both(compare(values(by_b.at(peak_b), phi_of), values(by_b.at(0), phi_of), +1, "rise to b " + num(peak_b, "%.2g")),
              compare(values(by_b.at(peak_b), phi_of), values(by_b.at(1), phi_of), +1, "excess over b = 1"));
    v1.why = "largest median at b " + num(top_b, "%.2g") + "; " + v1.why;
  }
  // where each packing seed peaks, over the seeds run at every b of the sweep
  std::map<uint64_t, std::map<double, double>> by_seed;
  for (const StudyRun& r : all) by_seed[r.packing_seed][r.b_target] = phi_of(r);
  std::map<double, std::vector<uint64_t>> peaks;
  for (const auto& [seed, curve] : by_seed) {
    if (curve.size() != by_b.size() || curve.size() < 2) continue;
    const auto top_of = std::max_element(curve.begin(), curve.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    peaks[top_of->first].push_back(seed);
  }
  if (!peaks.empty()) {
    std::string tally;
    Json peaks_json = Json::array();
    for (const auto& [b, seeds] : peaks) {
      std::string list;
      for (uint64_t x : seeds) list += (list.empty() ? "" : ", ") + std::to_string(x);
      tally += (tally.empty() ? "" : "; ") + num(b, "%.2g") + " (seed " + list + ")";
      peaks_json.push_back({{"b", b}, {"seeds", seeds}});
    }
    v1.why += "; each seed's largest phi_max at b " + tally;
    groups["b_sweep_peaks"] = peaks_json;
  }
  v1.why += band_split(by_b);
  v1.why += smoothed_reading(by_b);
  add("phi_b", "phi_max (deg) " + phis, v1);

  std::vector<double> bs, ps, as;
  for (const StudyRun& r : all) bs.push_back(r.b_target), ps.push_back(psi_of(r)), as.push_back(r.band_deg);
  add("psi_b", "psi_max (deg) " + psis, trend(bs, ps, +1, "psi_max on b"));
  std::string detected;
  for (const auto& [b, g] : by_b) {
    int n = 0;
    for (const StudyRun* r : g) n += r->detected;
    detected += (detected.empty() ? "" : ", ") + std::to_string(n) + "/" + std::to_string(g.size());
  }
  Verdict v3 = trend(bs, as, +1, "band angle on b");
  v3.why += "; bands detected per b: " + detected;
  if (by_b.count(0.25) && by_b.count(0.5))
    v3.why += "; b 0.5 - b 0.25: " + num(angle[0.5].median - angle[0.25].median, "%+.1f") + " deg";
  add("band_b", "band angle (deg, detected bands) " + angles, v3);

  // the 3D pattern: pyramid at b = 0, prism elsewhere; a band on a specimen too thin
  // across X2 to show one in a second view is a prism by the specimen's shape, and says
  // nothing of either (analysis/band.hpp), so it is left out and counted
  int pyr0 = 0, n0 = 0, prism = 0, n1 = 0, thin = 0;
  std::vector<double> thin_span;
  auto count = [&](const StudyRun& r, bool at_b0) {
    if (!r.detected) return;
    if (r.pattern_testable == false) {
      ++thin;
      if (std::isfinite(r.x2_span_d50)) thin_span.push_back(r.x2_span_d50);
      return;
    }
    if (at_b0) ++n0, pyr0 += r.pattern == "pyramid";
    else ++n1, prism += r.pattern == "prism";
  };
  for (const StudyRun& r : all) count(r, r.b_target == 0);
  for (const StudyRun& r : runs("plane_strain")) count(r, false);
  const std::string left_out =
      thin == 0 ? ""
                : "; " + std::to_string(thin) + " detected band(s) left out: their specimens span " +
                      (thin_span.empty() ? std::string("") : "a median " + num(spread_of(thin_span).median, "%.1f") + " d50 ") +
                      "across X2, less than their bands are wide, so a band can show in X1-X3 alone (a prism by the "
                      "specimen's shape)";
  Verdict v4{"not tested", (n0 == 0 && n1 == 0 ? "no detected band at b = 0 nor at b > 0 that can tell a pyramid from a prism"
                            : n0 == 0          ? "no detected band at b = 0 that can tell a pyramid from a prism (" +
                                                     std::to_string(n1) + " at b > 0 and in plane strain)"
                                               : "no detected band at b > 0 nor in plane strain") +
                               left_out};
  if (n0 > 0 && n1 > 0) {
    const bool ok = 2 * pyr0 > n0 && 2 * prism > n1;
    v4 = {ok ? "agrees" : "does not agree", "pyramid in " + std::to_string(pyr0) + " of " + std::to_string(n0) +
                                                " detected bands at b = 0, prism in " + std::to_string(prism) + " of " +
                                                std::to_string(n1) + " at b > 0 and in plane strain (a majority of each is the bar)" +
                                                left_out};
  }
  add("pattern", v4.word == "not tested" ? "-" : v4.why, v4);

  // phi(b) against the criteria, calibrated at granlab's own b = 0
  std::ofstream csv(fig_ / "phi_b.csv");
  csv << "b,runs,phi_max_median_deg,phi_max_p5_deg,phi_max_p95_deg,lade_duncan_deg,matsuoka_nakai_deg,"
         "phi_smoothed_half_median_deg,phi_smoothed_median_deg,phi_smoothed_twice_median_deg,fluctuation_median_deg\n";
  double ld2 = 0, mn2 = 0;
  int nb = 0;
  const bool calibrated = phi.count(0) && std::isfinite(phi[0].median);
  for (const auto& [b, s] : phi) {
    const double ld = calibrated ? criterion_phi_deg(FailureCriterion::lade_duncan, phi[0].median, b) : NAN;
    const double mn = calibrated ? criterion_phi_deg(FailureCriterion::matsuoka_nakai, phi[0].median, b) : NAN;
    csv << b << ',' << s.n << ',' << s.median << ',' << s.lo << ',' << s.hi << ',' << ld << ',' << mn;
    for (double w : {0.5 * kSmoothWindow, kSmoothWindow, 2 * kSmoothWindow})
      csv << ',' << spread_of(values(by_b.at(b), [w](const StudyRun& r) { return r.smoothed(w).peak; })).median;
    csv << ',' << spread_of(values(by_b.at(b), fluctuation_of)).median << '\n';
    if (calibrated && b > 0) ld2 += std::pow(s.median - ld, 2), mn2 += std::pow(s.median - mn, 2), ++nb;
  }
  csv.close();
  if (calibrated) {
    std::ofstream cr(fig_ / "phi_b_criteria.csv");
    cr << "b,lade_duncan_deg,matsuoka_nakai_deg\n";
    for (int k = 0; k <= 20; ++k)
      cr << 0.05 * k << ',' << criterion_phi_deg(FailureCriterion::lade_duncan, phi[0].median, 0.05 * k) << ','
         << criterion_phi_deg(FailureCriterion::matsuoka_nakai, phi[0].median, 0.05 * k) << '\n';
  }
  const double ld_rms = nb ? std::sqrt(ld2 / nb) : NAN, mn_rms = nb ? std::sqrt(mn2 / nb) : NAN;
  Verdict v5{"not tested", "needs b = 0 and other b"};
  if (nb > 0 && by_b.count(1)) {
    const bool ok = ld_rms <= 3 && top_b >= 0.25 && top_b <= 0.75 && phi[1].median < top;
    v5 = {ok ? "agrees" : "does not agree", "RMS " + num(ld_rms, "%.1f") + " deg against Lade-Duncan (" + num(mn_rms, "%.1f") +
                                               " against Matsuoka-Nakai) over the b > 0 medians; largest median at b " +
                                               num(top_b, "%.2g") + "; phi(1) " + num(phi[1].median) + " against the largest " + num(top)};
  }
  add("lade_duncan", "LD RMS " + num(ld_rms) + " deg, MN RMS " + num(mn_rms) + " deg", v5);
  plot(fig_, "phi_b",
       "set xlabel 'b = (s2 - s3)/(s1 - s3)'\nset ylabel 'phi_max (deg)'\nset xrange [-0.05:1.05]\n"
       "plot 'phi_b.csv' every ::1 using 1:3:4:5 with yerrorbars pt 7 title 'granlab, median and 5-95 % over seeds'" +
           std::string(calibrated ? ", 'phi_b_criteria.csv' every ::1 using 1:2 with lines lw 2 title 'Lade-Duncan', "
                                    "'phi_b_criteria.csv' every ::1 using 1:3 with lines lw 2 dt 2 title 'Matsuoka-Nakai'"
                                  : ""),
       plots_);

  // band angle against b, with the theory lines from the group medians
  std::ofstream ba(fig_ / "band_angle_b.csv");
  ba << "b,runs,detected,band_median_deg,band_p5_deg,band_p95_deg,mohr_coulomb_deg,roscoe_deg,arthur_deg\n";
  for (const auto& [b, s] : angle) {
    const double f = phi[b].median, p = psi[b].median;
    ba << b << ',' << by_b.at(b).size() << ',' << s.n << ',' << s.median << ',' << s.lo << ',' << s.hi << ','
       << 45 + f / 2 << ',' << 45 + p / 2 << ',' << 45 + (f + p) / 4 << '\n';
  }
  ba.close();
  plot(fig_, "band_angle_b",
       "set xlabel 'b'\nset ylabel 'band inclination to X3 (deg)'\nset xrange [-0.05:1.05]\n"
       "plot 'band_angle_b.csv' every ::1 using 1:4:5:6 with yerrorbars pt 7 title 'granlab (detected bands)', "
       "'' every ::1 using 1:7 with lines title 'Mohr-Coulomb 45 + phi/2', '' every ::1 using 1:8 with lines title 'Roscoe 45 + psi/2', "
       "'' every ::1 using 1:9 with lines title 'Arthur 45 + (phi + psi)/4'",
       plots_);

  // phi_mob and eps_v against eps_a per b (fig. 8), medians over seeds
  std::ofstream cb(fig_ / "curves_b.csv");
  cb << "b,eps_a,runs,phi_mob_median_deg,phi_mob_p5_deg,phi_mob_p95_deg,eps_v_median,eps_v_p5,eps_v_p95\n";
  std::string pl1, pl2;
  for (const auto& [b, g] : by_b) {
    const MedianCurve f = median_curve(g, "sin_phi", [](double s) { return std::asin(std::clamp(s, -1.0, 1.0)) * kDeg; });
    const MedianCurve v = median_curve(g, "eps_v");
    for (size_t k = 0; k < f.eps.size() && k < v.eps.size(); ++k)
      cb << b << ',' << f.eps[k] << ',' << f.at[k].n << ',' << f.at[k].median << ',' << f.at[k].lo << ',' << f.at[k].hi << ','
         << v.at[k].median << ',' << v.at[k].lo << ',' << v.at[k].hi << '\n';
    const std::string sel = "($1 == " + num(b, "%.6g") + " ? $";
    pl1 += std::string(pl1.empty() ? "" : ", ") + "'curves_b.csv' every ::1 using 2:" + sel + "4 : 1/0) with lines lw 2 title 'b = " + num(b, "%.2g") + "'";
    pl2 += std::string(pl2.empty() ? "" : ", ") + "'curves_b.csv' every ::1 using 2:" + sel + "7 : 1/0) with lines lw 2 title 'b = " + num(b, "%.2g") + "'";
  }
  cb.close();
  plot(fig_, "phi_mob_b", "set xlabel 'eps_a'\nset ylabel 'phi_mob (deg), median over seeds'\nplot " + pl1, plots_);
  plot(fig_, "eps_v_b", "set xlabel 'eps_a'\nset ylabel 'eps_v (dilation positive), median over seeds'\nplot " + pl2, plots_);
}

void Study::plane_strain() {
  if (missing("plane_strain")) return;
  Group psc;
  for (const StudyRun& r : runs("plane_strain")) psc.push_back(&r);
  const Group tc = ctc();
  const Spread p1 = spread_of(values(psc, phi_of)), p0 = spread_of(values(tc, phi_of));
  const Spread d1 = spread_of(values(psc, psi_of)), d0 = spread_of(values(tc, psi_of));
  const Spread a1 = spread_of(values(psc, band_of)), a0 = spread_of(values(tc, band_of));
  const std::string no_ctc = tc.empty() ? " (no b = 0 run in b_sweep/ yet)" : "";
  add("psc_phi", "phi_max (deg) PSC " + text(p1) + ", CTC " + text(p0) + no_ctc, compare(values(psc, phi_of), values(tc, phi_of), +1, "PSC - CTC"));
  add("psc_psi", "psi_max (deg) PSC " + text(d1) + ", CTC " + text(d0) + no_ctc, compare(values(psc, psi_of), values(tc, psi_of), +1, "PSC - CTC"));
  add("psc_band", "band (deg) PSC " + text(a1) + ", CTC " + text(a0) + no_ctc, compare(values(psc, band_of), values(tc, band_of), +1, "PSC - CTC"));
  const Spread b = spread_of(values(psc, [](const StudyRun& r) { return r.get("mean_b"); }));
  const bool near = std::isfinite(b.median) && b.median >= 0.2 && b.median <= 0.4;
  add("psc_b", "mean b while shearing " + text(b, "%.2f"),
      {near ? "agrees" : "does not agree", "median " + num(b.median, "%.2f") + " against 0.2-0.4 (\"about 0.3\")"});
  groups["plane_strain"] = {{"phi_max_deg", to_json(p1)}, {"psi_max_deg", to_json(d1)}, {"band_deg", to_json(a1)}, {"mean_b", to_json(b)}};
  // b of PSC against strain
  const MedianCurve bc = median_curve(psc, "b");
  std::ofstream csv(fig_ / "psc_b.csv");
  csv << "eps_a,runs,b_median,b_p5,b_p95\n";
  for (size_t k = 0; k < bc.eps.size(); ++k)
    csv << bc.eps[k] << ',' << bc.at[k].n << ',' << bc.at[k].median << ',' << bc.at[k].lo << ',' << bc.at[k].hi << '\n';
  csv.close();
  plot(fig_, "psc_b",
       "set xlabel 'eps_a'\nset ylabel 'b in plane strain'\nset yrange [0:1]\n"
       "plot 'psc_b.csv' every ::1 using 1:3 with lines lw 2 title 'median over seeds', '' every ::1 using 1:4 with lines dt 2 title '5 %', "
       "'' every ::1 using 1:5 with lines dt 2 title '95 %'",
       plots_);
}

void Study::shapes() {
  if (missing("shapes")) return;
  const auto& all = runs("shapes");
  const auto by = group_by(all, [](const StudyRun& r) { return r.sphericity; });
  std::vector<double> sph;
  for (const StudyRun& r : all) sph.push_back(r.sphericity);
  auto per = [&](const std::function<double(const StudyRun&)>& f, const char* fmt) {
    std::string t;
    for (const auto& [x, g] : by) t += (t.empty() ? "" : "; ") + text(spread_of(values(g, f)), fmt) + " at " + g.front()->shape + " (SPH " + num(x, "%.2f") + ")";
    return t;
  };
  auto column = [&](const std::function<double(const StudyRun&)>& f) {
    std::vector<double> v;
    for (const StudyRun& r : all) v.push_back(f(r));
    return v;
  };
  auto zm = [](const StudyRun& r) { return r.last("Zm"); };
  add("shape_band", "band (deg) " + per(band_of, "%.1f"), trend(sph, column(band_of), -1, "band angle on sphericity"));
  // the shapes are compared at one e0 (a prepare stage's target): the void ratio they are
  // sheared at, and whether it differs between shapes by more than the target's tolerance
  // (a consolidation after the preparation may compact one shape more than another)
  auto e0_of = [](const StudyRun& r) { return r.get("e0"); };
  double e_lo = INFINITY, e_hi = -INFINITY, tolerance = NAN;
  for (const auto& [x, g] : by) {
    const double m = spread_of(values(g, e0_of)).median;
    e_lo = std::min(e_lo, m), e_hi = std::max(e_hi, m);
  }
  if (!all.empty() && all.front().config.contains("stages"))
    for (const Json& st : all.front().config["stages"])
      if (st.value("type", "") == "prepare" && st.contains("tolerance")) tolerance = st["tolerance"].get<double>();
  std::string density = "; e0 as sheared " + per(e0_of, "%.3f");
  if (std::isfinite(tolerance) && e_hi - e_lo > tolerance)
    density += ": the shapes' medians differ by " + num(e_hi - e_lo, "%.3f") + ", more than the preparation's tolerance " +
               num(tolerance, "%.3g") + " (density and shape are confounded by that much)";
  Verdict vphi = trend(sph, column(phi_of), -1, "phi_max on sphericity"), vpsi = trend(sph, column(psi_of), -1, "psi_max on sphericity");
  vphi.why += density, vpsi.why += density;
  add("shape_phi", "phi_max (deg) " + per(phi_of, "%.1f"), vphi);
  add("shape_psi", "psi_max (deg) " + per(psi_of, "%.1f"), vpsi);
  add("shape_zm", "Zm at the end " + per(zm, "%.2f"), trend(sph, column(zm), -1, "Zm on sphericity"));
  std::ofstream csv(fig_ / "zm_shape.csv");
  csv << "sphericity,shape,eps_a,runs,zm_median,zm_p5,zm_p95\n";
  std::string pl;
  for (const auto& [x, g] : by) {
    const MedianCurve m = median_curve(g, "Zm");
    for (size_t k = 0; k < m.eps.size(); ++k)
      csv << x << ',' << g.front()->shape << ',' << m.eps[k] << ',' << m.at[k].n << ',' << m.at[k].median << ',' << m.at[k].lo << ','
          << m.at[k].hi << '\n';
    pl += std::string(pl.empty() ? "" : ", ") + "'zm_shape.csv' every ::1 using 3:($1 == " + num(x, "%.6g") +
          " ? $5 : 1/0) with lines lw 2 title " + gnuplot_quoted(g.front()->shape);
  }
  csv.close();
  plot(fig_, "zm_shape", "set xlabel 'eps_a'\nset ylabel 'Zm, median over seeds'\nplot " + pl, plots_);
}

void Study::confinement() {
  if (missing("confinement")) return;
  const auto& all = runs("confinement");
  const auto by = group_by(all, [](const StudyRun& r) { return r.sigma3; });
  std::vector<double> lp, phi, psi, ang;
  for (const StudyRun& r : all) lp.push_back(std::log10(r.sigma3)), phi.push_back(phi_of(r)), psi.push_back(psi_of(r)), ang.push_back(r.band_deg);
  std::ofstream csv(fig_ / "confinement.csv");
  csv << "sigma3_kPa,runs,phi_max_median_deg,phi_max_p5_deg,phi_max_p95_deg,psi_max_median_deg,psi_max_p5_deg,psi_max_p95_deg,"
         "band_median_deg,band_p5_deg,band_p95_deg\n";
  std::string tp, ts, ta;
  for (const auto& [p, g] : by) {
    const Spread a = spread_of(values(g, phi_of)), b = spread_of(values(g, psi_of)), c = spread_of(values(g, band_of));
    csv << p / 1e3 << ',' << g.size() << ',' << a.median << ',' << a.lo << ',' << a.hi << ',' << b.median << ',' << b.lo << ',' << b.hi << ','
        << c.median << ',' << c.lo << ',' << c.hi << '\n';
    const std::string at = " at " + num(p / 1e3, "%.0f") + " kPa";
    tp += (tp.empty() ? "" : "; ") + text(a) + at;
    ts += (ts.empty() ? "" : "; ") + text(b) + at;
    ta += (ta.empty() ? "" : "; ") + text(c) + at;
  }
  csv.close();
  add("p_phi", "phi_max (deg) " + tp, trend(lp, phi, -1, "phi_max on log10 sigma3"));
  add("p_psi", "psi_max (deg) " + ts, trend(lp, psi, -1, "psi_max on log10 sigma3"));
  add("p_band", "band (deg) " + ta, trend(lp, ang, -1, "band angle on log10 sigma3"));
  plot(fig_, "confinement",
       "set xlabel 'sigma3 (kPa)'\nset logscale x\nset ylabel 'angle (deg)'\n"
       "plot 'confinement.csv' every ::1 using 1:3:4:5 with yerrorlines title 'phi_max', '' every ::1 using 1:6:7:8 with yerrorlines title 'psi_max', "
       "'' every ::1 using 1:9:10:11 with yerrorlines title 'band inclination'",
       plots_);
}

void Study::inside_outside() {
  // every detected band of the study
  std::vector<const StudyRun*> bands;
  for (const auto& [name, rs] : c_)
    for (const StudyRun& r : rs)
      if (r.detected) bands.push_back(&r);
  const struct {
    const char* id;
    const char* measure;  // band.json's inside_outside entry
    double lo, hi;        // the published range of the ratio inside / outside (NaN: a sign only)
    int sign;
  } rows[] = {
      {"io_rotation", "rotation_rad", 5, 17, +1},
      {"io_dissipation", "friction_dissipation_J", 12, 96, +1},
      {"io_contacts", "contacts_per_particle", 0.81, 0.97, -1},
      {"io_void", "local_void_ratio", NAN, NAN, +1},
      {"io_antisymmetric", "antisymmetric_stress_Pa", NAN, NAN, +1},
      {"io_d2min", "d2min_d50sq", NAN, NAN, +1},
  };
  for (const auto& row : rows) {
    std::vector<double> logs, ratios;
    for (const StudyRun* r : bands) {
      const double q = r->ratio(row.measure);
      if (q > 0) logs.push_back(std::log(q)), ratios.push_back(q);
    }
    const Spread s = spread_of(ratios), l = spread_of(logs);
    Verdict v = judge(l.mean, l.n >= 2 ? std::sqrt(l.var / l.n) : NAN, l.n - 1, row.sign, "mean log ratio");
    if (s.n == 0) v = {"not tested", "no detected band in the study"};
    if (std::isfinite(row.lo) && s.n > 0) {
      const bool inside = s.median >= row.lo && s.median <= row.hi;
      v.why += inside ? "; the median lies in the published range" : "; the median lies outside the published range " + std::string(claim_text(row.id).paper);
      if (!inside && v.word == "agrees") v.word = "agrees in sign, not in size";
    }
    add(row.id, "inside / outside " + text(s, "%.2f") + " over the detected bands", v);
    groups["inside_outside"][row.measure] = to_json(s);
  }
}

void Study::constant_volume() {
  if (missing("constant_volume")) return;
  Group g;
  for (const StudyRun& r : runs("constant_volume")) g.push_back(&r);
  const Spread peak = spread_of(values(g, [](const StudyRun& r) { return 100 * r.get("eps_a_at_peak"); }));
  const Spread phi = spread_of(values(g, phi_of));
  const Spread drop = spread_of(values(g, [](const StudyRun& r) { return phi_of(r) - r.phi_end(); }));
  int det = 0;
  for (const StudyRun* r : g) det += r->detected;
  const bool ok = peak.median >= 2 && peak.median <= 6 && drop.median >= 1 && 2 * det > static_cast<int>(g.size());
  add("cv",
      "peak at eps_a " + text(peak, "%.2f") + " %, phi_max " + text(phi) + " deg, softening to the end " + text(drop) +
          " deg, bands in " + std::to_string(det) + " of " + std::to_string(g.size()),
      {ok ? "agrees" : "does not agree", "the bar: a median peak within 2-6 %, a median softening of 1 deg or more and a band in most seeds"});
  groups["constant_volume"] = {{"eps_a_peak_pct", to_json(peak)}, {"phi_max_deg", to_json(phi)}, {"softening_deg", to_json(drop)}};
}

// How often each campaign's runs form a detected band, and with which packing seeds; the
// set-up's own test (plane strain, examples/seed_study/plane_strain_rolling_03.json) is the bar.
void Study::localising() {
  std::string text;
  int ps_bands = 0, ps_runs = 0;
  for (const char* c : kCampaigns) {
    const auto& rs = runs(c);
    if (rs.empty()) continue;
    int n = 0;
    std::string none;
    for (const StudyRun& r : rs) {
      n += r.detected;
      if (!r.detected) none += (none.empty() ? "" : ", ") + r.name;
    }
    text += (text.empty() ? "" : "; ") + std::string(c) + " " + std::to_string(n) + " of " + std::to_string(rs.size()) +
            (none.empty() || std::string(c) != "plane_strain" ? "" : " (none in " + none + ")");
    if (std::string(c) == "plane_strain") ps_bands = n, ps_runs = static_cast<int>(rs.size());
  }
  Verdict v{"not run", "no complete run in plane_strain/"};
  if (ps_runs > 0) {
    const double f = static_cast<double>(ps_bands) / ps_runs;
    const std::string why = "plane strain: bands in " + num(100 * f, "%.0f") + " % of " + std::to_string(ps_runs) +
                            " seeds; the bar: 80 % of at least 8";
    v = ps_runs < 8 ? Verdict{"not tested", why + " (too few seeds)"}
                    : Verdict{f >= 0.8 ? "agrees" : "does not agree", why};
  }
  add("localising", text.empty() ? "-" : text, v);
}

std::string md_cell(std::string s) {
  for (char& c : s)
    if (c == '|' || c == '\n') c = ' ';
  return s;
}

}  // namespace

int write_seed_study(const std::vector<std::string>& dirs, const std::string& out_name, const StudyOptions& opt) {
  std::map<std::string, std::vector<StudyRun>> campaigns;
  std::vector<std::string> inputs;
  std::vector<std::pair<fs::path, std::string>> folders;  // campaign folders in the order given
  for (const std::string& dir_name : dirs) {
    const fs::path dir(dir_name);
    if (!fs::is_directory(dir)) throw ConfigError(dir_name, "is not a folder");
    bool found = false;
    for (const char* c : kCampaigns) {
      const fs::path d = dir / c;
      if (!fs::is_directory(d)) continue;
      bool records = !fs::is_empty(d);
      for (const auto& e : fs::directory_iterator(d)) records = records && is_record(e.path());
      if (!written_by_granlab(d) && !records)
        throw ConfigError(d.string(), "was not written by granlab: a study campaign is a folder of `granlab run` or of study records");
      inputs.push_back(d.string());
      folders.emplace_back(d, c);
      found = true;
    }
    if (!found)
      throw ConfigError(dir_name, "holds none of the study's campaign folders (b_sweep, plane_strain, shapes, confinement, constant_volume)");
  }
  const fs::path out = check_output_folder(out_name, inputs);
  // a campaign folder with no complete run yet is a campaign not run; one with runs is
  // read, and a damaged run in it is an error, not a campaign quietly left out; of two
  // runs of one name, the first folder's is read
  for (const auto& [d, c] : folders) {
    bool any = false;
    for (const auto& e : fs::directory_iterator(d)) any = any || is_run_folder(e.path()) || is_record(e.path());
    std::vector<StudyRun>& runs = campaigns[c];
    if (any) read_campaign(d, c, opt, runs);
    std::sort(runs.begin(), runs.end(), [](const StudyRun& a, const StudyRun& b) { return a.name < b.name; });
  }

  const fs::path partial = begin_output(out, "study");
  fs::create_directories(partial / "figures");
  Study s(campaigns, partial / "figures", opt.plots);
  s.b_sweep();
  s.plane_strain();
  s.shapes();
  s.confinement();
  s.inside_outside();
  s.constant_volume();
  s.localising();

  int judged = 0;
  Json claims = Json::array();
  std::ofstream md(partial / "SEED_STUDY.md");
  md << "# The seed study: the papers' conclusions against granlab\n\n"
     << "From the campaigns in";
  for (size_t i = 0; i < dirs.size(); ++i) md << (i ? ", `" : " `") << md_cell(dirs[i]) << '`';
  md << " (runs per campaign:";
  for (const auto& [c, runs] : campaigns) md << ' ' << c << ' ' << runs.size() << ',';
  md << " complete runs only). Every number is a median over packing seeds with [its 5-95 % range] and (the runs); "
     << "bands are the detected ones (`granlab band` on each run's total rotation). A trend is judged by its t statistic "
     << "over the seeds' scatter: |t| past the two-sided 5 % point of Student's t for its degrees of freedom, with the "
     << "paper's sign, agrees; past it against the sign, does not agree; otherwise it is not resolved. "
     << "Figures and their data: `figures/`.\n\n"
     << "| source | claim | granlab | paper | verdict | why |\n|---|---|---|---|---|---|\n";
  for (const Claim& c : s.claims) {
    md << "| " << md_cell(c.source) << " | " << md_cell(c.claim) << " | " << md_cell(c.granlab) << " | " << md_cell(c.published) << " | **"
       << c.verdict.word << "** | " << md_cell(c.verdict.why) << " |\n";
    judged += c.verdict.word.rfind("agrees", 0) == 0 || c.verdict.word == "does not agree";
    claims.push_back({{"source", c.source}, {"claim", c.claim}, {"granlab", c.granlab}, {"paper", c.published},
                      {"verdict", c.verdict.word}, {"why", c.verdict.why}});
  }
  md << "\n## Figures\n\n";
  for (const auto& e : fs::directory_iterator(partial / "figures"))
    if (e.path().extension() == ".png") md << "![" << e.path().stem().string() << "](figures/" << e.path().filename().string() << ")\n";
  md << "\nEach campaign's own page, with every run's rotation maps: `DIR/CAMPAIGN/report.html` of the folders of `granlab run`. "
     << "Every run read is kept as a study record in `records/CAMPAIGN/RUN.json`; a later study reads a folder of them as it "
     << "reads the runs' own folders.\n";
  md.close();
  std::ofstream(partial / "study.json") << Json{{"claims", claims}, {"groups", s.groups}}.dump(1) << '\n';
  for (const auto& [c, runs] : campaigns)
    for (const StudyRun& r : runs) {
      fs::create_directories(partial / "records" / c);
      std::ofstream(partial / "records" / c / (r.name + ".json")) << record_of(r).dump(1) << '\n';
    }
  commit_output(partial, out);
  return judged;
}

}  // namespace granlab
