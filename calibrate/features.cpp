// calibrate/features.cpp -- see features.hpp.
#include "features.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace granlab {

namespace {

double deg(double rad) { return rad * 180 / std::numbers::pi; }

double sin_phi(const TriaxialCurve& c, size_t i) { return (c.sigma1[i] - c.sigma3[i]) / (c.sigma1[i] + c.sigma3[i]); }

// The curve's points with 0 <= eps_a <= max_strain, closed by an interpolated point at
// max_strain when the curve goes beyond it.
TriaxialCurve clipped(const TriaxialCurve& c, double max_strain) {
  TriaxialCurve out;
  const bool has2 = !c.sigma2.empty();
  auto push = [&](double e, double v, double s1, double s3, double s2) {
    out.eps_a.push_back(e), out.eps_v.push_back(v), out.sigma1.push_back(s1), out.sigma3.push_back(s3);
    if (has2) out.sigma2.push_back(s2);
  };
  for (size_t i = 0; i < c.size(); ++i) {
    if (c.eps_a[i] < 0) continue;
    if (c.eps_a[i] > max_strain) {
      if (i > 0 && c.eps_a[i - 1] < max_strain) {
        const double e = max_strain;
        push(e, interpolate(c.eps_a, c.eps_v, e), interpolate(c.eps_a, c.sigma1, e), interpolate(c.eps_a, c.sigma3, e),
             has2 ? interpolate(c.eps_a, c.sigma2, e) : 0);
      }
      break;
    }
    push(c.eps_a[i], c.eps_v[i], c.sigma1[i], c.sigma3[i], has2 ? c.sigma2[i] : 0);
  }
  return out;
}

}  // namespace

double stress_ratio(const TriaxialCurve& c, size_t i, StressRatio kind) {
  if (kind == StressRatio::sigma1_over_sigma3) return c.sigma1[i] / c.sigma3[i];
  const double s2 = c.sigma2.empty() ? c.sigma3[i] : c.sigma2[i];
  return 3 * (c.sigma1[i] - c.sigma3[i]) / (c.sigma1[i] + s2 + c.sigma3[i]);
}

const std::vector<std::string>& feature_names() {
  static const std::vector<std::string> n = {"log10_E50/sigma3", "phi_peak_deg", "eps_a_peak", "psi_max_deg", "phi_end_deg",
                                             "eps_v_end",        "eps_v/eps_a_50"};
  return n;
}

std::vector<int> default_features() { return {0, 1, 2, 3, 4, 5}; }

std::vector<double> feature_vector(const CurveFeatures& f) {
  // the modulus by its logarithm: stiffness varies by factors (with pressure, with the
  // contact law), and its seed-to-seed spread is a fraction of itself
  return {f.e50 > 0 ? std::log10(f.e50) : NAN, f.phi_peak_deg, f.eps_a_peak, f.psi_max_deg, f.phi_end_deg, f.eps_v_end,
          f.e50 > 0 ? f.eps_v_ratio_50 : NAN};
}

double interpolate(const std::vector<double>& x, const std::vector<double>& y, double e) {
  if (x.empty()) return NAN;
  if (e <= x.front()) return y.front();
  if (e >= x.back()) return y.back();
  const size_t k = static_cast<size_t>(std::upper_bound(x.begin(), x.end(), e) - x.begin());
  const double t = x[k] > x[k - 1] ? (e - x[k - 1]) / (x[k] - x[k - 1]) : 1.0;
  return y[k - 1] + t * (y[k] - y[k - 1]);
}

TriaxialCurve sampled_at(const TriaxialCurve& c, const std::vector<double>& at) {
  TriaxialCurve out;
  if (c.size() == 0) return out;
  for (double e : at) {
    if (e > c.eps_a.back()) break;
    out.eps_a.push_back(e);
    out.eps_v.push_back(interpolate(c.eps_a, c.eps_v, e));
    out.sigma1.push_back(interpolate(c.eps_a, c.sigma1, e));
    out.sigma3.push_back(interpolate(c.eps_a, c.sigma3, e));
    if (!c.sigma2.empty()) out.sigma2.push_back(interpolate(c.eps_a, c.sigma2, e));
  }
  return out;
}

