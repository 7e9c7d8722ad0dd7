// analysis/failure_criteria.hpp -- the friction angle phi(b) that the classical
// three-dimensional failure criteria predict from the triaxial compression angle, the
// curves seed 004 fig. 9 draws against its b sweep.
//
// Principal stresses s1 >= s2 >= s3 at failure, b = (s2 - s3)/(s1 - s3), R = s1/s3, and
// the mobilised friction angle of the seed, sin phi = (s1 - s3)/(s1 + s3) = (R - 1)/(R + 1).
// With s3 = 1: s1 = R, s2 = 1 + b (R - 1), and
//   Lade & Duncan (1975):    I1^3 / I3 = eta1             (cohesionless, no curvature: m = 0)
//   Matsuoka & Nakai (1974): I1 I2 / I3 = K_MN
// with I1 = s1 + s2 + s3, I2 = s1 s2 + s2 s3 + s3 s1, I3 = s1 s2 s3. Each constant is set
// by phi at b = 0 (s2 = s3); then for every b the failure R is the root of the criterion
// above R = 1 (both invariant ratios rise monotonically with R there), found by bisection.
// Lade-Duncan's phi(b) rises from b = 0, peaks near b = 0.5 and ends above phi(0);
// Matsuoka-Nakai's peaks near b = 0.3-0.4 and returns to phi(0) at b = 1.
#pragma once

namespace granlab {

enum class FailureCriterion { lade_duncan, matsuoka_nakai };

// The criterion's invariant ratio (I1^3/I3 or I1 I2/I3) at R = s1/s3 and b.
double failure_invariant(FailureCriterion c, double R, double b);

// phi(b) in degrees for a material whose triaxial compression angle is phi_tc_deg
// (0 < phi_tc_deg < 90, 0 <= b <= 1); throws std::invalid_argument outside those ranges.
double criterion_phi_deg(FailureCriterion c, double phi_tc_deg, double b);

}  // namespace granlab
