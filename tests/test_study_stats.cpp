// The seed study's yardsticks: the failure criteria's phi(b) against the computed curves
// of ../shared/data, and the statistics that judge a trend over seeds (app/study_stats.hpp).
#include "analysis/failure_criteria.hpp"
#include "app/study_stats.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

using namespace granlab;

TEST_CASE("Lade-Duncan and Matsuoka-Nakai give the phi(b) of the computed curves in the shared data", "[study]") {
  // ../shared/data/failure_criteria_phi_vs_b_computed.csv (closed-form curves, printed to
  // 0.01 deg): phi at b = 0 of 33.1 and 36.9 deg
  struct Row {
    FailureCriterion c;
    double phi_tc, b, phi;
  };
  const Row rows[] = {{FailureCriterion::lade_duncan, 33.1, 0.1, 35.80},  {FailureCriterion::lade_duncan, 33.1, 0.5, 40.28},
                      {FailureCriterion::lade_duncan, 33.1, 1.0, 37.48},  {FailureCriterion::lade_duncan, 36.9, 0.3, 44.05},
                      {FailureCriterion::lade_duncan, 36.9, 0.4, 44.82},  {FailureCriterion::matsuoka_nakai, 33.1, 0.3, 37.49},
                      {FailureCriterion::matsuoka_nakai, 33.1, 0.7, 35.59}, {FailureCriterion::matsuoka_nakai, 33.1, 1.0, 33.10}};
  for (const Row& r : rows) {
    INFO("phi_tc " << r.phi_tc << ", b " << r.b);
    CHECK(criterion_phi_deg(r.c, r.phi_tc, r.b) == Approx(r.phi).margin(0.006));
  }
  // the constants the file names: eta1 = 46.389 and K_MN = 12.400 at 33.1 deg
  const double s = std::sin(33.1 * M_PI / 180), R = (1 + s) / (1 - s);
  CHECK(failure_invariant(FailureCriterion::lade_duncan, R, 0) == Approx(46.389).margin(0.001));
  CHECK(failure_invariant(FailureCriterion::matsuoka_nakai, R, 0) == Approx(12.400).margin(0.001));
  CHECK(criterion_phi_deg(FailureCriterion::lade_duncan, 40, 0) == Approx(40).margin(1e-9));
  CHECK_THROWS_AS(criterion_phi_deg(FailureCriterion::lade_duncan, 40, 1.5), std::invalid_argument);
  CHECK_THROWS_AS(criterion_phi_deg(FailureCriterion::matsuoka_nakai, 95, 0.5), std::invalid_argument);
}