TriaxialCurve mean_curve(const std::vector<const TriaxialCurve*>& curves) {
  TriaxialCurve out;
  if (curves.empty()) return out;
  double last = INFINITY;
  bool has2 = true;
  for (const TriaxialCurve* c : curves) {
    if (c->size() == 0) return out;
    last = std::min(last, c->eps_a.back());
    has2 = has2 && !c->sigma2.empty();
  }
  const double n = static_cast<double>(curves.size());
  for (double e : curves.front()->eps_a) {
    if (e > last) break;
    double v = 0, s1 = 0, s3 = 0, s2 = 0;
    for (const TriaxialCurve* c : curves) {
      v += interpolate(c->eps_a, c->eps_v, e), s1 += interpolate(c->eps_a, c->sigma1, e);
      s3 += interpolate(c->eps_a, c->sigma3, e);
      if (has2) s2 += interpolate(c->eps_a, c->sigma2, e);
    }
    out.eps_a.push_back(e), out.eps_v.push_back(v / n), out.sigma1.push_back(s1 / n), out.sigma3.push_back(s3 / n);
    if (has2) out.sigma2.push_back(s2 / n);
  }
  return out;
}

double measured_b(const TriaxialCurve& c) {
  if (c.sigma2.empty()) return 0;
  double q_max = 0;
  for (size_t i = 0; i < c.size(); ++i) q_max = std::max(q_max, c.sigma1[i] - c.sigma3[i]);
  if (!(q_max > 0)) return NAN;
  std::vector<double> b;
  for (size_t i = 0; i < c.size(); ++i) {
    const double q = c.sigma1[i] - c.sigma3[i];
    if (q >= 0.2 * q_max) b.push_back((c.sigma2[i] - c.sigma3[i]) / q);
  }
  std::sort(b.begin(), b.end());
  const size_t m = b.size() / 2;
  return b.size() % 2 ? b[m] : 0.5 * (b[m - 1] + b[m]);
}

CurveFeatures curve_features(const TriaxialCurve& full, double max_strain) {
  const TriaxialCurve c = clipped(full, max_strain);
  const size_t n = c.size();
  if (n < 3) throw std::invalid_argument("a curve needs at least 3 points below the compared strain");
  CurveFeatures f;
  // the peak of the mobilised friction
  size_t peak = 0;
  for (size_t i = 1; i < n; ++i)
    if (sin_phi(c, i) > sin_phi(c, peak)) peak = i;
  f.phi_peak_deg = deg(std::asin(std::clamp(sin_phi(c, peak), -1.0, 1.0)));
  f.eps_a_peak = c.eps_a[peak];
  // E50: from the deviator at the start (a measured curve rarely starts at exactly 0)
  // to half-way to its peak
  std::vector<double> q(n);
  for (size_t i = 0; i < n; ++i) q[i] = c.sigma1[i] - c.sigma3[i];
  const size_t qpeak = static_cast<size_t>(std::max_element(q.begin(), q.end()) - q.begin());
  const double q50 = q[0] + 0.5 * (q[qpeak] - q[0]);
  double s3 = 0;
  for (size_t i = 0; i <= qpeak; ++i) s3 += c.sigma3[i];
  s3 /= static_cast<double>(qpeak + 1);
  for (size_t i = 1; i <= qpeak; ++i) {
    if (q[i] < q50) continue;
    const double t = q[i] > q[i - 1] ? (q50 - q[i - 1]) / (q[i] - q[i - 1]) : 1.0;
    const double e50 = c.eps_a[i - 1] + t * (c.eps_a[i] - c.eps_a[i - 1]) - c.eps_a[0];
    f.e50 = e50 > 0 ? (q50 - q[0]) / e50 / s3 : NAN;
    const double v50 = c.eps_v[i - 1] + t * (c.eps_v[i] - c.eps_v[i - 1]) - c.eps_v[0];
    f.eps_v_ratio_50 = e50 > 0 ? v50 / e50 : NAN;
    break;
  }
  // the steepest dilation: least-squares slope of eps_v on eps_a over windows of 1 %
  // of strain (at least three points)
  const double half = 0.005;
  double dmax = -1e300;
  for (size_t i = 0; i < n; ++i) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int m = 0;
    for (size_t j = 0; j < n; ++j) {
      if (std::abs(c.eps_a[j] - c.eps_a[i]) > half) continue;
      sx += c.eps_a[j], sy += c.eps_v[j], sxx += c.eps_a[j] * c.eps_a[j], sxy += c.eps_a[j] * c.eps_v[j];
      ++m;
    }
    const double den = m * sxx - sx * sx;
    if (m >= 3 && den > 0) dmax = std::max(dmax, (m * sxy - sx * sy) / den);
  }
  if (dmax == -1e300) dmax = (c.eps_v[n - 1] - c.eps_v[0]) / std::max(c.eps_a[n - 1] - c.eps_a[0], 1e-12);
  f.psi_max_deg = deg(std::asin(std::clamp(dmax / (2 + dmax), -1.0, 1.0)));
  // the end: the last tenth of the strain range
  const double from = c.eps_a.front() + 0.9 * (c.eps_a.back() - c.eps_a.front());
  double s = 0;
  int m = 0;
  for (size_t i = 0; i < n; ++i)
    if (c.eps_a[i] >= from) s += sin_phi(c, i), ++m;
  f.phi_end_deg = deg(std::asin(std::clamp(s / m, -1.0, 1.0)));
  f.eps_v_end = c.eps_v.back();
  return f;
}

