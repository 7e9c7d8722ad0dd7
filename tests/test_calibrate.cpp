// The closed loop (calibrate/, protocols/calibrate_*): measured files read as documented,
// features against closed-form curves, the trace on planted residuals, the fit on a
// known minimum, bad input refused with its file and line or JSON path, and the
// hidden-effect tests: data made by granlab with an effect the declared model lacks.
#include "calibrate/features.hpp"
#include "calibrate/fit.hpp"
#include "calibrate/measured.hpp"
#include "calibrate/trace.hpp"
#include "cli.hpp"
#include "lab_fixtures.hpp"
#include "app/calibrate_lab.hpp"
#include "app/calibrate_report.hpp"
#include "app/calibrate_tool.hpp"
#include "app/config/calibrate_config.hpp"
#include "app/output_folder.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <set>

using namespace granlab;
using namespace granlab::test;
namespace fs = std::filesystem;

namespace {

const fs::path kData = fs::path(GRANLAB_TEST_DATA) / "calibration";

double deg(double r) { return r * 180 / std::numbers::pi; }

// R(e) = 1 + 4 (e/0.02) exp(1 - e/0.02): a peak R = 5 at e = 0.02; sigma3 = 100 kPa;
// eps_v = -0.2 e + 0.6 max(0, e - 0.01) (contraction, then dilation at D = 0.4).
TriaxialCurve planted_curve(double step = 1e-4) {
  TriaxialCurve c;
  const int n = static_cast<int>(std::lround(0.05 / step));
  for (int k = 0; k <= n; ++k) {
    const double e = 0.05 * k / n, x = e / 0.02;
    c.eps_a.push_back(e);
    c.sigma3.push_back(1e5);
    c.sigma1.push_back(1e5 * (1 + 4 * x * std::exp(1 - x)));
    c.eps_v.push_back(-0.2 * e + 0.6 * std::max(0.0, e - 0.01));
  }
  return c;
}

fs::path write(const fs::path& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / name) << text;
  return dir / name;
}

// A hidden-effect set of folder `from` (SET.json with SET.csv, SET_programme.csv and its
// model file) copied into a scratch folder and calibrated into its cal/; its
// calibration.json. The folder in `dir`.
Json calibrate_set(const fs::path& from, const std::string& set, const std::string& model, fs::path& dir, bool plots = false) {
  dir = scratch("calibrate", set);
  for (const std::string& f : {set + ".json", set + ".csv", set + "_programme.csv", model}) fs::copy(from / f, dir / f);
  std::vector<std::string> args = {"calibrate", set + ".json", "-o", "cal"};
  if (!plots) args.push_back("--no-plots");
  const CliResult r = granlab_cli(args, dir);
  INFO(r.err);
  REQUIRE(r.status == 0);
  return read_json_file((dir / "cal" / "calibration.json").string());
}

// The same for a set of tests/data/calibration on model.json.
Json calibrate_hidden(const std::string& set, fs::path& dir, bool plots = false) {
  return calibrate_set(kData, set, "model.json", dir, plots);
}

}  // namespace

TEST_CASE("features of a planted curve equal their closed forms", "[calibrate]") {
  const CurveFeatures f = curve_features(planted_curve(), 0.05);
  CHECK(f.phi_peak_deg == Approx(deg(std::asin(4.0 / 6.0))).margin(1e-3));  // 41.81 deg
  CHECK(f.eps_a_peak == Approx(0.02).margin(1e-4));
  // E50: q reaches half its peak where x e^(1 - x) = 1/2, x = 0.231961 (x < 1)
  CHECK(f.e50 == Approx(2.0 / (0.02 * 0.2319614)).epsilon(2e-3));
  CHECK(f.psi_max_deg == Approx(deg(std::asin(0.4 / 2.4))).margin(1e-6));  // 9.59 deg
  CHECK(f.eps_v_end == Approx(0.014).margin(1e-12));
  // the volume's path to E50's strain (0.46 %, before the dilation starts at 1 %): the
  // planted slope -0.2, that of an elastic solid with nu = 0.4
  CHECK(f.eps_v_ratio_50 == Approx(-0.2).margin(1e-9));
  // the end: the mean sin(phi) over e in [0.045, 0.05], by a fine quadrature of the form
  double s = 0;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    const double x = (0.045 + 0.005 * (k + 0.5) / n) / 0.02, r = 1 + 4 * x * std::exp(1 - x);
    s += (r - 1) / (r + 1) / n;
  }
  CHECK(f.phi_end_deg == Approx(deg(std::asin(s))).margin(0.05));  // 51 samples against the integral
  // a curve clipped at 3 %: its end and strain range follow
  const CurveFeatures g = curve_features(planted_curve(), 0.03);
  CHECK(g.eps_v_end == Approx(-0.2 * 0.03 + 0.6 * 0.02).margin(1e-12));
  CHECK(g.phi_peak_deg == Approx(f.phi_peak_deg).margin(1e-3));
}

TEST_CASE("a model's features are read on the measured curve's strains", "[calibrate]") {
  // a measured curve read every 0.5 % from 0.5 % (its first point past zero strain, as
  // digitised curves and sparse records start), and a model's record every 0.01 %
  const TriaxialCurve model = planted_curve(1e-4), every = planted_curve(5e-3);
  TriaxialCurve measured;
  for (size_t i = 1; i < every.size(); ++i) {
    measured.eps_a.push_back(every.eps_a[i]), measured.eps_v.push_back(every.eps_v[i]);
    measured.sigma1.push_back(every.sigma1[i]), measured.sigma3.push_back(every.sigma3[i]);
  }
  std::vector<double> at = measured.eps_a;
  at.push_back(0.06);  // beyond the model's last record: left out
  const TriaxialCurve s = sampled_at(model, at);
  REQUIRE(s.size() == measured.size());
  CHECK(s.sigma2.empty());
  for (size_t i = 0; i < s.size(); ++i) {
    CHECK(s.eps_a[i] == measured.eps_a[i]);
    CHECK(s.sigma1[i] == Approx(measured.sigma1[i]).epsilon(1e-6));  // linear between records 1e-4 apart
    CHECK(s.eps_v[i] == Approx(measured.eps_v[i]).margin(1e-9));
  }
  // the same curve gives the same features on both sides once read on the same strains;
  // read on its own records, the model's E50 starts from zero strain and differs
  const CurveFeatures fm = curve_features(measured, 0.05), fs = curve_features(s, 0.05), ff = curve_features(model, 0.05);
  CHECK(fs.e50 == Approx(fm.e50).epsilon(1e-5));
  CHECK(fs.phi_peak_deg == Approx(fm.phi_peak_deg).margin(1e-6));
  CHECK(fs.psi_max_deg == Approx(fm.psi_max_deg).margin(1e-6));
  CHECK(fs.phi_end_deg == Approx(fm.phi_end_deg).margin(1e-6));
  CHECK(ff.e50 > 1.5 * fm.e50);  // 1.8x: half the peak deviator from zero against from the first point
  CHECK(sampled_at(TriaxialCurve{}, at).size() == 0);
}

TEST_CASE("the mean of several runs' curves is drawn where the error compares it", "[calibrate]") {
  // two runs offset by +-0.1 sigma3 in sigma1 and +-0.001 in eps_v, the second recorded
  // every 0.03 % and ending by 4 % (its last record at 3.98 %): their mean is the planted
  // curve on the first run's strains up to the second's end
  const TriaxialCurve base = planted_curve(1e-3);
  TriaxialCurve high = base, low = planted_curve(3e-4);
  for (size_t i = 0; i < high.size(); ++i) high.sigma1[i] += 0.1 * high.sigma3[i], high.eps_v[i] += 0.001;
  TriaxialCurve low_short;
  for (size_t i = 0; i < low.size() && low.eps_a[i] <= 0.04 + 1e-12; ++i) {
    low_short.eps_a.push_back(low.eps_a[i]), low_short.sigma3.push_back(low.sigma3[i]);
    low_short.sigma1.push_back(low.sigma1[i] - 0.1 * low.sigma3[i]), low_short.eps_v.push_back(low.eps_v[i] - 0.001);
  }
  const TriaxialCurve m = mean_curve({&high, &low_short});
  REQUIRE(m.size() == 40);  // 0, 0.1, ..., 3.9 %
  for (size_t i = 0; i < m.size(); ++i) {
    CHECK(m.eps_a[i] == base.eps_a[i]);
    // the second run read linearly between its records 0.03 % apart (the curve bends, and
    // eps_v has a kink at 1 %)
    CHECK(m.sigma1[i] == Approx(base.sigma1[i]).epsilon(2e-3));
    CHECK(m.eps_v[i] == Approx(base.eps_v[i]).margin(5e-5));
  }
  // one run is itself, to the bit; none is an empty curve
  const TriaxialCurve one = mean_curve({&base});
  CHECK(one.sigma1 == base.sigma1);
  CHECK(one.eps_v == base.eps_v);
  CHECK(mean_curve({}).size() == 0);
}

TEST_CASE("the curve error is zero on the curve itself and the normalised offset on a shifted one", "[calibrate]") {
  const TriaxialCurve m = planted_curve(1e-3);
  CHECK(curve_error(m, m, 0.05, StressRatio::sigma1_over_sigma3).stress_ratio == Approx(0).margin(1e-12));
  TriaxialCurve shifted = planted_curve(1e-3);
  for (size_t i = 0; i < shifted.size(); ++i) shifted.sigma1[i] += 0.1 * shifted.sigma3[i], shifted.eps_v[i] += 0.001;
  const CurveError e = curve_error(shifted, m, 0.05, StressRatio::sigma1_over_sigma3);
  // the measured ratio ranges over [R(0.001), 5] on the compared points (e > 0)
  const double x = 0.05, r_lo = 1 + 4 * x * std::exp(1 - x);
  CHECK(e.stress_ratio == Approx(0.1 / (5 - r_lo)).epsilon(1e-9));
  double vlo = 1e9, vhi = -1e9;
  for (size_t i = 1; i < m.size(); ++i) vlo = std::min(vlo, m.eps_v[i]), vhi = std::max(vhi, m.eps_v[i]);
  CHECK(e.eps_v == Approx(0.001 / (vhi - vlo)).epsilon(1e-9));
  CHECK(e.points == 50);
  // several seeds: the error of their mean curve, so two shifted by +-0.1 in the ratio and
  // +-0.001 in eps_v give none, each alone the normalised offset
  TriaxialCurve low = planted_curve(1e-3);
  for (size_t i = 0; i < low.size(); ++i) low.sigma1[i] -= 0.1 * low.sigma3[i], low.eps_v[i] -= 0.001;
  const CurveError both = curve_error(std::vector<const TriaxialCurve*>{&shifted, &low}, m, 0.05, StressRatio::sigma1_over_sigma3);
  CHECK(both.stress_ratio == Approx(0).margin(1e-9));
  CHECK(both.eps_v == Approx(0).margin(1e-9));
  CHECK(both.points == 50);
  CHECK(curve_error(low, m, 0.05, StressRatio::sigma1_over_sigma3).stress_ratio == Approx(e.stress_ratio).epsilon(1e-9));
  // one seed: the single curve's error, bit for bit
  const CurveError one = curve_error(std::vector<const TriaxialCurve*>{&shifted}, m, 0.05, StressRatio::sigma1_over_sigma3);
  CHECK(one.stress_ratio == e.stress_ratio);
  CHECK(one.eps_v == e.eps_v);
}

