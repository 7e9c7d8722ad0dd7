// calibrate/trace.cpp -- see trace.hpp.
#include "trace.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>
#include <utility>

namespace granlab {

double unexplained_norm2(const Eigen::VectorXd& r, const Eigen::MatrixXd& a, const WeightBounds& bounds,
                         Eigen::VectorXd* weights) {
  const Eigen::Index n = a.cols();
  Eigen::VectorXd c = Eigen::VectorXd::Zero(n);
  std::vector<bool> held(static_cast<size_t>(n), false);
  for (size_t pass = 0; pass <= bounds.size(); ++pass) {
    std::vector<Eigen::Index> free;
    Eigen::VectorXd rest = r;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (held[static_cast<size_t>(k)]) rest -= a.col(k) * c[k];
      else free.push_back(k);
    }
    if (free.empty()) break;
    Eigen::MatrixXd af(a.rows(), static_cast<Eigen::Index>(free.size()));
    for (size_t j = 0; j < free.size(); ++j) af.col(static_cast<Eigen::Index>(j)) = a.col(free[j]);
    // complete orthogonal decomposition: rank-deficient columns (an effect that does not
    // move a feature, two steps that move it alike) are handled, not inverted
    const Eigen::VectorXd cf = af.completeOrthogonalDecomposition().solve(rest);
    bool clamped = false;
    for (size_t j = 0; j < free.size(); ++j) {
      const Eigen::Index k = free[j];
      c[k] = cf[static_cast<Eigen::Index>(j)];
      if (static_cast<size_t>(k) < bounds.size()) {
        const auto [lo, hi] = bounds[static_cast<size_t>(k)];
        if (c[k] < lo || c[k] > hi) c[k] = std::clamp(c[k], lo, hi), held[static_cast<size_t>(k)] = true, clamped = true;
      }
    }
    if (!clamped) break;
  }
  if (weights) *weights = c;
  return (r - a * c).squaredNorm();
}

namespace {

// reduction of |r|^2 by the candidate's columns, and their weights
double reduction(const Eigen::VectorXd& r, const Eigen::MatrixXd& e, Eigen::VectorXd* coef) {
  return r.squaredNorm() - unexplained_norm2(r, e, {}, coef);
}

}  // namespace

ResidualSize residual_size(const Eigen::VectorXd& r) {
  ResidualSize s;
  s.chi2_mean = r.size() ? r.squaredNorm() / static_cast<double>(r.size()) : 0;
  s.max_abs = r.size() ? r.cwiseAbs().maxCoeff() : 0;
  s.beyond_noise = s.chi2_mean > 2 || s.max_abs > 3;
  return s;
}

TraceResult trace_residual(const Eigen::VectorXd& r, const Eigen::MatrixXd& declared, const WeightBounds& bounds,
                           const std::vector<TraceCandidate>& candidates, uint64_t seed) {
  TraceResult out;
  const double n2 = r.squaredNorm();
  const ResidualSize size = residual_size(r);
  out.chi2_mean = size.chi2_mean;
  out.max_abs = size.max_abs;
  out.beyond_noise = size.beyond_noise;
  out.declared_explained = n2 > 0 ? 1 - unexplained_norm2(r, declared, bounds) / n2 : 0;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 1);
  for (const TraceCandidate& c : candidates) {
    TraceScore s;
    s.name = c.name;
    s.reduction = reduction(r, c.columns, &s.coefficients);
    s.explained = n2 > 0 ? s.reduction / n2 : 0;
    // redraws: the residual and every column carry one noise unit per entry
    double sum = 0, sum2 = 0;
    const int draws = 200;
    for (int k = 0; k < draws; ++k) {
      Eigen::VectorXd rk = r;
      Eigen::MatrixXd ek = c.columns;
      for (Eigen::Index i = 0; i < rk.size(); ++i) rk[i] += noise(rng);
      for (Eigen::Index i = 0; i < ek.size(); ++i) ek.data()[i] += noise(rng);
      const double x = reduction(rk, ek, nullptr) / std::max(rk.squaredNorm(), 1e-300);
      sum += x, sum2 += x * x;
    }
    s.uncertainty = std::sqrt(std::max(0.0, sum2 / draws - (sum / draws) * (sum / draws)));
    s.significant = s.reduction >= 9.0 * static_cast<double>(std::max<Eigen::Index>(1, c.columns.cols())) &&
                    s.explained >= 2 * s.uncertainty;
    out.ranking.push_back(s);
  }
  std::stable_sort(out.ranking.begin(), out.ranking.end(),
                   [](const TraceScore& a, const TraceScore& b) { return a.explained > b.explained; });
  // A significant candidate is named even where the residual as a whole is within the
  // noise: chi2 over every feature of every test spreads an effect that moves a few of
  // them over all, while the projection onto its columns gathers it (a reduction of 9 per
  // column arises by chance with p = 0.003 for one column). The refit and its gain over
  // the seeds then decide, as for any named candidate.
  out.verdict = out.beyond_noise ? "unexplained" : "none";
  for (const TraceScore& s : out.ranking)  // the best significant one
    if (s.significant) {
      out.verdict = s.name;
      out.found_by_projection = !out.beyond_noise;
      break;
    }
  return out;
}