TEST_CASE("a study's range over seeds is by nearest rank and its verdicts weigh a trend by Student's t against the seeds' scatter", "[study]") {
  using namespace granlab::study;
  // eight seeds: the 5-95 % range is the smallest and largest; twenty: the 1st and 19th
  const Spread s8 = spread_of({5, 1, 7, 3, 8, 2, 6, 4, NAN});
  CHECK(s8.n == 8);
  CHECK(s8.median == 4.5);
  CHECK(s8.lo == 1);
  CHECK(s8.hi == 8);
  CHECK(s8.var == Approx(6.0));
  std::vector<double> v20;
  for (int k = 1; k <= 20; ++k) v20.push_back(k);
  const Spread s20 = spread_of(v20);
  CHECK(s20.lo == 1);
  CHECK(s20.hi == 19);
  CHECK(text(s8) == "4.5 [1.0-8.0] (8)");

  // a rise of 2 per unit over a scatter of about 0.3 agrees; its mirror does not
  const std::vector<double> x = {0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1};
  const std::vector<double> noise = {0.3, -0.2, -0.1, 0.2, -0.3, 0.1, -0.2, 0.3, -0.1};
  std::vector<double> up, down, flat;
  for (size_t k = 0; k < x.size(); ++k) up.push_back(2 * x[k] + noise[k]), down.push_back(-2 * x[k] + noise[k]), flat.push_back(noise[k]);
  CHECK(trend(x, up, +1, "y on x").word == "agrees");
  CHECK(trend(x, down, +1, "y on x").word == "does not agree");
  CHECK(trend(x, flat, +1, "y on x").word == "not resolved");
  CHECK(trend({0, 1}, {0, 1}, +1, "y on x").word == "not tested");  // two points: no scatter
  // two groups: the difference of means over s sqrt(1/n_a + 1/n_b), s pooled
  CHECK(compare({40, 41, 39}, {35, 36, 34}, +1, "a - b").word == "agrees");
  CHECK(compare({40, 41, 39}, {39.5, 40.5, 38.5}, +1, "a - b").word == "not resolved");  // t 0.61
  // one run against three: the three's scatter (s = 1) weighs it, t = 6 / sqrt(1 + 1/3) =
  // 5.2 on 2 degrees of freedom, past their bar of 4.30; t = 4 / 1.155 = 3.5 is not
  const Verdict one = compare({41}, {35, 36, 34}, +1, "a - b");
  CHECK(one.word == "agrees");
  CHECK(one.why.find("t +5.2 on 2 dof") != std::string::npos);
  CHECK(compare({39}, {35, 36, 34}, +1, "a - b").word == "not resolved");
  CHECK(compare({35.5}, {35, 36, 34}, +1, "a - b").word == "not resolved");
  CHECK(compare({40}, {35}, +1, "a - b").word == "not tested");
  CHECK(compare({}, {35, 36}, +1, "a - b").word == "not tested");
  CHECK(both(judge(3, 1, 10, +1, "a"), judge(1, 1, 10, +1, "b")).word == "not resolved");
  CHECK(both(judge(3, 1, 10, +1, "a"), judge(-3, 1, 10, +1, "b")).word == "does not agree");
  // the bar is Student's: t = 4.1 on one degree of freedom (three points on a line) is
  // not resolved, on eight it agrees
  CHECK(t_critical(1) == Approx(12.706));
  CHECK(t_critical(8) == Approx(2.306));
  CHECK(t_critical(1000) == Approx(1.960));
  CHECK(judge(4.1, 1, 1, +1, "a").word == "not resolved");
  CHECK(judge(4.1, 1, 8, +1, "a").word == "agrees");
}

TEST_CASE("a difference within strata is pooled by n_a n_b / (n_a + n_b) and weighed by the scatter within every group", "[study]") {
  using namespace granlab::study;
  // stratum 1: 2.0 - 1.0 = 1 (weight 2 * 2 / 4 = 1); stratum 2: 5 - 3 = 2 (weight 1 * 2 / 3);
  // stratum 3 has one side only: its scatter counts, its mean does not. Effect
  // (1 + 4/3) / (5/3) = 1.4; within-group sums of squares 2 + 2 + 0 + 2 + 2 = 8 over
  // 9 - 5 = 4 dof, s^2 = 2, se = sqrt(2 / (5/3)) = 1.095, t = 1.28 under the bar 2.776.
  const std::vector<std::pair<std::vector<double>, std::vector<double>>> strata = {
      {{1, 3}, {0, 2}}, {{5}, {2, 4}}, {{}, {10, 12}}};
  const Verdict v = stratified_compare(strata, +1, "d");
  INFO(v.why);
  CHECK(v.word == "not resolved");
  CHECK(v.why.find("d +1.4 +- 1.1 (t +1.3 on 4 dof, bar 2.78)") == 0);
  // the strata's own offsets (10 here) do not enter: the same data with stratum 2 shifted
  // by +10 on both sides gives the same verdict, where pooling all runs would not
  const std::vector<std::pair<std::vector<double>, std::vector<double>>> shifted = {
      {{1, 3}, {0, 2}}, {{15}, {12, 14}}, {{}, {10, 12}}};
  CHECK(stratified_compare(shifted, +1, "d").why == v.why);
  // tighter groups resolve it, against the sign too
  const std::vector<std::pair<std::vector<double>, std::vector<double>>> tight = {
      {{1.9, 2.1}, {0.9, 1.1}}, {{5}, {2.9, 3.1}}, {{}, {10, 10.2}}};
  CHECK(stratified_compare(tight, +1, "d").word == "agrees");
  CHECK(stratified_compare(tight, -1, "d").word == "does not agree");
  // no stratum with both sides
  CHECK(stratified_compare({{{1, 2}, {}}, {{}, {3, 4}}}, +1, "d").word == "not tested");
}
