// analysis/failure_criteria.cpp -- see failure_criteria.hpp.
#include "failure_criteria.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace granlab {

double failure_invariant(FailureCriterion c, double R, double b) {
  const double s1 = R, s2 = 1 + b * (R - 1), s3 = 1;
  const double i1 = s1 + s2 + s3, i3 = s1 * s2 * s3;
  if (c == FailureCriterion::lade_duncan) return i1 * i1 * i1 / i3;
  const double i2 = s1 * s2 + s2 * s3 + s3 * s1;
  return i1 * i2 / i3;
}

double criterion_phi_deg(FailureCriterion c, double phi_tc_deg, double b) {
  if (!(phi_tc_deg > 0 && phi_tc_deg < 90)) throw std::invalid_argument("criterion_phi_deg: phi at b = 0 must lie in (0, 90) deg");
  if (!(b >= 0 && b <= 1)) throw std::invalid_argument("criterion_phi_deg: b must lie in [0, 1]");
  constexpr double deg = std::numbers::pi / 180;
  const double s = std::sin(phi_tc_deg * deg);
  const double target = failure_invariant(c, (1 + s) / (1 - s), 0);
  // the invariant ratio grows with R above 1 at every b in [0, 1]; bracket, then bisect
  double lo = 1, hi = 2;
  while (failure_invariant(c, hi, b) < target) hi *= 2;
  for (int k = 0; k < 200 && hi - lo > 1e-13 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (failure_invariant(c, mid, b) < target ? lo : hi) = mid;
  }
  const double R = 0.5 * (lo + hi);
  return std::asin((R - 1) / (R + 1)) / deg;
}

}  // namespace granlab