TEST_CASE("measured files: the declared sign, units to SI, the programme joined", "[calibrate]") {
  const auto tests = read_measured({(kData / "rolling.csv").string()}, (kData / "rolling_programme.csv").string(),
                                   EpsVSign::contraction_positive);
  REQUIRE(tests.size() == 3);
  const MeasuredTest& t = tests.at("rolling_100kPa");
  CHECK(t.sigma3_0 == 1e5);
  CHECK(t.e0 > 0.5);
  CHECK(t.curve.sigma3.front() == Approx(1e5).epsilon(0.05));  // kPa read as Pa
  CHECK(t.curve.eps_a.back() == Approx(0.05).margin(0.002));    // percent read as a fraction
  // the file has contraction positive; inside, dilation is positive: a dense packing ends dilated
  CHECK(t.curve.eps_v.back() > 0.005);
  const auto flipped = read_measured({(kData / "rolling.csv").string()}, (kData / "rolling_programme.csv").string(),
                                     EpsVSign::dilation_positive);
  CHECK(flipped.at("rolling_100kPa").curve.eps_v.back() == -t.curve.eps_v.back());
}

TEST_CASE("bad measured files name the file and line", "[calibrate]") {
  const fs::path d = scratch("calibrate", "bad_files");
  const std::string prog = write(d, "p.csv", "# programme\ntest_id,sigma_r0_kPa,e0\nA,100,0.7\n").string();
  auto error_of = [&](const std::string& curves) {
    try {
      read_measured({write(d, "c.csv", curves).string()}, prog, EpsVSign::contraction_positive);
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string c = (d / "c.csv").string();
  CHECK(error_of("# x\ntest_id,eps_a_pct,eps_v_pct,sigma_r_kPa\nA,0,0,100\n") == c + ":2: no column sigma_v_kPa (or _MPa, _Pa)");
  CHECK(error_of("test_id,eps_a_pct,eps_v_pct,sigma_r_psi,sigma_v_kPa\nA,0,0,100,100\n").find(c + ":1: column sigma_r_psi: unknown stress unit") == 0);
  CHECK(error_of("test_id,eps_a,eps_v_pct,sigma_r_kPa,sigma_v_kPa\nA,0,0,100,100\n") == c + ":1: column eps_a: expected eps_a_pct (percent)");
  CHECK(error_of("test_id,eps_a_pct,eps_v_pct,sigma_r_kPa,sigma_v_kPa\nA,0,0,100,100\nA,x,0,100,120\n") ==
        c + ":3: eps_a_pct: expected a number, found \"x\"");
  CHECK(error_of("test_id,eps_a_pct,eps_v_pct,sigma_r_kPa,sigma_v_kPa\nA,1,0,100,100\nA,0.5,0,100,120\n").find(c + ":3: eps_a_pct runs backwards") == 0);
  // rows in reverse order: half or more below an earlier strain
  CHECK(error_of("test_id,eps_a_pct,eps_v_pct,sigma_r_kPa,sigma_v_kPa\nA,2,0,100,300\nA,1,0,100,200\nA,0,0,100,100\n").find(c + ":3: eps_a_pct runs backwards in test A over half") == 0);
  // another separator than the format's: the header is read as one cell, and said so
  CHECK(error_of("test_id;eps_a_pct;eps_v_pct;sigma_r_kPa;sigma_v_kPa\nA;0;0;100;100\n") ==
        c + ":1: no column test_id: the header is one cell separated by semicolons; the format is comma-separated (with a decimal point)");
  CHECK(error_of("test_id\teps_a_pct\teps_v_pct\tsigma_r_kPa\tsigma_v_kPa\nA\t0\t0\t100\t100\n").find(c + ":1: no column test_id: the header is one cell separated by tabs") == 0);
  CHECK(error_of("test_id,eps_a_pct,eps_v_pct,sigma_r_kPa,sigma_v_kPa\nB,0,0,100,100\n") ==
        (d / "p.csv").string() + ": test B (in " + c + ") has no programme row");
  // MPa and a true triaxial sigma_2 are read to Pa
  const auto ok = read_measured({write(d, "c.csv", "test_id,eps_a_pct,eps_v_pct,sigma_r_MPa,sigma_v_MPa,sigma_2_MPa\nA,0,0,0.1,0.1,0.1\n").string()},
                                prog, EpsVSign::dilation_positive);
  CHECK(ok.at("A").curve.sigma2.front() == 1e5);
}

// The readings within two wave transits of the model's shear start are counted and told;
// a start ramped over them, or no transit known, tells nothing.
TEST_CASE("readings within the model's start transient are told, with their strain", "[calibrate]") {
  TriaxialCurve m;
  m.eps_a = {0, 1e-4, 3e-4, 5e-4, 1e-3, 2e-3};
  const std::string note = start_transient_note("T1", m, 2e-4, 0, 0.1);
  INFO(note);
  CHECK(note.find("test T1: 2 of its readings lie within two wave transits of the model's shear start (eps_a <= 0.04 %, "
                  "a stress wave crossing the specimen once per 0.02 %)") != std::string::npos);
  CHECK(start_transient_note("T1", m, 2e-4, 0, 2e-4).find("1 of its readings") != std::string::npos);  // only those compared
  CHECK(start_transient_note("T1", m, 2e-4, 4e-4, 0.1).empty());  // ramped over both transits
  CHECK(start_transient_note("T1", m, 0, 0, 0.1).empty());        // no transit known (a run from before it)
  CHECK(start_transient_note("T1", m, 4e-5, 0, 0.1).empty());     // every reading beyond two transits
}

TEST_CASE("measured rows below an earlier strain (unloading, a test's end, digitising jitter) are left out and told", "[calibrate]") {
  const fs::path d = scratch("calibrate", "envelope_files");
  const std::string prog = write(d, "p.csv", "test_id,sigma_r0_kPa,e0\nA,100,0.7\nB,100,0.7\n").string();
  // A: loading to 2 %, an unloading-reloading loop back to 1 %, on to 4 %, then the
  // unloading at the test's end; B: plain
  const std::string curves = "test_id,eps_a_pct,eps_v_pct,sigma_r_kPa,sigma_v_kPa\n"
                             "A,0,0,100,100\nA,1,0.1,100,200\nA,2,0.1,100,280\nA,1.5,0.1,100,150\nA,1,0.1,100,110\n"
                             "A,1.8,0.1,100,260\nA,2,0.1,100,282\nA,3,0,100,300\nA,4,-0.2,100,305\nA,3.9,-0.2,100,120\n"
                             "B,0,0,100,100\nB,1,0,100,200\n";
  const std::string file = write(d, "c.csv", curves).string();
  const auto t = read_measured({file}, prog, EpsVSign::contraction_positive);
  const MeasuredTest& a = t.at("A");
  CHECK(a.curve.eps_a == std::vector<double>{0, 0.01, 0.02, 0.02, 0.03, 0.04});
  CHECK(a.curve.sigma1 == std::vector<double>{1e5, 2e5, 2.8e5, 2.82e5, 3e5, 3.05e5});
  CHECK(a.curve.eps_v.size() == 6);
  CHECK(a.rows_left_out == 4);
  CHECK(a.left_out_line == 5);
  CHECK(t.at("B").rows_left_out == 0);
  const auto notes = measured_notes(t);
  REQUIRE(notes.size() == 1);
  CHECK(notes[0] == "test A: 4 row(s) with eps_a below an earlier row's left out (the first at " + file +
                        ":5); the loading envelope of its 6 other rows is compared");
}

TEST_CASE("measured files as spreadsheets write them read as the plain format", "[calibrate]") {
  const fs::path d = scratch("calibrate", "spreadsheet_files");
  const std::string plain_curves = "# a test\ntest_id,eps_a_pct,eps_v_pct,sigma_r_kPa,sigma_v_kPa\nA,0,0,100,100\nA,1.5,-0.25,100,250.5\n";
  const std::string plain_programme = "test_id,sigma_r0_kPa,e0,Dr0_pct\nA,100,0.7,80\n";
  const auto plain = read_measured({write(d, "c.csv", plain_curves).string()}, write(d, "p.csv", plain_programme).string(),
                                   EpsVSign::contraction_positive);
  // a byte order mark, CRLF, quoted cells (one holding a comma in the test's name),
  // '+' signs, names in other letter cases, a trailing empty column and empty rows
  const std::string curves = "\xEF\xBB\xBF# a test\r\n\"Test_ID\",\"eps_a_pct\",EPS_V_PCT,sigma_r_kpa,sigma_v_KPA,\r\n"
                             "\"A, dense\",\"0\",0,+100,100,\r\n\"A, dense\", 1.5 ,-0.25,100,\"+250.5\",\r\n,,,,,\r\n";
  const std::string programme = "\xEF\xBB\xBFtest_id,Sigma_R0_kPa,e0,dr0_pct\r\n\"A, dense\",100,\"0.7\",80\r\n,,,\r\n";
  const auto sheet = read_measured({write(d, "c2.csv", curves).string()}, write(d, "p2.csv", programme).string(),
                                   EpsVSign::contraction_positive);
  REQUIRE(sheet.size() == 1);
  const MeasuredTest& a = plain.at("A");
  const MeasuredTest& b = sheet.at("A, dense");
  CHECK(b.curve.eps_a == a.curve.eps_a);
  CHECK(b.curve.eps_v == a.curve.eps_v);
  CHECK(b.curve.sigma1 == a.curve.sigma1);
  CHECK(b.curve.sigma3 == a.curve.sigma3);
  CHECK(b.sigma3_0 == a.sigma3_0);
  CHECK(b.e0 == a.e0);
  CHECK(b.relative_density == a.relative_density);
  // a quote doubled inside a quoted cell is one quote
  const auto quote = read_measured({write(d, "c3.csv", "test_id,eps_a_pct,eps_v_pct,sigma_r_kPa,sigma_v_kPa\n\"T\"\"1\",0,0,100,100\n").string()},
                                   write(d, "p3.csv", "test_id,sigma_r0_kPa,e0\n\"T\"\"1\",100,0.7\n").string(), EpsVSign::dilation_positive);
  CHECK(quote.count("T\"1") == 1);
  // a test with two programme rows is refused, naming both lines
  try {
    read_measured({(d / "c.csv").string()}, write(d, "p4.csv", "test_id,sigma_r0_kPa,e0\nA,100,0.7\nA,200,0.8\n").string(),
                  EpsVSign::dilation_positive);
    FAIL("no error");
  } catch (const DataError& e) {
    CHECK(std::string(e.what()) == (d / "p4.csv").string() + ":3: test A has a second programme row (the first on line 2)");
  }
}

TEST_CASE("the trace names a planted effect, none for noise, unexplained for what no candidate moves", "[calibrate]") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01(0, 1);
  const int m = 24;
  Eigen::MatrixXd a(m, 1), b(m, 1), declared(m, 1);
  Eigen::VectorXd orthogonal(m);
  for (int i = 0; i < m; ++i) {
    a(i, 0) = i % 2 ? 3.0 : -1.0;   // effect A's signature
    b(i, 0) = i < m / 2 ? 2.0 : 0;  // effect B's
    declared(i, 0) = 1.0;
    orthogonal[i] = (i % 4 < 2 ? 1.0 : -1.0) * (i < m / 2 ? 1 : -1) * 4;
  }
  const WeightBounds bounds = {{-1, 1}};
  Eigen::VectorXd noise(m);
  for (int i = 0; i < m; ++i) noise[i] = 0.5 * n01(rng);
  const std::vector<TraceCandidate> cands = {{"A", a}, {"B", b}};
  const TraceResult planted = trace_residual(2.5 * a.col(0) + noise, declared, bounds, cands);
  CHECK(planted.verdict == "A");
  CHECK(planted.ranking.front().name == "A");
  CHECK(planted.ranking.front().explained > 0.9);
  CHECK(planted.ranking.front().coefficients[0] == Approx(2.5).margin(0.1));
  const TraceResult quiet = trace_residual(noise, declared, bounds, cands);
  CHECK(quiet.verdict == "none");
  CHECK_FALSE(quiet.found_by_projection);
  // a weak effect: the residual as a whole within the noise (mean r^2 about 1.3, no entry
  // past 3), its projection onto A's column a chi2 reduction of about 24: A is named
  const TraceResult weak = trace_residual(0.45 * a.col(0) + noise, declared, bounds, cands);
  INFO("chi2 mean " << weak.chi2_mean << ", max " << weak.max_abs << ", A's reduction " << weak.ranking.front().reduction);
  CHECK_FALSE(weak.beyond_noise);
  CHECK(weak.verdict == "A");
  CHECK(weak.found_by_projection);
  const TraceResult other = trace_residual(orthogonal + noise, declared, bounds, cands);
  CHECK(other.beyond_noise);
  CHECK(other.verdict == "unexplained");
  // a declared weight beyond its bound is held there: a shift of 5 along the declared
  // column, with weights bounded by 1, leaves 4 of it
  const Eigen::VectorXd shift = 5 * declared.col(0);
  CHECK(unexplained_norm2(shift, declared, bounds) == Approx(16.0 * m).epsilon(1e-9));
  CHECK(unexplained_norm2(shift, declared) == Approx(0).margin(1e-9));
  // the residual's size: beyond the noise by its mean square (over 2) or by one entry
  // (over 3); the trace's is the same
  Eigen::VectorXd r3(3);
  r3 << 1, 2, -2.5;  // mean r^2 11.25 / 3 = 3.75, max 2.5
  CHECK(residual_size(r3).chi2_mean == Approx(3.75));
  CHECK(residual_size(r3).max_abs == 2.5);
  CHECK(residual_size(r3).beyond_noise);
  Eigen::VectorXd r6(6);
  r6 << 0.1, -3.2, 0.1, 0.1, 0.1, 0.1;  // mean r^2 1.72, one entry past 3
  CHECK(residual_size(r6).chi2_mean < 2);
  CHECK(residual_size(r6).beyond_noise);
  r3 << 1, -1.2, 1.1;  // within: mean r^2 1.28, max 1.2
  CHECK_FALSE(residual_size(r3).beyond_noise);
  CHECK(residual_size(Eigen::VectorXd()).chi2_mean == 0);
  CHECK(residual_size(noise).chi2_mean == quiet.chi2_mean);
  CHECK(residual_size(noise).max_abs == quiet.max_abs);
}

TEST_CASE("between alike refits, a lower error within the seeds' scatter leaves the projection's top", "[calibrate]") {
  // refit 0 is the projection's top. Over three packings the other is lower by 0.02 on
  // average but by +0.07, -0.04, +0.03: the paired mean 0.02, its standard error
  // sd(0.07, -0.04, 0.03) / sqrt 3 = 0.0321, so the margin is within two of it
  const RefitChoice noisy = choose_refit({{0.20, 0.25, 0.22}, {0.13, 0.29, 0.19}});
  CHECK(noisy.chosen == 0);
  CHECK(noisy.margin == Approx(0.02).margin(1e-12));
  CHECK(noisy.margin_noise == Approx(0.0321455).epsilon(1e-5));
  CHECK(noisy.mean_error[1] < noisy.mean_error[0]);
  CHECK(noisy.not_told_from == std::vector<size_t>{1});
  // the same mean margin on every packing is beyond its noise: the lower one is named
  const RefitChoice steady = choose_refit({{0.20, 0.25, 0.22}, {0.18, 0.23, 0.20}});
  CHECK(steady.chosen == 1);
  CHECK(steady.margin_noise == Approx(0.0).margin(1e-12));
  CHECK(steady.not_told_from.empty());
  // the lowest of three is compared, not the first lower one
  const RefitChoice three = choose_refit({{0.30, 0.31}, {0.25, 0.26}, {0.10, 0.11}});
  CHECK(three.chosen == 2);
  CHECK(three.not_told_from.empty());
  // the top lowest: it stands, margin 0
  const RefitChoice top = choose_refit({{0.10, 0.12}, {0.20, 0.21}});
  CHECK(top.chosen == 0);
  CHECK(top.margin == 0);
  // a refit's gain over the model it started from, paired per seed: 0.05, 0.01, 0.03 has
  // the mean 0.03 and the standard error sd / sqrt 3 = 0.02 / sqrt 3
  const auto [gain, gain_noise] = paired_margin({0.30, 0.25, 0.28}, {0.25, 0.24, 0.25});
  CHECK(gain == Approx(0.03).margin(1e-12));
  CHECK(gain_noise == Approx(0.02 / std::sqrt(3.0)).epsilon(1e-9));
  CHECK(paired_margin({0.3}, {0.2}).second == 0);
  CHECK(std::isinf(paired_margin({INFINITY, 0.2}, {0.1, 0.1}).first));
  // one seed: nothing to measure the scatter with, the lower error decides
  const RefitChoice one = choose_refit({{0.20}, {0.19}});
  CHECK(one.chosen == 1);
  CHECK(one.not_told_from == std::vector<size_t>{0});  // but not resolved: no scatter to resolve it against
  // a failed run of the top's point counts against it; of another's, against that one
  CHECK(choose_refit({{0.20, INFINITY}, {0.21, 0.22}}).chosen == 1);
  CHECK(choose_refit({{0.20, 0.22}, {0.10, INFINITY}}).chosen == 0);
}

TEST_CASE("a parameter's uncertainty from its sensitivities, and none where its step moved nothing", "[calibrate]") {
  // J^T J = diag(4, 16): one standard deviation 1/2 and 1/4 of a step
  Eigen::MatrixXd j(3, 2);
  j << 2, 0, 0, 4, 0, 0;
  std::vector<double> s = column_sigma(j);
  CHECK(s[0] == Approx(0.5).epsilon(1e-12));
  CHECK(s[1] == Approx(0.25).epsilon(1e-12));
  // two features each moved by both, in opposite senses: J^T J = 2 I, 1/sqrt 2 each
  Eigen::MatrixXd both(2, 2);
  both << 1, 1, 1, -1;
  for (double v : column_sigma(both)) CHECK(v == Approx(1 / std::sqrt(2.0)).epsilon(1e-12));
  // a step that moved no feature (rough walls past where every platen contact sticks):
  // not resolved, where the pseudo-inverse would say 0; the other keeps its 1/2
  j.col(1).setZero();
  s = column_sigma(j);
  CHECK(s[0] == Approx(0.5).epsilon(1e-12));
  CHECK(std::isnan(s[1]));
  // two parameters that move the features alike: neither resolved alone
  Eigen::MatrixXd alike(2, 2);
  alike << 1, 2, 2, 4;
  for (double v : column_sigma(alike)) CHECK(std::isnan(v));
}

TEST_CASE("the jackknife over seeds: the classical standard error for a mean, and read by hand on a curve's error", "[calibrate]") {
  // the mean of the per-seed values 0.05, 0.01, 0.03: the jackknife's SE is sd / sqrt 3
  // exactly, the paired margin's
  const std::vector<double> d = {0.05, 0.01, 0.03};
  auto mean_of = [&](const std::vector<size_t>& sub) {
    double s = 0;
    for (size_t j : sub) s += d[j];
    return s / static_cast<double>(sub.size());
  };
  const auto [m, se] = jackknife(3, mean_of);
  CHECK(m == Approx(0.03).margin(1e-12));
  CHECK(se == Approx(0.02 / std::sqrt(3.0)).epsilon(1e-9));
  // the error of a mean curve is no mean of per-seed errors: offsets -1, 1, 3 from the
  // measured curve give the mean curve's error |1|, and left out one at a time |2|, |1|,
  // |0|: SE^2 = 2/3 (1 + 0 + 1), where the per-seed errors 1, 1, 3 would say 5/3 +- 0.667
  const std::vector<double> x = {-1, 1, 3};
  const auto [e, e_se] = jackknife(3, [&](const std::vector<size_t>& sub) {
    double s = 0;
    for (size_t j : sub) s += x[j];
    return std::abs(s / static_cast<double>(sub.size()));
  });
  CHECK(e == Approx(1.0).margin(1e-12));
  CHECK(e_se == Approx(std::sqrt(4.0 / 3.0)).epsilon(1e-12));
  // one seed: no scatter to measure; a failed run decides and no SE is made of it
  CHECK(jackknife(1, mean_of).second == 0);
  const auto [failed, failed_se] = jackknife(3, [](const std::vector<size_t>&) { return INFINITY; });
  CHECK(std::isinf(failed));
  CHECK(failed_se == 0);
}

TEST_CASE("the bounded fit finds a known minimum within its tolerance", "[calibrate]") {
  const std::vector<FitParameter> p = {{"x", 0, 1, 0.5}, {"y", -2, 2, 0}};
  FitOptions o;
  o.max_evaluations = 60;
  o.tolerance = 1e-4;
  int calls = 0;
  const FitResult r = fit_parameters(
      p, [&](const std::vector<double>& x) { return ++calls, std::pow(x[0] - 0.3, 2) + std::pow(x[1] - 0.7, 2); }, o);
  CHECK(r.x[0] == Approx(0.3).margin(1e-3));
  CHECK(r.x[1] == Approx(0.7).margin(1e-3));
  CHECK(r.evaluations == calls);
  CHECK(calls <= 60);
  // a failed evaluation (+inf) is stepped away from
  const FitResult s = fit_parameters(
      {{"x", 0, 1, 0.9}}, [](const std::vector<double>& x) { return x[0] > 0.8 ? INFINITY : std::pow(x[0] - 0.4, 2); }, o);
  CHECK(s.x[0] == Approx(0.4).margin(1e-3));
  // on a log scale: a minimum at 3e9 in [1e8, 1e12], found to the tolerance of the
  // log-range (1e-4 of four decades: 0.1 %), where a linear scale's step of 2.5e11
  // would never resolve it; every point tried lies inside the bounds
  std::vector<double> tried;
  const FitResult g = fit_parameters({{"young", 1e8, 1e12, 1e10, true}}, [&](const std::vector<double>& x) {
    tried.push_back(x[0]);
    return std::pow(std::log(x[0] / 3e9), 2);
  }, o);
  CHECK(g.x[0] == Approx(3e9).epsilon(2e-3));
  for (double x : tried) CHECK((x >= 1e8 && x <= 1e12));
  CHECK_THROWS_AS(fit_parameters({{"young", 0, 1, 0.5, true}}, [](const std::vector<double>&) { return 0.0; }, o), std::invalid_argument);
  // what the error function throws comes out as it was thrown, after no more evaluations
  // (NLopt's own wrapper would make it an "nlopt failure")
  struct Stopped : std::runtime_error {
    Stopped() : std::runtime_error("stopped") {}
  };
  int until_stopped = 0;
  CHECK_THROWS_AS(fit_parameters({{"friction", 0.1, 1.2, 0.5, false}}, [&](const std::vector<double>& x) {
    if (++until_stopped == 3) throw Stopped();
    return std::pow(x[0] - 0.7, 2);
  }, o), Stopped);
  CHECK(until_stopped == 3);
}

TEST_CASE("hidden rolling resistance is traced by name, mu_r recovered, the error cut to a third, and bad input spares the result",
          "[calibrate][hidden]") {
  fs::path d;
  const Json c = calibrate_hidden("rolling", d, true);
  INFO(c["trace"].dump(1) << "\n" << c["after"].dump(1) << "\n" << c["errors"].dump(1));
  CHECK(c["trace"]["verdict"] == "rolling_resistance");
  CHECK(c["trace"]["alike_to_the_top"].is_array());
  const double mu_r = c["after"]["parameters"]["/material/rolling_friction"];
  CHECK(std::abs(mu_r / 0.3 - 1) <= 0.25);
  // the calibration's RMS error (the objective: stress ratio and eps_v curves) cut to a
  // third on the train tests, and to under a half on the validate test
  const Json& e = c["errors"];
  CHECK(e["after"]["train"]["overall"].get<double>() <= e["before"]["train"]["overall"].get<double>() / 3);
  CHECK(e["after"]["validate"]["overall"].get<double>() < e["before"]["validate"]["overall"].get<double>() / 2);
  CHECK(c["stress_ratio_rms"]["train"]["after"].get<double>() < c["stress_ratio_rms"]["train"]["before"].get<double>() / 2);
  CHECK(c["residual_final"]["beyond_noise"] == false);  // rolling resistance leaves the residual within the noise
  // the model's start transient: a stress wave crosses the cube of 216 grains, cbrt(216
  // (pi / 6) (1 + e0)) d50 long, while the platens strain it by that length times
  // I / sqrt(kappa) (lab/run.hpp); within 15 % (the grading's d^3 about d50^3). The data's
  // first reading past zero, at 0.1 %, lies beyond two of them: no note.
  for (const auto& [t, m] : c["mapping"].items()) {
    const double n = std::cbrt(216 * std::numbers::pi / 6 * (1 + m["e0_model"].get<double>()));
    const double expected = n * 5e-3 / std::sqrt(m["kappa"].get<double>());
    CAPTURE(t, m.dump());
    CHECK(std::abs(m["wave_transit_strain"].get<double>() / expected - 1) < 0.15);
    CHECK(2 * m["wave_transit_strain"].get<double>() < 1e-3);
  }
  for (const auto& n : c["data_notes"]) CHECK(n.get<std::string>().find("wave transits") == std::string::npos);
  CHECK(fs::exists(d / "cal" / "report.html"));
  // the page lists the data's notes, escaped: this result with one added, drawn again
  {
    Json noted = c;
    noted["data_notes"].push_back("test rolling_100kPa: 3 of its readings lie within two wave transits <of the start>");
    write_calibration_report(d / "noted", noted, {}, StressRatio::sigma1_over_sigma3, 0.05, false);
    const std::string page = read_text(d / "noted" / "report.html");
    CHECK(page.find("<li>test rolling_100kPa: 3 of its readings lie within two wave transits &lt;of the start&gt;</li>") !=
          std::string::npos);
    CHECK(page.find("<th>wave transit (%)</th>") != std::string::npos);
  }
  CHECK(fs::exists(d / "cal" / "plots" / "test_rolling_200kPa.png"));
  const std::string result = read_text(d / "cal" / "calibration.json");

  // bad input: exit 2 naming the JSON path or the file, nothing written over the result
  Json cfg = read_json_file((d / "rolling.json").string());
  auto refused = [&](const Json& bad, const std::string& says) {
    std::ofstream(d / "bad.json") << bad.dump(1);
    const CliResult b = granlab_cli({"calibrate", "bad.json", "-o", "cal"}, d);
    CAPTURE(says, b.err);
    CHECK(b.status == 2);
    CHECK(b.err.find(says) != std::string::npos);
    CHECK(read_text(d / "cal" / "calibration.json") == result);
  };
  Json bad = cfg;
  bad["fit"]["parameters"]["/material/friction"]["bounds"] = {1.2, 0.1};
  refused(bad, "/fit/parameters/~1material~1friction/bounds: the bounds are reversed");
  bad = cfg;
  bad["fit"]["parameters"]["/material/frictoin"] = {{"bounds", {0, 1}}};
  refused(bad, "/material/frictoin names nothing in the model");
  bad = cfg;
  bad["measured"]["tests"]["rolling_999kPa"] = "validate";
  refused(bad, "/measured/tests/rolling_999kPa: no such test in the curve files");
  bad = cfg;
  bad["measured"].erase("eps_v");
  refused(bad, "/measured/eps_v: required key is missing");
  std::ofstream(d / "noprog.csv") << "test_id,sigma_r0_kPa,e0\nrolling_100kPa,100,0.9\n";
  bad = cfg;
  bad["measured"]["programme"] = "noprog.csv";
  refused(bad, "has no programme row");
}

TEST_CASE("hidden rough walls, which the trace's features tie with rolling resistance, are told apart by refitting both",
          "[calibrate][hidden]") {
  // platen.csv: the declared model with wall friction 0.4 (make_data.py). Both candidates
  // raise the stress ratio and the dilation; the projection ranks them within its
  // uncertainty (0.945 against 0.927), so both are refitted; rough walls, the projection's
  // top, also has the lower error after its refit (0.150 against 0.214 with rolling).
  fs::path d;
  const Json c = calibrate_hidden("platen", d);
  INFO(c["trace"].dump(1) << "\n" << c["after"].dump(1) << "\n" << c["errors"].dump(1));
  const Json& t = c["trace"];
  CHECK(t["decided_by"] == "refit");
  REQUIRE(t["refits"].size() == 2);
  CHECK(t["verdict"] == "platen_friction");
  CHECK(c["after"]["effect"] == "platen_friction");
  double lowest = INFINITY;
  for (const Json& f : t["refits"]) lowest = std::min(lowest, f["train_error"].get<double>());
  CHECK(c["errors"]["after"]["train"]["overall"].get<double>() == lowest);
  CHECK(c["errors"]["after"]["train"]["overall"].get<double>() < c["errors"]["before"]["train"]["overall"].get<double>() / 2);
  CHECK(c["stress_ratio_rms"]["validate"]["after"].get<double>() < c["stress_ratio_rms"]["validate"]["before"].get<double>());
  // with "refit_alike": false the projection's top stands, refitted alone (into the same
  // folder: its cached runs serve it)
  Json cfg = read_json_file((d / "platen.json").string());
  cfg["refit_alike"] = false;
  std::ofstream(d / "top_only.json") << cfg.dump(1);
  REQUIRE(granlab_cli({"calibrate", "top_only.json", "-o", "cal", "--no-plots"}, d).status == 0);
  const Json o = read_json_file((d / "cal" / "calibration.json").string());
  CHECK(o["trace"]["decided_by"] == "projection");
  CHECK(o["trace"]["refits"].size() == 1);
  CHECK(o["trace"]["verdict"] == t["projection_top"]);
  cfg["refit_alike"] = "yes";
  std::ofstream(d / "bad.json") << cfg.dump(1);
  const CliResult b = granlab_cli({"calibrate", "bad.json", "-o", "bad"}, d);
  CHECK(b.status == 2);
  CHECK(b.err.find("/refit_alike: expected true or false") != std::string::npos);
}

TEST_CASE("hidden clump shape is traced by name among rolling resistance and rough walls, and the error more than halved",
          "[calibrate][hidden]") {
  // shape.csv: the declared model with seed 004's P2 clumps for its spheres (make_data.py);
  // the shape candidate switches the template and has no parameter of its own
  fs::path d;
  const Json c = calibrate_hidden("shape", d);
  INFO(c["trace"].dump(1) << "\n" << c["after"].dump(1) << "\n" << c["errors"].dump(1));
  CHECK(c["trace"]["verdict"] == "particle_shape");
  CHECK(c["trace"]["ranking"][0]["effect"] == "particle_shape");
  const Json& e = c["errors"];
  CHECK(e["after"]["train"]["overall"].get<double>() < e["before"]["train"]["overall"].get<double>() / 2);
  CHECK(e["after"]["validate"]["overall"].get<double>() < e["before"]["validate"]["overall"].get<double>() / 2);
}

TEST_CASE("a hidden sigma3 membrane is named by its refit on the held-out seeds, and traced by the volume's path",
          "[calibrate][hidden]") {
  // membrane.csv: the declared model sheared with a flexible membrane for its two lateral
  // walls (make_data.py): the membrane's grains settle into the walls' looser layer and
  // the specimen contracts (eps_v at the end 1.2-2.3 % against the walls' 0.1-0.4 %). In
  // the six default features the switched candidate's one probe on the fit seed explains
  // 0.26 +- 0.13 of the residual, short of the significance bar, while the residual is
  // beyond the noise: the projection's top is refitted all the same, and its gain on the
  // held-out seeds' mean curve, some hundred times its standard error, names it (before
  // that refit was tried the verdict was `unexplained`). Traced in the volume's path
  // before the peak as well (eps_v / eps_a to E50's strain: -0.73 at 100 kPa against the
  // walls' -0.16, whose seeds scatter by 0.05), the membrane's probe explains half the
  // residual, significant: the projection names it.
  fs::path d;
  const Json c = calibrate_hidden("membrane", d);
  auto named_with_friction = [](const Json& c) {
    const Json& t = c["trace"];
    INFO(t.dump(1) << "\n" << c["after"].dump(1) << "\n" << c["errors"].dump(1));
    CHECK(t["beyond_noise"] == true);
    CHECK(t["verdict"] == "sigma3_boundary_membrane");
    CHECK(t["gain_over_seeds"]["beyond_noise"] == true);
    // the truth's friction, 0.5, within 25 % (refitted: 0.4995; the declared fit's 0.28)
    CHECK(c["after"]["parameters"]["/material/friction"].get<double>() == Approx(0.5).epsilon(0.25));
    const Json& e = c["errors"];
    CHECK(e["after"]["train"]["overall"].get<double>() < e["before"]["train"]["overall"].get<double>() / 2);
    CHECK(e["after"]["validate"]["overall"].get<double>() < e["before"]["validate"]["overall"].get<double>() / 2);
  };
  {
    const Json& t = c["trace"];
    INFO(t.dump(1));
    CHECK(t["features"].size() == 6);
    CHECK(c["features"]["membrane_100kPa"]["eps_v/eps_a_50"]["traced"] == false);
    CHECK(t["projection_top"] == "unexplained");
    CHECK(t["found_by_refit"] == true);
    CHECK(t["decided_by"] == "refit");
    named_with_friction(c);
  }
  // the same data traced in all seven features: every run is cached in cal/runs, so only
  // the trace differs
  Json cfg = read_json_file((d / "membrane.json").string());
  cfg["features"] = feature_names();
  std::ofstream(d / "membrane7.json") << cfg.dump(1);
  const CliResult r = granlab_cli({"calibrate", "membrane7.json", "-o", "cal", "--no-plots"}, d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  const Json c7 = read_json_file((d / "cal" / "calibration.json").string());
  {
    const Json& t = c7["trace"];
    INFO(t.dump(1));
    CHECK(t["features"].size() == static_cast<size_t>(kFeatureCount));
    CHECK(t["projection_top"] == "sigma3_boundary_membrane");
    CHECK(t["found_by_refit"] == false);
    CHECK(t["decided_by"] == "projection");
    named_with_friction(c7);
  }
}

TEST_CASE("an effect whose refit ends back at the declared model is not named: the residual stays unexplained",
          "[calibrate][hidden]") {
  // hertz_seed12.csv: Hertz-Mindlin data on packing seed 12 (make_data.py), calibrated with
  // rolling resistance and rough walls only. The projection names rolling resistance (and
  // rough walls alike), beyond the noise; both refits end at their off values, mu_r = 0
  // and wall friction 0, with the declared fit's train error, so neither is named
  fs::path d;
  const Json c = calibrate_hidden("hertz_seed12", d);
  const Json& t = c["trace"];
  INFO(t.dump(1) << "\n" << c["errors"].dump(1));
  CHECK(t["beyond_noise"] == true);
  CHECK(t["projection_top"] == "rolling_resistance");
  CHECK(t["verdict"] == "unexplained");
  CHECK(t["decided_by"] == "refit");
  CHECK(t["refit_lowered_error"] == false);
  REQUIRE(t["refits"].size() == 2);
  const double before = c["errors"]["before"]["train"]["overall"].get<double>();
  for (const Json& r : t["refits"]) CHECK(r["train_error"].get<double>() >= before);
  CHECK(c["after"].is_null());
  CHECK(c["errors"]["after"]["train"]["overall"].get<double>() == before);
  std::ifstream in(d / "cal" / "report.html");
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(html.find("none lowered the fitted model's train error") != std::string::npos);
}

TEST_CASE("a control made with the declared model itself is traced to none", "[calibrate][hidden]") {
  fs::path d;
  const Json c = calibrate_hidden("control", d);
  INFO(c["trace"].dump(1) << "\n" << c["declared"].dump(1));
  CHECK(c["trace"]["verdict"] == "none");
  CHECK(c["after"].is_null());  // nothing added: the errors after are those before
  CHECK(c["stress_ratio_rms"]["validate"]["after"] == c["stress_ratio_rms"]["validate"]["before"]);
  // one 216-sphere packing does not pin the friction (CALIBRATION.md, session 38): the
  // range within the noise says so, and the truth (0.45) is not told apart from the fit
  const Json& g = c["declared"]["parameters"]["/material/friction"]["within_noise"];
  INFO(g.dump());
  CHECK((g["told_apart_below"].is_null() || g["told_apart_below"].get<double>() < 0.45));
  CHECK((g["told_apart_above"].is_null() || g["told_apart_above"].get<double>() > 0.45));
}

TEST_CASE("a control on 1,000 spheres is traced to none and its friction fitted within 10 %", "[calibrate][hidden]") {
  // examples/calibration/large/control_1000.json: the declared model sheared at friction
  // 0.45, each test the mean curve of eight packings (seeds 11-18); the model's error that
  // of its mean over fit seeds 1-3, each test prepared once per seed. At 216 spheres one
  // packing scatters by more than the friction moves the curves (+62 %, CALIBRATION.md)
  fs::path d;
  const Json c = calibrate_set(fs::path(GRANLAB_SOURCE_DIR) / "examples" / "calibration" / "large", "control_1000",
                               "model_1000.json", d);
  INFO(c["trace"].dump(1) << "\n" << c["declared"].dump(1));
  CHECK(c["trace"]["verdict"] == "none");
  CHECK(c["after"].is_null());
  const double mu = c["declared"]["parameters"]["/stages/2/friction"]["value"];
  CHECK(std::abs(mu / 0.45 - 1) <= 0.10);
  // its uncertainty from the seeds' scatter covers the distance to the truth
  CHECK(std::abs(mu - 0.45) <= 2 * c["declared"]["parameters"]["/stages/2/friction"]["uncertainty"].get<double>());
  // the fit's evaluations within the noise of the fitted point's features: the truth is
  // not told apart, and the data tell apart evaluations farther off (a range that took
  // every evaluation would say nothing)
  const Json& g = c["declared"]["parameters"]["/stages/2/friction"]["within_noise"];
  INFO(g.dump());
  CHECK((g["told_apart_below"].is_null() || g["told_apart_below"].get<double>() < 0.45));
  CHECK((g["told_apart_above"].is_null() || g["told_apart_above"].get<double>() > 0.45));
  CHECK((g["low_bounded"].get<bool>() || g["high_bounded"].get<bool>()));
  CHECK(g["evaluations"].get<int>() < g["of"].get<int>());
}

namespace {

// A stand-in for the engine, for the loop's own logic at no cost: a run's curve is a
// closed form of its model's friction, rolling resistance, clump template and wall
// friction, with a packing seed's scatter, written as the run folder the engine would
// write (macro.csv, summary.json and the manifest). Each candidate moves the six features
// its own way: rolling resistance the peak, its strain and the dilation; the clumps the
// stress ratio at the end and the dilation; rough walls the peak and its strain; the
// friction everything; a stiffer contact law an earlier, stiffer peak: a linear law's kn
// alike at every pressure, a Hertz-Mindlin one's stiffness growing as young^(2/3)
// sigma3^(1/3) (as the declared kn at 100 kPa with young 1.35e11).
TriaxialCurve surrogate_curve(const Json& c, double* e0 = nullptr) {
  const double mu = c["material"]["friction"], wall = c["wall_material"]["friction"];
  const double mu_r = c["material"].value("rolling_friction", 0.0);
  const double clumps = c["specimen"]["templates"].contains("P2") ? 1 : 0;
  const double s3 = c["stages"][2]["stress"];
  const double stiffness = c["material"].value("model", "linear") == "hertz_mindlin"
                               ? std::pow(c["material"]["young"].get<double>() / 1.35e11, 2.0 / 3) * std::cbrt(s3 / 1e5)
                               : c["material"]["kn"].get<double>() / 2e6;
  std::mt19937_64 rng(static_cast<uint64_t>(c["specimen"]["seed"].get<long>()) * 7919 + static_cast<uint64_t>(s3));
  std::normal_distribution<double> n01(0, 1);
  const double pressure = std::pow(s3 / 1e5, -0.03);
  const double peak = (3.2 + 3.0 * mu + 4.0 * mu_r + 1.2 * wall) * pressure * (1 + 0.01 * n01(rng));
  const double end = (2.6 + 2.0 * mu + 1.0 * clumps + 0.3 * mu_r + 0.2 * wall) * pressure * (1 + 0.01 * n01(rng));
  const double at = (0.012 + 0.02 * mu_r + 0.008 * wall - 0.003 * clumps) / std::sqrt(stiffness) * (1 + 0.02 * n01(rng));
  const double dilation = (0.3 + 0.5 * mu + 1.2 * mu_r + 0.25 * clumps) * (1 + 0.03 * n01(rng));
  if (e0) *e0 = 0.62 + 0.005 * n01(rng);
  TriaxialCurve k;
  double ev = 0;
  for (int i = 0; i <= 200; ++i) {
    const double e = 2.5e-4 * i, x = e / at;
    const double ratio = x <= 1 ? 1 + (peak - 1) * x * std::exp(1 - x) : end + (peak - end) * std::exp(-0.5 * (x - 1) * (x - 1));
    if (i > 0)
      ev += 2.5e-4 * (-0.3 + (dilation + 0.3) / (1 + std::exp(-(e - 0.5 * at) / (0.1 * at))) * std::exp(-std::max(0.0, e - at) / 0.03));
    k.eps_a.push_back(e);
    k.eps_v.push_back(ev);
    k.sigma1.push_back(ratio * s3);
    k.sigma3.push_back(s3);
  }
  return k;
}

int surrogate_runner(const std::vector<CampaignRun>& runs, const Json&, const std::string& dir, const CampaignOptions&) {
  for (const CampaignRun& r : runs) {
    const fs::path d = fs::path(dir) / r.name;
    if (fs::exists(d / kManifestFile)) continue;
    fs::create_directories(d);
    double e0 = 0;
    const TriaxialCurve k = surrogate_curve(r.config, &e0);
    std::ofstream m(d / "macro.csv");
    m << "stage,eps1,eps_v,sigma1,sigma2,sigma3\n";
    for (size_t i = 0; i < k.size(); ++i)
      m << "shear," << k.eps_a[i] << ',' << k.eps_v[i] << ',' << k.sigma1[i] << ',' << k.sigma3[i] << ',' << k.sigma3[i] << '\n';
    m.close();
    std::ofstream(d / "summary.json") << Json{{"e0", e0}}.dump();
    write_manifest(d);
  }
  return 0;
}

// The candidates of shape.json (rolling resistance, rough walls, seed 004's P2 clumps)
// calibrated against the surrogate's curves of `truth` (the declared model changed) on
// packing seed 11, at 100 and 300 kPa (train) and 200 kPa (validate) unless `kpa_series`
// says otherwise (train, train, validate), with `edit` applied to the calibration file;
// its calibration.json.
Json calibrate_surrogate(const std::string& name, const std::function<void(Json&)>& truth, const std::function<void(Json&)>& edit,
                         const CampaignRunner& runner = surrogate_runner, std::array<int, 3> kpa_series = {100, 300, 200}) {
  const fs::path d = scratch("calibrate", name);
  fs::copy(kData / "model.json", d / "model.json");
  const Json model = read_json_file((kData / "model.json").string());
  std::ofstream curves(d / "curves.csv"), programme(d / "programme.csv");
  curves << "test_id,eps_a_pct,eps_v_pct,sigma_r_kPa,sigma_v_kPa\n";
  programme << "test_id,sigma_r0_kPa,e0\n";
  for (int kpa : kpa_series) {
    Json c = model;
    truth(c);
    c["specimen"]["seed"] = 11;
    c["stages"][0]["stress"] = c["stages"][2]["stress"] = kpa * 1e3;
    double e0 = 0;
    const TriaxialCurve k = surrogate_curve(c, &e0);
    const std::string id = std::to_string(kpa) + "kPa";
    for (size_t i = 0; i < k.size(); i += 4)
      curves << id << ',' << 100 * k.eps_a[i] << ',' << -100 * k.eps_v[i] << ',' << kpa << ',' << k.sigma1[i] / 1e3 << '\n';
    programme << id << ',' << kpa << ',' << e0 << '\n';
  }
  curves.close();
  programme.close();
  Json cal = read_json_file((kData / "shape.json").string());
  cal["measured"]["curves"] = "curves.csv";
  cal["measured"]["programme"] = "programme.csv";
  const auto id = [&](size_t k) { return std::to_string(kpa_series[k]) + "kPa"; };
  cal["measured"]["tests"] = {{id(0), "train"}, {id(1), "train"}, {id(2), "validate"}};
  edit(cal);
  std::ofstream(d / "cal.json") << cal.dump(1);
  CalibrateOptions opt;
  opt.plots = false;
  opt.runner = runner;
  REQUIRE(run_calibration((d / "cal.json").string(), (d / "out").string(), opt) == 0);
  return read_json_file((d / "out" / "calibration.json").string());
}

void hidden_rolling_and_clumps(Json& c) {
  c["material"]["rolling_friction"] = 0.3;
  c["specimen"]["templates"] = read_json_file((kData / "shape.json").string())["effects"]["particle_shape"]["set"]["/specimen/templates"];
}

}  // namespace

TEST_CASE("a calibration stopped by a signal stops, writes nothing over its result, and continues when run again",
          "[calibrate]") {
  // the surrogate's rolling-resistance data calibrated, then again into the same folder
  // with its runs gone and a runner that reports its third batch stopped (as
  // run_campaign does when SIGTERM reaches its runs), then again with the surrogate
  const Json done = calibrate_surrogate("interrupted", [](Json& m) { m["material"]["rolling_friction"] = 0.3; }, [](Json&) {});
  const fs::path d = fs::path(done["calibration_file"].get<std::string>()).parent_path();
  const std::string result = read_text(d / "out" / "calibration.json");
  fs::remove_all(d / "out" / "runs");
  CalibrateOptions opt;
  opt.plots = false;
  int batches = 0;
  opt.runner = [&](const std::vector<CampaignRun>& runs, const Json& j, const std::string& dir, const CampaignOptions& o) {
    if (++batches == 3) return kInterruptedStatus;
    return surrogate_runner(runs, j, dir, o);
  };
  CHECK(run_calibration((d / "cal.json").string(), (d / "out").string(), opt) == kInterruptedStatus);
  CHECK(batches == 3);  // no batch after the stopped one
  CHECK(read_text(d / "out" / "calibration.json") == result);
  // run again: the same result, to the byte
  opt.runner = surrogate_runner;
  REQUIRE(run_calibration((d / "cal.json").string(), (d / "out").string(), opt) == 0);
  CHECK(read_text(d / "out" / "calibration.json") == result);
}

TEST_CASE("two hidden effects are traced round after round: each named once, then the residual is within the noise",
          "[calibrate]") {
  // the surrogate's data with rolling resistance mu_r = 0.3 and the P2 clumps (friction
  // 0.5), calibrated with up to three rounds
  const Json c = calibrate_surrogate("two_effects", hidden_rolling_and_clumps, [](Json& cal) { cal["rounds"] = 3; });
  INFO(c["rounds"].dump(1));
  const Json& rounds = c["rounds"];
  REQUIRE(rounds.size() == 3);
  std::set<std::string> named = {c["verdicts"][0], c["verdicts"][1]};
  CHECK(c["verdicts"].size() == 2);
  CHECK(named == std::set<std::string>{"rolling_resistance", "particle_shape"});
  CHECK(rounds[0]["verdict"] == c["trace"]["verdict"]);
  CHECK(rounds[1]["with"] == Json::array({c["verdicts"][0]}));
  CHECK(rounds[2]["verdict"] == "none");
  CHECK(c["stopped"] == "the residual is within the noise");
  // round 2's model starts where round 1's refit ended, and each round lowers the error
  CHECK(rounds[1]["train_error"]["before"] == rounds[0]["train_error"]["after"]);
  for (size_t k = 0; k < 2; ++k) CHECK(rounds[k]["train_error"]["after"].get<double>() < rounds[k]["train_error"]["before"].get<double>());
  // and beyond the seeds' scatter: the gain on the mean curve over the noise seeds, which
  // neither fit saw (the fit seed 5 is run too, for the per-seed gain written beside it)
  for (const Json* t : {&c["trace"], &rounds[1]["trace"]}) {
    const Json& g = (*t)["gain_over_seeds"];
    CHECK(g["beyond_noise"] == true);
    CHECK(g["seeds"] == Json::array({5, 6, 7}));
    CHECK(g["held_out"]["seeds"] == Json::array({6, 7}));
    CHECK(g["margin"].get<double>() > 2 * g["margin_noise"].get<double>());
    CHECK(g["margin"].get<double>() ==
          Approx(g["held_out"]["error_before"].get<double>() - g["held_out"]["error_after"].get<double>()).epsilon(1e-12));
  }
  // a named effect's refitted parameters have their uncertainty from the sensitivities at
  // the refit's point: the same runs the next round starts from, so round 1's equal round
  // 2's own to the bit; the final model's are there too
  for (const auto& [name, v] : rounds[1]["parameters"].items()) {
    INFO(name);
    CHECK(rounds[0]["after"]["uncertainty"][name] == v["uncertainty"]);
    CHECK(v["uncertainty"].get<double>() > 0);
  }
  CHECK(c["after"]["uncertainty"].size() == c["after"]["parameters"].size());
  for (const auto& [name, v] : c["after"]["uncertainty"].items()) CHECK(std::isfinite(v.get<double>()));
  // the final model holds both effects and every parameter near the truth
  const Json& p = c["after"]["parameters"];
  CHECK(std::abs(p["/material/rolling_friction"].get<double>() / 0.3 - 1) <= 0.1);
  CHECK(std::abs(p["/material/friction"].get<double>() / 0.5 - 1) <= 0.1);
  CHECK(c["after"]["settings"].contains("/specimen/templates"));
  const Json& e = c["errors"];
  CHECK(e["after"]["train"]["overall"] == rounds[1]["train_error"]["after"]);
  CHECK(e["after"]["train"]["overall"].get<double>() < e["before"]["train"]["overall"].get<double>() / 5);
  CHECK(e["after"]["validate"]["overall"].get<double>() < e["before"]["validate"]["overall"].get<double>() / 4);
  // what a named effect leaves is the next round's residual, read from the same runs: the
  // first effect leaves the second beyond the noise, both leave the residual within it
  for (size_t k = 0; k < 2; ++k) {
    // (round 1's trace is the top-level one)
    const Json& after = k == 0 ? c["trace"]["residual_after"] : rounds[k]["trace"]["residual_after"];
    const Json& next = rounds[k + 1]["trace"];
    CHECK(after["chi2_mean"] == next["chi2_mean"]);
    CHECK(after["max_abs"] == next["max_abs"]);
    CHECK(after["beyond_noise"] == next["beyond_noise"]);
    CHECK(after["remaining"] == next["remaining"]);
  }
  CHECK(c["trace"]["residual_after"]["beyond_noise"] == true);
  CHECK(c["residual_final"] == rounds[1]["trace"]["residual_after"]);
  CHECK(c["residual_final"]["beyond_noise"] == false);

  // one round (the default): the first effect alone, the errors after are its refit's
  const Json one = calibrate_surrogate("two_effects_one_round", hidden_rolling_and_clumps, [](Json&) {});
  CHECK(one["verdicts"] == Json::array({c["verdicts"][0]}));
  CHECK(one["rounds"].size() == 1);
  CHECK(one["stopped"] == "the rounds asked for are done");
  CHECK(one["errors"]["after"]["train"]["overall"] == rounds[0]["train_error"]["after"]);
  CHECK(one["trace"] == c["trace"]);
  // and what it leaves is said: beyond the noise, the second effect's features named
  CHECK(one["residual_final"] == c["trace"]["residual_after"]);
  CHECK(one["residual_final"]["beyond_noise"] == true);
  const std::string page = read_text(fs::path(one["calibration_file"].get<std::string>()).parent_path() / "out" / "report.html");
  CHECK(page.find("refitted, the residual is <b>beyond</b> the noise") != std::string::npos);
  CHECK(page.find("<h2>The tests on the model</h2>") != std::string::npos);
  CHECK(page.find("<tr><td>100kPa</td><td>train</td><td>100</td>") != std::string::npos);  // its mapping row
  // a single hidden effect: named in round 1, round 2 finds the residual within the noise
  const Json single = calibrate_surrogate("one_effect", [](Json& m) { m["material"]["rolling_friction"] = 0.3; },
                                          [](Json& cal) { cal["rounds"] = 3; });
  CHECK(single["verdicts"] == Json::array({"rolling_resistance"}));
  REQUIRE(single["rounds"].size() == 2);
  CHECK(single["rounds"][1]["verdict"] == "none");
  CHECK(single["trace"]["residual_after"]["beyond_noise"] == false);
  CHECK(single["residual_final"] == single["trace"]["residual_after"]);
}

TEST_CASE("an effect that takes a declared parameter's place: Hertz-Mindlin contacts where a linear kn is fitted",
          "[calibrate]") {
  // the surrogate's data with Hertz-Mindlin contacts (young 3e10); the declared model fits
  // the friction and a linear law's kn, its ks following at the model's ratio; the Hertz
  // candidate's young replaces kn. What tells Hertz apart is how the stiffness changes
  // from 25 to 1600 kPa (fourfold for Hertz), which no single kn follows.
  static std::vector<double> ks_over_kn, kn_asked;  // of every linear run the calibration asked for
  ks_over_kn.clear(), kn_asked.clear();
  const Json hertz = {{"model", "hertz_mindlin"}, {"density", 2650}, {"young", 1.35e11}, {"poisson", 0.25},
                      {"friction", 0.5}, {"restitution", 0.8}};
  auto truth = [&](Json& m) { m["material"] = hertz, m["material"]["young"] = 3e10; };
  auto with_hertz = [&](Json& cal) {
    cal["fit"]["parameters"]["/material/kn"] = {{"bounds", {2e5, 2e7}}, {"start", 2e6}, {"scale", "log"}, {"scales", {"/material/ks"}}};
    cal["fit"]["max_evaluations"] = 16;
    Json walls = hertz;
    walls.erase("density"), walls["friction"] = 0.0;
    cal["effects"]["hertz_mindlin"] = {{"set", {{"/material", hertz}, {"/wall_material", walls}}}, {"replaces", {"/material/kn"}},
                                       {"parameters", {{"/material/young", {{"bounds", {1e9, 5e11}}, {"start", 1.35e11}, {"probe", 5e10}, {"scale", "log"}}}}}};
  };
  const Json c = calibrate_surrogate("replaces", truth, with_hertz, [](const std::vector<CampaignRun>& runs, const Json& j,
                                                                   const std::string& dir, const CampaignOptions& o) {
    for (const CampaignRun& r : runs)
      if (r.config["material"].contains("kn")) {
        kn_asked.push_back(r.config["material"]["kn"].get<double>());
        ks_over_kn.push_back(r.config["material"]["ks"].get<double>() / kn_asked.back());
      }
    return surrogate_runner(runs, j, dir, o);
  }, {25, 1600, 200});
  INFO(c["trace"].dump(1));
  CHECK(c["verdicts"] == Json::array({"hertz_mindlin"}));
  // the declared kn is fitted, its ks following at model.json's 1.3e6 / 2e6
  REQUIRE_FALSE(ks_over_kn.empty());
  for (double r : ks_over_kn) CHECK(r == Approx(0.65).epsilon(1e-12));
  CHECK(c["declared"]["parameters"].contains("/material/kn"));
  // its sensitivity is measured a factor (2e7 / 2e5)^0.1 from the fitted kn: on its log scale
  const double kn = c["declared"]["parameters"]["/material/kn"]["value"];
  CHECK(std::any_of(kn_asked.begin(), kn_asked.end(), [&](double k) { return k == Approx(kn * std::pow(100.0, 0.1)).epsilon(1e-12); }));
  CHECK(c["declared"]["parameters"]["/material/kn"]["uncertainty"].get<double>() < 0.2 * kn);
  // the refit: young and the friction, kn left out (its Hertz material has none)
  const Json& p = c["after"]["parameters"];
  CHECK_FALSE(p.contains("/material/kn"));
  CHECK(std::abs(p["/material/young"].get<double>() / 3e10 - 1) <= 0.25);
  CHECK(std::abs(p["/material/friction"].get<double>() / 0.5 - 1) <= 0.1);
  CHECK_FALSE(c["after"]["settings"].contains("/material/kn"));
  const Json& e = c["errors"];
  // the fitted kn took up the stiffness's level, so the error before is small already
  // (0.106 here): what remains after is the surrogate's scatter (0.047)
  CHECK(e["after"]["train"]["overall"].get<double>() < 0.6 * e["before"]["train"]["overall"].get<double>());

  // the reader: replaces names a declared parameter; scales names a number of the model;
  // a "set" that removes a declared parameter must say it replaces it
  const fs::path d = scratch("calibrate", "replaces_refused");
  for (const char* f : {"shape.json", "shape.csv", "shape_programme.csv", "model.json"}) fs::copy(kData / f, d / f);
  const Json good = read_json_file((d / "shape.json").string());
  auto refused = [&](const std::function<void(Json&)>& edit, const std::string& path, const std::string& what) {
    Json cal = good;
    with_hertz(cal);
    edit(cal);
    std::ofstream(d / "bad.json") << cal.dump(1);
    const CliResult b = granlab_cli({"calibrate", "bad.json", "-o", "out"}, d);
    CHECK(b.status == 2);
    CHECK(b.err.find(path) != std::string::npos);
    CHECK(b.err.find(what) != std::string::npos);
    CHECK_FALSE(fs::exists(d / "out"));
  };
  refused([](Json& cal) { cal["effects"]["hertz_mindlin"]["replaces"] = {"/material/ks"}; },
          "/effects/hertz_mindlin/replaces/0", "not one");
  refused([](Json& cal) { cal["effects"]["hertz_mindlin"].erase("replaces"); }, "/effects/hertz_mindlin",
          "\"replaces\"");
  refused([](Json& cal) { cal["fit"]["parameters"]["/material/kn"]["scales"] = {"/material/kt"}; },
          "/fit/parameters/~1material~1kn/scales/0", "names no number");
  refused([](Json& cal) { cal["effects"]["rolling_resistance"]["parameters"]["/material/rolling_friction"]["scales"] = {"/material/ks"}; },
          "/effects/rolling_resistance/parameters/~1material~1rolling_friction/scales", "scales nothing");
  refused([](Json& cal) { cal["effects"]["hertz_mindlin"]["replaces"] = {"/material/kn", "/material/friction"}; },
          "/effects/hertz_mindlin/replaces", "every declared parameter");
}

TEST_CASE("a candidate whose change cannot join an effect named before is left out of the next round, and said so",
          "[calibrate]") {
  // a stiffer linear law hidden; the candidates: its kn, and Hertz-Mindlin contacts, whose
  // material has no kn. Round 1 names the stiffness; in round 2 Hertz with the fitted kn
  // is no valid run, so it is left out with the reader's reason
  const Json c = calibrate_surrogate("left_out", [](Json& m) { m["material"]["kn"] = 4e6; }, [](Json& cal) {
    cal["rounds"] = 2;
    cal["effects"] = {
        {"contact_stiffness", {{"parameters", {{"/material/kn", {{"bounds", {1e6, 8e6}}, {"start", 2e6}, {"probe", 3e6}, {"scale", "log"}}}}}}},
        {"hertz_mindlin", {{"set", {{"/material", {{"model", "hertz_mindlin"}, {"density", 2650}, {"young", 1.35e11},
                                                   {"poisson", 0.25}, {"friction", 0.5}, {"restitution", 0.8}}},
                                     {"/wall_material", {{"model", "hertz_mindlin"}, {"young", 1.35e11}, {"poisson", 0.25},
                                                         {"friction", 0.0}, {"restitution", 0.8}}}}}}}};
  });
  INFO(c["rounds"].dump(1));
  CHECK(c["verdicts"] == Json::array({"contact_stiffness"}));
  CHECK(std::abs(c["after"]["parameters"]["/material/kn"].get<double>() / 4e6 - 1) <= 0.1);
  REQUIRE(c["rounds"].size() == 2);
  const Json& t = c["rounds"][1]["trace"];
  REQUIRE(t.contains("left_out"));
  CHECK(t["left_out"][0]["effect"] == "hertz_mindlin");
  CHECK(t["left_out"][0]["why"].get<std::string>().find("kn") != std::string::npos);
  CHECK(t["ranking"].empty());
  // the config reader: rounds a positive integer
  const fs::path d = scratch("calibrate", "rounds_refused");
  for (const char* f : {"shape.json", "shape.csv", "shape_programme.csv", "model.json"}) fs::copy(kData / f, d / f);
  Json cal = read_json_file((d / "shape.json").string());
  cal["rounds"] = 0;
  std::ofstream(d / "bad.json") << cal.dump(1);
  const CliResult b = granlab_cli({"calibrate", "bad.json", "-o", "out"}, d);
  CHECK(b.status == 2);
  CHECK(b.err.find("/rounds") != std::string::npos);
  CHECK_FALSE(fs::exists(d / "out"));
}

TEST_CASE("the calibration reader: defaults from the model, kappa's d50 from the grading", "[calibrate]") {
  const fs::path d = scratch("calibrate", "reader");
  for (const char* f : {"rolling.json", "rolling.csv", "rolling_programme.csv", "model.json"}) fs::copy(kData / f, d / f);
  Json cfg = read_json_file((d / "rolling.json").string());
  cfg["model"]["stiffness"] = {{"pointers", {"/material/kn", "/material/ks"}}, {"kappa", 1e4}};
  std::ofstream(d / "c.json") << cfg.dump(1);
  const CalibrationDef def = read_calibration((d / "c.json").string());
  CHECK(def.stiffness.d50 == Approx(0.002));  // the median of the grading [[0.0016, 0], [0.0024, 100]]
  CHECK(def.fit_seeds == std::vector<long>{5});  // the campaign's seed
  CHECK(def.noise_seeds == std::vector<long>{6, 7});
  CHECK(def.train == std::vector<std::string>{"rolling_100kPa", "rolling_300kPa"});
  CHECK(def.validate == std::vector<std::string>{"rolling_200kPa"});
  CHECK(def.eps_v_sign == EpsVSign::contraction_positive);
  CHECK(def.fit.algorithm == FitOptions{}.algorithm);
  CHECK(def.effect_max_evaluations == 2 * def.fit.max_evaluations);
  CHECK(def.effects.size() == 2);
  CHECK(def.features == std::vector<int>{0, 1, 2, 3, 4, 5});  // the six of a laboratory report
  // a chosen set of features, in the order given; a name that is none, twice, or none at all refused
  Json chosen = cfg;
  chosen["features"] = {"eps_v_end", "phi_peak_deg"};
  std::ofstream(d / "f.json") << chosen.dump(1);
  CHECK(read_calibration((d / "f.json").string()).features == std::vector<int>{5, 1});
  for (const auto& [bad, says] : std::vector<std::pair<Json, std::string>>{
           {Json{"phi_peak_deg", "phi_peak"}, "/features/1: expected one of log10_E50/sigma3, phi_peak_deg"},
           {Json{"eps_v_end", "eps_v_end"}, "/features/1: named twice"},
           {Json::array(), "/features: expected at least one feature"}}) {
    chosen["features"] = bad;
    std::ofstream(d / "f.json") << chosen.dump(1);
    CHECK_THROWS_WITH(read_calibration((d / "f.json").string()), Catch::Contains(says));
  }
  // the fit keeps each test's prepared specimen only when it fits the shearing alone
  CHECK_FALSE(calibration::declared_in_shear_stage(def));  // /material/friction
  CalibrationDef shear = def;
  shear.declared.assign(1, PointerParameter{});
  shear.declared[0].pointer = "/stages/3/friction";
  CHECK(calibration::declared_in_shear_stage(shear));
  shear.declared[0].scales = {{"/material/friction", 1.0}};  // it changes the preparation too
  CHECK_FALSE(calibration::declared_in_shear_stage(shear));
  shear.declared[0].scales.clear();
  shear.declared.push_back(shear.declared[0]);
  shear.declared[1].pointer = "/stages/2/stress";
  CHECK_FALSE(calibration::declared_in_shear_stage(shear));
  // a typo'd key is refused with its path
  cfg["fit"]["max_evaluation"] = 3;
  std::ofstream(d / "c.json") << cfg.dump(1);
  CHECK_THROWS_WITH(read_calibration((d / "c.json").string()), Catch::Contains("/fit/max_evaluation: unknown key"));
}

TEST_CASE("true triaxial data: each test's b read from its sigma_2 and set in its run, or refused without the pointer", "[calibrate]") {
  const fs::path d = scratch("calibrate", "true_triaxial");
  for (const char* f : {"rolling.json", "rolling_programme.csv", "model.json"}) fs::copy(kData / f, d / f);
  // the rolling set with sigma_2 = sigma_3 + b (sigma_1 - sigma_3): b = 0.5 at 100 and 200
  // kPa, 0.25 at 300 kPa (b is read where the deviator is at least a fifth of its largest)
  const auto plain = read_measured({(kData / "rolling.csv").string()}, (d / "rolling_programme.csv").string(),
                                   EpsVSign::dilation_positive);
  std::ofstream out(d / "tt.csv");
  out << "test_id,eps_a_pct,eps_v_pct,sigma_r_kPa,sigma_v_kPa,sigma_2_kPa\n";
  for (const auto& [id, t] : plain) {
    const double b = id == "rolling_300kPa" ? 0.25 : 0.5;
    for (size_t i = 0; i < t.curve.size(); ++i) {
      const double s1 = t.curve.sigma1[i] / 1e3, s3 = t.curve.sigma3[i] / 1e3;
      out << id << ',' << 100 * t.curve.eps_a[i] << ',' << 100 * t.curve.eps_v[i] << ',' << s3 << ',' << s1 << ','
          << (i == 0 ? s3 + 0.9 * (s1 - s3) : s3 + b * (s1 - s3)) << '\n';  // a first record's b is ignored
    }
  }
  out.close();
  Json cfg = read_json_file((d / "rolling.json").string());
  cfg["measured"]["curves"] = "tt.csv";
  cfg["measured"]["eps_v"] = "dilation_positive";
  std::ofstream(d / "c.json") << cfg.dump(1);
  // the model shears at b = 0 (triaxial compression): the tests' b need the pointer
  CHECK_THROWS_WITH(read_calibration((d / "c.json").string()),
                    Catch::Contains("/model: test rolling_100kPa was sheared at b = 0.500 (its sigma_2 column), the model at b = 0.000: give \"b\""));
  // a pointer that does not set a true triaxial b is refused
  cfg["model"]["b"] = "/stages/3/inertial_number";
  std::ofstream(d / "c.json") << cfg.dump(1);
  CHECK_THROWS_WITH(read_calibration((d / "c.json").string()), Catch::Contains("/model/b: setting it does not set the shear stage's b"));
  // with the model's shear stage true triaxial and the pointer, each run takes its test's b
  Json model = read_json_file((d / "model.json").string());
  model["stages"][3]["path"] = "true_triaxial";
  model["stages"][3]["b"] = 0.0;
  std::ofstream(d / "model.json") << model.dump(1);
  cfg["model"]["b"] = "/stages/3/b";
  std::ofstream(d / "c.json") << cfg.dump(1);
  const CalibrationDef def = read_calibration((d / "c.json").string());
  CHECK(def.measured_b.at("rolling_100kPa") == Approx(0.5).margin(1e-9));
  CHECK(def.measured_b.at("rolling_300kPa") == Approx(0.25).margin(1e-9));
  const auto data = read_measured(def.curve_files, def.programme_file, def.eps_v_sign);
  const calibration::Laboratory lab(def, data, d / "out", CalibrateOptions{});
  CHECK(lab.test_config({}, "rolling_200kPa", 5)["stages"][3]["b"] == Approx(0.5).margin(1e-9));
  CHECK(lab.test_config({}, "rolling_300kPa", 5)["stages"][3]["b"] == Approx(0.25).margin(1e-9));
  // conventional triaxial data (no sigma_2) is b = 0: a model at b = 0.5 without the pointer is refused
  cfg["measured"]["curves"] = (kData / "rolling.csv").string();
  cfg["model"].erase("b");
  model["stages"][3]["b"] = 0.5;
  std::ofstream(d / "model.json") << model.dump(1);
  std::ofstream(d / "c.json") << cfg.dump(1);
  CHECK_THROWS_WITH(read_calibration((d / "c.json").string()), Catch::Contains("(no sigma_2 column: conventional triaxial compression)"));
}

TEST_CASE("a test's relative density reaches its run: the programme's Dr0, else from e0 and the data's e range", "[calibrate][example]") {
  // examples/calibration/karlsruhe_dr.json maps each test's Dr0 onto its model's prepare
  // stage, the specimen's own densest (Dr = 1) and loosest (Dr = 0) trials; here on two of
  // its tests' programme rows (TMD21, TMD11) with curves of a few points, so that the case
  // needs no file outside the repository
  const fs::path dir = fs::path(GRANLAB_SOURCE_DIR) / "examples" / "calibration";
  const fs::path d = scratch("calibrate", "dr_mapping");
  std::ofstream(d / "programme.csv") << "test_id,sigma_r0_kPa,e0,Dr0_pct\nTMD21,48.9,0.7328,85.2\nTMD11,50.9,0.8401,56.7\n";
  std::ofstream curves(d / "curves.csv");
  curves << "test_id,eps_a_pct,eps_v_pct,sigma_r_kPa,sigma_v_kPa\n";
  for (const char* id : {"TMD21", "TMD11"})
    for (int k = 0; k <= 10; ++k) curves << id << ',' << k << ',' << -0.3 * k << ",50," << 50 + 100 * std::sqrt(k) << '\n';
  curves.close();
  Json cfg = read_json_file((dir / "karlsruhe_dr.json").string());
  cfg["measured"]["curves"] = "curves.csv";
  cfg["measured"]["programme"] = "programme.csv";
  cfg["measured"]["tests"] = {{"TMD21", "train"}, {"TMD11", "validate"}};
  cfg["model"]["campaign_file"] = (dir / "karlsruhe_dr_model.json").string();
  std::ofstream(d / "c.json") << cfg.dump(1);
  const CalibrationDef def = read_calibration((d / "c.json").string());
  CHECK(def.initial_state.pointer == "/stages/0/relative_density");
  const auto data = read_measured(def.curve_files, def.programme_file, def.eps_v_sign);
  const calibration::Laboratory lab(def, data, d / "out", CalibrateOptions{});
  // the programme's Dr0 (85.2 %, 56.7 %), not the one its e0 (0.7328, 0.8401) would give
  CHECK(lab.test_config({}, "TMD21", 5)["stages"][0]["relative_density"] == Approx(0.852));
  CHECK(lab.test_config({}, "TMD11", 5)["stages"][0]["relative_density"] == Approx(0.567));
  CHECK(read_run(lab.test_config({}, "TMD21", 5)).stages.size() == 3);  // a run granlab reads
  // a programme without Dr0: Dr from e0 between the data's e_min 0.677 and e_max 1.054
  MeasuredTest t = data.at("TMD21");
  t.relative_density = NAN;
  CHECK(lab.relative_density(t) == Approx((1.054 - 0.7328) / (1.054 - 0.677)));
  CHECK(lab.initial_state_value(t) == Approx((1.054 - 0.7328) / (1.054 - 0.677)));
  // the same Dr onto a model value between its loosest and densest (a compaction friction)
  CalibrationDef by_friction = def;
  by_friction.initial_state.model_at_loosest = 0.5;
  by_friction.initial_state.model_at_densest = 0.0;
  const calibration::Laboratory lf(by_friction, data, d / "out_f", CalibrateOptions{});
  CHECK(lf.initial_state_value(data.at("TMD21")) == Approx(0.5 * (1 - 0.852)));
}

TEST_CASE("a data set converted by a user, Toyoura sand, reads unchanged: stresses from R, sign and units as declared", "[calibrate][example]") {
  // examples/calibration/toyoura/: the three digitised Toyoura tests of ../shared/data,
  // converted by its convert.py into the documented format (sigma_v = R sigma_r), with a
  // calibration file that changes nothing but the files, the tags and the e range.
  const fs::path dir = fs::path(GRANLAB_SOURCE_DIR) / "examples" / "calibration" / "toyoura";
  const CalibrationDef def = read_calibration((dir / "toyoura.json").string());
  CHECK(def.train == std::vector<std::string>{"TOY1000", "TOY200"});
  CHECK(def.validate == std::vector<std::string>{"TOY500"});
  CHECK(def.effects.size() == 4);
  const auto tests = read_measured(def.curve_files, def.programme_file, def.eps_v_sign);
  REQUIRE(tests.size() == 3);
  // TOY500 opens at eps_z 0.2752 %, eps_v 0.08 % contraction, R 1.68 (source row 1 of 0.5 MPa)
  const MeasuredTest& t = tests.at("TOY500");
  CHECK(t.sigma3_0 == 5e5);
  CHECK(t.e0 == 0.68);
  CHECK(t.curve.eps_a.front() == Approx(0.00275229358));
  CHECK(t.curve.eps_v.front() == Approx(-0.0008));  // contraction, stored dilation positive
  CHECK(t.curve.sigma1.front() / t.curve.sigma3.front() == Approx(1.68));
  // TOY200 ends at eps_z 8.4404 %, eps_v -3.76 % (dilated), R 4.32
  const MeasuredTest& u = tests.at("TOY200");
  CHECK(u.curve.eps_a.back() == Approx(0.08440366972));
  CHECK(u.curve.eps_v.back() == Approx(0.0376));
  CHECK(u.curve.sigma1.back() / u.curve.sigma3.back() == Approx(4.32));
}

TEST_CASE("the large hidden-effect sets run by hand read as committed", "[calibrate][example]") {
  // examples/calibration/large/ (CALIBRATION.md, sessions 25-26): each test the mean curve of
  // eight 4,000-sphere packings, run by hand (minutes); here only that they read
  const fs::path dir = fs::path(GRANLAB_SOURCE_DIR) / "examples" / "calibration" / "large";
  const CalibrationDef control = read_calibration((dir / "control.json").string());
  CHECK(control.train == std::vector<std::string>{"control_100kPa", "control_300kPa"});
  CHECK(control.validate == std::vector<std::string>{"control_200kPa"});
  CHECK(control.fit_seeds.size() == 6);
  const auto c = read_measured(control.curve_files, control.programme_file, control.eps_v_sign);
  REQUIRE(c.size() == 3);
  CHECK(c.at("control_200kPa").curve.eps_a.front() == Approx(0.001));  // the file's first point past zero strain
  CHECK(c.at("control_200kPa").curve.size() == 50);
  const CalibrationDef hertz = read_calibration((dir / "hertz.json").string());
  CHECK(hertz.effects.size() == 3);
  const auto h = read_measured(hertz.curve_files, hertz.programme_file, hertz.eps_v_sign);
  REQUIRE(h.size() == 4);
  CHECK(h.at("hertz_50kPa").curve.eps_a[1] == Approx(0.0002));  // every 0.02 % up to 0.4 %
  CHECK(h.at("hertz_50kPa").curve.size() == 67);
  // the same set with the platens started from rest, in the data's model and the declared one
  const CalibrationDef ramp = read_calibration((dir / "hertz_ramp.json").string());
  CHECK(ramp.effects.size() == 3);
  const auto hr = read_measured(ramp.curve_files, ramp.programme_file, ramp.eps_v_sign);
  REQUIRE(hr.size() == 4);
  CHECK(hr.at("hertz_ramp_400kPa").curve.size() == 67);
  const Json model_ramp = read_json_file((dir / "model_ramp.json").string());
  CHECK(model_ramp["stages"][2]["ramp_strain"] == 0.002);
  // the two-effect set of tests/data/calibration, run by hand with three rounds (session 29)
  const CalibrationDef two = read_calibration((kData / "rolling_shape.json").string());
  CHECK(two.rounds == 3);
  CHECK(two.effects.size() == 3);
  CHECK(read_measured(two.curve_files, two.programme_file, two.eps_v_sign).size() == 3);
  // soft Hertz-Mindlin grains over 25-1600 kPa, the declared kn fitted and its ks following,
  // Hertz's young in its place (session 30)
  const CalibrationDef soft = read_calibration((kData / "hertz_soft.json").string());
  REQUIRE(soft.effects.size() == 3);
  CHECK(soft.effects[0].name == "hertz_mindlin");
  CHECK(soft.effects[0].replaces == std::vector<std::string>{"/material/kn"});
  CHECK(soft.scaled_with.at("/material/kn") == std::vector<std::pair<std::string, double>>{{"/material/ks", 0.65}});
  CHECK(read_measured(soft.curve_files, soft.programme_file, soft.eps_v_sign).size() == 4);
  // the same on 1,000 spheres, each test the mean of eight packings (session 30)
  const CalibrationDef soft1000 = read_calibration((dir / "hertz_soft_1000.json").string());
  CHECK(soft1000.fit_seeds.size() == 3);
  CHECK(soft1000.effects[0].replaces == std::vector<std::string>{"/material/kn"});
  const auto s1000 = read_measured(soft1000.curve_files, soft1000.programme_file, soft1000.eps_v_sign);
  REQUIRE(s1000.size() == 4);
  CHECK(s1000.at("hertz_soft_1000_1600kPa").curve.size() == 67);  // the hertz set's strains
  // on 216 spheres, read every 0.01 % up to 0.2 %, the model recorded every 2 steps (session 34)
  const CalibrationDef soft216 = read_calibration((dir / "hertz_soft_216.json").string());
  CHECK(soft216.fit_seeds == std::vector<long>{1, 2, 3});
  CHECK(soft216.noise_seeds == std::vector<long>{21, 22, 23});
  const auto s216 = read_measured(soft216.curve_files, soft216.programme_file, soft216.eps_v_sign);
  REQUIRE(s216.size() == 4);
  CHECK(s216.at("hertz_soft_216_25kPa").curve.eps_a[1] == Approx(0.0001));
  CHECK(s216.at("hertz_soft_216_25kPa").curve.size() == 69);
  CHECK(read_json_file((dir / "model_soft_216.json").string())["output"]["record_every"] == 2);
}
