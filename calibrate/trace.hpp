// calibrate/trace.hpp -- tracing a residual to the effect the model lacks.
//
// The residual r holds, for every training test and feature, (measured - model) at the
// fitted point, divided by its noise: the feature's seed-to-seed spread (so r_i ~ N(0, 1)
// when the model is right). A candidate effect contributes columns to a sensitivity
// matrix: the change of the same features (same seeds, same normalisation) when the
// effect is switched on or its parameter stepped. The declared parameters contribute
// columns too: what a refit of them could still do.
//
// For each candidate E (the declared parameters were fitted already: what is left of r
// is what they could not take):
//   reduction(E) = |r|^2 - |r - P_E r|^2     (P_E: least-squares projection on E's columns)
//   explained(E) = reduction(E) / |r|^2      (the fraction of the residual it takes)
// its uncertainty from 200 redraws with the noise added to r and to the columns. For
// information, declared_explained says what a refit of the declared columns could still
// take, their weights held within the parameters' bounds (a refit cannot take a
// parameter past them; weights beyond a bound are held at it and the rest solved again).
// Verdict:
//   "none"         the residual is within the noise: mean r^2 <= 2 and max |r| <= 3;
//   the effect's name, the candidate of largest explained fraction whose reduction is
//                  at least 9 per column it adds (a 3-sigma gain each) and at least twice
//                  its uncertainty;
//   "unexplained"  otherwise (the entries of r beyond 3 are named by the caller).
#pragma once

#include <Eigen/Dense>

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace granlab {

struct TraceCandidate {
  std::string name;
  Eigen::MatrixXd columns;  // rows as the residual; one column per switch or parameter step
};

struct TraceScore {
  std::string name;
  double explained = 0;    // fraction of |r|^2
  double uncertainty = 0;  // its standard deviation over the noise redraws
  double reduction = 0;    // of |r|^2, beyond the declared columns
  Eigen::VectorXd coefficients;  // least-squares weights of the candidate's columns
  bool significant = false;
};

struct TraceResult {
  double chi2_mean = 0;        // mean r^2
  double max_abs = 0;          // max |r_i|
  bool beyond_noise = false;    // chi2_mean > 2 or max_abs > 3: the residual as a whole
  bool found_by_projection = false;  // a candidate significant where the whole is within the noise
  double declared_explained = 0;  // fraction of |r|^2 a refit of the declared parameters could take
  std::vector<TraceScore> ranking;  // largest explained first
  // the best significant candidate's name; else "unexplained" (beyond the noise) or "none"
  std::string verdict;
};

// The size of a residual in noise units: mean r^2, max |r_i|, and whether it is beyond
// the noise as a whole (mean r^2 > 2 or max |r_i| > 3); 0, 0, false for an empty one.
struct ResidualSize {
  double chi2_mean = 0;
  double max_abs = 0;
  bool beyond_noise = false;
};
ResidualSize residual_size(const Eigen::VectorXd& r);

// The bounds of the declared columns' weights: [lo, hi] per column (lo <= 0 <= hi).
using WeightBounds = std::vector<std::pair<double, double>>;

TraceResult trace_residual(const Eigen::VectorXd& residual, const Eigen::MatrixXd& declared, const WeightBounds& bounds,
                           const std::vector<TraceCandidate>& candidates, uint64_t seed = 1);

// |r - A c|^2 at the least-squares c, the first `bounded` weights held within `bounds`;
// the weights in `c` when given.
double unexplained_norm2(const Eigen::VectorXd& r, const Eigen::MatrixXd& a, const WeightBounds& bounds = {},
                         Eigen::VectorXd* c = nullptr);

// Choosing between refits that the trace did not tell apart. Refit 0 is the projection's
// top, the others its alike candidates; errors[k][s] is refit k's train error on packing
// seed s alone, every refit's point run on the same seeds (the fit seeds and the noise
// seeds). The refit of lowest mean error over the seeds replaces the projection's top
// only if the paired difference d_s = errors[0][s] - errors[k][s] has a mean beyond twice
// its standard error (the alike rule's two sigma): at a few hundred grains two refits'
// errors on one packing differ by that packing's scatter, and the refit would decide by
// noise. With one seed the lower error decides (no noise to compare against). Whichever
// is chosen, not_told_from names the refits it is not resolved against by the same test.
struct RefitChoice {
  size_t chosen = 0;
  double margin = 0;        // mean paired difference to the projection's top (0 when chosen is it)
  double margin_noise = 0;  // its standard error over the seeds
  std::vector<double> mean_error;  // per refit, over the seeds (inf when a seed failed)
  // the refits the chosen one is not told from: their paired difference to it within twice
  // its standard error (every other one with a single seed)
  std::vector<size_t> not_told_from;
};

RefitChoice choose_refit(const std::vector<std::vector<double>>& errors);

// The mean of the paired differences a_s - b_s over the seeds and its standard error (0
// with one seed); a failed run of a (inf) counts as beyond any margin.
std::pair<double, double> paired_margin(const std::vector<double>& a, const std::vector<double>& b);

// One standard deviation per column of sensitivities J (noise units per step): the square
// root of the diagonal of (J^T J)^-1, by the pseudo-inverse; NaN for a column with a part
// in a direction no feature sees (an eigenvalue of J^T J at most 1e-12 of the largest): a
// parameter whose step moved nothing is not resolved by the data, where the pseudo-inverse
// would say 0, known exactly.
std::vector<double> column_sigma(const Eigen::MatrixXd& j);

// A statistic of n packing seeds and its standard error by the delete-one jackknife:
// theta = of(all n), theta_i = of(all but seed i), SE^2 = (n - 1) / n sum (theta_i -
// mean theta_i)^2 (0 with one seed). `of` is handed the indices of the seeds it is read
// on. For the mean of per-seed values the jackknife SE is the classical s / sqrt(n)
// exactly; for a refit's gain on the mean curve over held-out seeds it carries the seeds'
// scatter through the curve error without the bias a single packing's noise puts into the
// error of that packing alone. A non-finite theta keeps SE 0 (a failed run decides).
std::pair<double, double> jackknife(size_t n, const std::function<double(const std::vector<size_t>&)>& of);

}  // namespace granlab