std::pair<double, double> paired_margin(const std::vector<double>& a, const std::vector<double>& b) {
  const size_t n = std::min(a.size(), b.size());
  if (n == 0) return {0.0, 0.0};
  double s = 0, s2 = 0;
  for (size_t j = 0; j < n; ++j) {
    const double d = std::isfinite(a[j]) ? a[j] - b[j] : INFINITY;
    s += d, s2 += d * d;
  }
  const double mean = s / static_cast<double>(n);
  const double se = n >= 2 && std::isfinite(mean)
                        ? std::sqrt(std::max(0.0, (s2 - s * s / static_cast<double>(n)) / static_cast<double>(n - 1)) / static_cast<double>(n))
                        : 0.0;
  return {mean, se};
}

std::vector<double> column_sigma(const Eigen::MatrixXd& j) {
  const Eigen::Index n = j.cols();
  const Eigen::MatrixXd jtj = j.transpose() * j;
  const Eigen::MatrixXd cov = jtj.completeOrthogonalDecomposition().pseudoInverse();
  std::vector<double> out(static_cast<size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k) out[static_cast<size_t>(k)] = std::sqrt(std::max(0.0, cov(k, k)));
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(jtj);
  const double top = n ? eig.eigenvalues().maxCoeff() : 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (top > 0 && eig.eigenvalues()[i] > 1e-12 * top) continue;
    for (Eigen::Index k = 0; k < n; ++k)
      if (std::abs(eig.eigenvectors()(k, i)) > 1e-6) out[static_cast<size_t>(k)] = NAN;
  }
  return out;
}

std::pair<double, double> jackknife(size_t n, const std::function<double(const std::vector<size_t>&)>& of) {
  std::vector<size_t> all(n);
  for (size_t j = 0; j < n; ++j) all[j] = j;
  const double theta = of(all);
  if (n < 2 || !std::isfinite(theta)) return {theta, 0.0};
  std::vector<double> left(n);
  for (size_t i = 0; i < n; ++i) {
    std::vector<size_t> rest;
    for (size_t j = 0; j < n; ++j)
      if (j != i) rest.push_back(j);
    left[i] = of(rest);
  }
  double mean = 0;
  for (double v : left) mean += v;
  mean /= static_cast<double>(n);
  double ss = 0;
  for (double v : left) ss += (v - mean) * (v - mean);
  const double se = std::sqrt(ss * static_cast<double>(n - 1) / static_cast<double>(n));
  return {theta, std::isfinite(se) ? se : INFINITY};
}

RefitChoice choose_refit(const std::vector<std::vector<double>>& errors) {
  RefitChoice c;
  for (const std::vector<double>& e : errors) {
    double sum = 0;
    for (double v : e) sum += std::isfinite(v) ? v : INFINITY;
    c.mean_error.push_back(e.empty() ? INFINITY : sum / static_cast<double>(e.size()));
  }
  size_t best = 0;
  for (size_t k = 1; k < errors.size(); ++k)
    if (c.mean_error[k] < c.mean_error[best]) best = k;
  if (best != 0) {
    std::tie(c.margin, c.margin_noise) = paired_margin(errors[0], errors[best]);
    if (c.margin > 2 * c.margin_noise) c.chosen = best;
  }
  // told apart from every other refit: each one's error above the chosen's by more than
  // twice the standard error of the difference, on two seeds or more
  for (size_t k = 0; k < errors.size(); ++k) {
    if (k == c.chosen) continue;
    const auto [m, se] = paired_margin(errors[k], errors[c.chosen]);
    if (!(errors[k].size() >= 2 && m > 2 * se)) c.not_told_from.push_back(k);
  }
  return c;
}

}  // namespace granlab
