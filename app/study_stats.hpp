// app/study_stats.hpp -- the statistics of a study over packing seeds (study_tool.hpp):
// a group's median and 5-95 % range, and the verdict on a claimed trend against the
// seeds' scatter.
//
// The range is by nearest rank: the p-quantile is the smallest value with at least a
// fraction p of the values at or below it, so that for fewer than 20 seeds the 5-95 %
// range is the smallest and largest value. A verdict weighs an effect by its t
// statistic, effect / standard error: the difference of two groups' means over
// s sqrt(1/n_a + 1/n_b) with the scatter s pooled over both groups (so that a group of
// one run is weighed by the other's scatter), or a least-squares slope over every run over its
// standard error sqrt(SSR / (n - 2) / Sxx). |t| at or past the two-sided 5 % point of
// Student's t for its degrees of freedom (n_a + n_b - 2, n - 2; 12.7 for one, 2.31 for
// eight, 1.96 in the limit) with the claimed sign agrees, past it against the sign does
// not agree, smaller |t| is not resolved; without a scatter to weigh it by (one run on
// each side, or two points on a line) it is not tested.
#pragma once

#include "config/json_reader.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace granlab::study {

struct Spread {
  int n = 0;
  double median = NAN, lo = NAN, hi = NAN, mean = NAN, var = NAN;  // var: sample variance (n >= 2)
};

// Non-finite values are left out.
Spread spread_of(std::vector<double> v);

struct Verdict {
  std::string word;  // agrees, does not agree, not resolved, not tested, not run
  std::string why;
};

// The two-sided 5 % point of Student's t on `dof` degrees of freedom (infinite below 1).
double t_critical(int dof);
// An effect expected with sign `sign` (+1 or -1), its standard error and the degrees of
// freedom of that error; `what` names it.
Verdict judge(double effect, double se, int dof, int sign, const std::string& what);
// mean(a) - mean(b), expected with `sign`.
Verdict compare(const std::vector<double>& a, const std::vector<double>& b, int sign, const std::string& what);
// The slope of y on x over the pairs where both are finite, expected with `sign`.
Verdict trend(const std::vector<double>& x, const std::vector<double>& y, int sign, const std::string& what);
// One pair of groups (a, b) per stratum, e.g. the runs with and without a detected band
// at one b: the difference mean(a) - mean(b) within each stratum with runs on both
// sides, pooled with weights n_a n_b / (n_a + n_b) (each stratum's inverse variance), its
// standard error s / sqrt(sum of the weights) with the seeds' scatter s pooled within
// every non-empty group (a stratum with one side only adds to s, not to the effect);
// expected with `sign`. The Mantel-Haenszel-like difference that leaves the strata's own
// effect (b's) out of the comparison.
Verdict stratified_compare(const std::vector<std::pair<std::vector<double>, std::vector<double>>>& strata, int sign,
                           const std::string& what);
// Both must agree; the worse verdict otherwise.
Verdict both(const Verdict& a, const Verdict& b);

// x with printf format `f`, or "-" when not finite.
std::string num(double x, const char* f = "%.1f");
// "38.0 [36.6-39.8] (8)": the median, the 5-95 % range and the number of runs.
std::string text(const Spread& s, const char* f = "%.1f");
Json to_json(const Spread& s);

}  // namespace granlab::study
