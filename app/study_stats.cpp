// app/study_stats.cpp -- see study_stats.hpp.
#include "study_stats.hpp"

#include <algorithm>
#include <cstdio>

namespace granlab::study {


Spread spread_of(std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  Spread s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  // nearest rank: the smallest value with at least p of the values at or below it
  auto rank = [&](double p) { return v[std::min(n - 1, static_cast<size_t>(std::max(1.0, std::ceil(p * n))) - 1)]; };
  s.lo = rank(0.05);
  s.hi = rank(0.95);
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / n;
  if (n >= 2) {
    double q = 0;
    for (double x : v) q += (x - s.mean) * (x - s.mean);
    s.var = q / (n - 1);
  }
  return s;
}

std::string num(double x, const char* f) {
  if (!std::isfinite(x)) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

// "38.0 [36.6-39.8] (8)": median, 5-95 % range over seeds, and the seeds
std::string text(const Spread& s, const char* f) {
  if (s.n == 0) return "none";
  if (s.n == 1) return num(s.median, f) + " (1)";
  return num(s.median, f) + " [" + num(s.lo, f) + "-" + num(s.hi, f) + "] (" + std::to_string(s.n) + ")";
}

Json to_json(const Spread& s) {
  auto j = [](double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); };
  return {{"n", s.n}, {"median", j(s.median)}, {"p5", j(s.lo)}, {"p95", j(s.hi)}, {"mean", j(s.mean)}};
}


double t_critical(int dof) {
  // two-sided 5 % points of Student's t (any table; 1.96 is the normal limit)
  static const double table[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                 2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086};
  if (dof < 1) return INFINITY;
  if (dof <= 20) return table[dof - 1];
  return dof <= 30 ? 2.042 : dof <= 60 ? 2.000 : 1.960;
}

// The t statistic of an effect expected with sign `sign`, and the verdict it gives.
Verdict judge(double effect, double se, int dof, int sign, const std::string& what) {
  if (!std::isfinite(effect)) return {"not tested", "no runs to compare"};
  if (!(se > 0) || !std::isfinite(se) || dof < 1)
    return {"not tested", what + " " + num(effect, "%+.3g") + ", with no scatter to weigh it by (one run per group, or values that do not vary)"};
  const double t = effect / se, bar = t_critical(dof);
  const std::string tt = what + " " + num(effect, "%+.3g") + " +- " + num(se, "%.2g") + " (t " + num(t, "%+.1f") + " on " +
                         std::to_string(dof) + " dof, bar " + num(bar, "%.2f") + ")";
  if (t * sign >= bar) return {"agrees", tt};
  if (t * sign <= -bar) return {"does not agree", tt + ", against the paper's sign"};
  return {"not resolved", tt + ": within the seeds' scatter"};
}

// mean(a) - mean(b) expected with `sign`, against the scatter of the seeds in both.
Verdict compare(const std::vector<double>& a, const std::vector<double>& b, int sign, const std::string& what) {
  const Spread sa = spread_of(a), sb = spread_of(b);
  if (sa.n == 0 || sb.n == 0) return {"not tested", "no runs on one side"};
  // the seeds' scatter pooled over both groups (so that one run on one side is weighed by
  // the other side's scatter): s^2 = ((n_a - 1) s_a^2 + (n_b - 1) s_b^2) / (n_a + n_b - 2)
  const int dof = sa.n + sb.n - 2;
  double se = NAN;
  if (dof > 0) {
    const double pooled = ((sa.n - 1) * (sa.n > 1 ? sa.var : 0) + (sb.n - 1) * (sb.n > 1 ? sb.var : 0)) / dof;
    se = std::sqrt(pooled * (1.0 / sa.n + 1.0 / sb.n));
  }
  return judge(sa.mean - sb.mean, se, dof, sign, what);
}

Verdict stratified_compare(const std::vector<std::pair<std::vector<double>, std::vector<double>>>& strata, int sign,
                           const std::string& what) {
  double sum_wd = 0, sum_w = 0, ss = 0;
  int n_all = 0, n_groups = 0;
  for (const auto& [a, b] : strata) {
    const Spread sa = spread_of(a), sb = spread_of(b);
    for (const Spread* s : {&sa, &sb})
      if (s->n > 0) n_all += s->n, ++n_groups, ss += s->n > 1 ? (s->n - 1) * s->var : 0;
    if (sa.n > 0 && sb.n > 0) {
      const double w = static_cast<double>(sa.n) * sb.n / (sa.n + sb.n);
      sum_wd += w * (sa.mean - sb.mean), sum_w += w;
    }
  }
  if (!(sum_w > 0)) return {"not tested", "no stratum with runs on both sides"};
  const int dof = n_all - n_groups;
  return judge(sum_wd / sum_w, dof > 0 ? std::sqrt(ss / dof / sum_w) : NAN, dof, sign, what);
}

// The least-squares slope of y on x over every run, expected with `sign`.
Verdict trend(const std::vector<double>& x, const std::vector<double>& y, int sign, const std::string& what) {
  std::vector<std::pair<double, double>> p;
  for (size_t k = 0; k < x.size(); ++k)
    if (std::isfinite(x[k]) && std::isfinite(y[k])) p.emplace_back(x[k], y[k]);
  const size_t n = p.size();
  if (n < 2) return {"not tested", "fewer than two runs"};
  double mx = 0, my = 0;
  for (auto [a, b] : p) mx += a, my += b;
  mx /= n, my /= n;
  double sxx = 0, sxy = 0;
  for (auto [a, b] : p) sxx += (a - mx) * (a - mx), sxy += (a - mx) * (b - my);
  if (!(sxx > 0)) return {"not tested", "one value of the factor only"};
  const double slope = sxy / sxx;
  double ssr = 0;
  for (auto [a, b] : p) ssr += std::pow(b - my - slope * (a - mx), 2);
  const double se = n > 2 ? std::sqrt(ssr / (n - 2) / sxx) : NAN;
  return judge(slope, se, static_cast<int>(n) - 2, sign, what + " slope");
}

Verdict both(const Verdict& a, const Verdict& b) {
  const std::string why = a.why + "; " + b.why;
  for (const char* w : {"does not agree", "not tested", "not resolved"})
    if (a.word == w || b.word == w) return {w, why};
  return {"agrees", why};
}

}  // namespace granlab::study