double CurveError::combined(double w_ratio, double w_eps_v) const {
  return std::sqrt((w_ratio * stress_ratio * stress_ratio + w_eps_v * eps_v * eps_v) / (w_ratio + w_eps_v));
}

CurveError curve_error(const std::vector<const TriaxialCurve*>& models, const TriaxialCurve& measured, double max_strain,
                       StressRatio kind) {
  CurveError err;
  if (models.empty() || measured.size() < 2) return {NAN, NAN, 0};
  double last = max_strain;
  std::vector<std::vector<double>> rm;
  for (const TriaxialCurve* m : models) {
    if (m->size() < 2) return {NAN, NAN, 0};
    last = std::min(last, m->eps_a.back());
    rm.emplace_back(m->size());
    for (size_t i = 0; i < m->size(); ++i) rm.back()[i] = stress_ratio(*m, i, kind);
  }
  const double n = static_cast<double>(models.size());
  double rlo = 1e300, rhi = -1e300, vlo = 1e300, vhi = -1e300, sr = 0, sv = 0;
  std::vector<std::pair<double, double>> diffs;
  for (size_t i = 0; i < measured.size(); ++i) {
    const double e = measured.eps_a[i];
    if (e <= 0 || e > last) continue;
    const double r = stress_ratio(measured, i, kind), v = measured.eps_v[i];
    rlo = std::min(rlo, r), rhi = std::max(rhi, r), vlo = std::min(vlo, v), vhi = std::max(vhi, v);
    double mr = 0, mv = 0;  // the mean model curve at this strain
    for (size_t k = 0; k < models.size(); ++k)
      mr += interpolate(models[k]->eps_a, rm[k], e), mv += interpolate(models[k]->eps_a, models[k]->eps_v, e);
    diffs.emplace_back(mr / n - r, mv / n - v);
  }
  if (diffs.empty()) return {NAN, NAN, 0};
  const double rr = std::max(rhi - rlo, 0.1), rv = std::max(vhi - vlo, 1e-3);
  for (const auto& [dr, dv] : diffs) sr += dr * dr / (rr * rr), sv += dv * dv / (rv * rv);
  err.points = static_cast<int>(diffs.size());
  err.stress_ratio = std::sqrt(sr / err.points);
  err.eps_v = std::sqrt(sv / err.points);
  return err;
}

CurveError curve_error(const TriaxialCurve& model, const TriaxialCurve& measured, double max_strain, StressRatio kind) {
  return curve_error(std::vector<const TriaxialCurve*>{&model}, measured, max_strain, kind);
}

}  // namespace granlab
