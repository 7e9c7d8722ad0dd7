// calibrate/features.hpp -- a drained triaxial curve, the features a geotechnical
// engineer reads off it, and the curve-to-curve error that a calibration minimises.
//
// The same functions read a measured curve and a model's, so their features compare
// like with like. Conventions as in the engine: compression positive, strains as
// fractions, eps_v = (V - V0) / V0 dilation positive; sin(phi_mob) = (s1 - s3)/(s1 + s3).
#pragma once

#include <string>
#include <vector>

namespace granlab {

struct TriaxialCurve {
  std::vector<double> eps_a;   // axial strain from the start of shearing (fraction)
  std::vector<double> eps_v;   // volumetric strain, dilation positive (fraction)
  std::vector<double> sigma1;  // Pa, axial
  std::vector<double> sigma3;  // Pa, radial (cell)
  std::vector<double> sigma2;  // Pa, intermediate; empty: sigma2 = sigma3
  size_t size() const { return eps_a.size(); }
};

// The stress ratio a calibration compares.
enum class StressRatio {
  sigma1_over_sigma3,  // s1 / s3
  q_over_p,            // q / p = (s1 - s3) / ((s1 + s2 + s3) / 3)
};

double stress_ratio(const TriaxialCurve& c, size_t i, StressRatio kind);

// The features of a curve up to `max_strain` (axial, fraction).
struct CurveFeatures {
  double e50 = 0;            // secant modulus at half the peak deviator, over the mean sigma3 (E50 / sigma3)
  double phi_peak_deg = 0;   // peak mobilised friction angle
  double eps_a_peak = 0;     // axial strain at the peak (fraction)
  double psi_max_deg = 0;    // max dilatancy angle: sin psi = D / (2 + D), D = d eps_v / d eps_a
                             // (dilation positive) by least squares over 1 % of strain
  double phi_end_deg = 0;    // friction angle at the end: mean sin(phi) over the last 10 % of the strain range
  double eps_v_end = 0;      // volumetric strain at the end (fraction)
  double eps_v_ratio_50 = 0; // the volume's path before the peak: eps_v / eps_a from the first point to
                             // E50's (dilation positive; -(1 - 2 nu) for an elastic solid, below -1
                             // where the grains compact, as against a flexible membrane)
};

inline constexpr int kFeatureCount = 7;
// names and units, in CurveFeatures' order: "log10_E50/sigma3" (the modulus compared
// by its logarithm), "phi_peak_deg", ...
const std::vector<std::string>& feature_names();
// The features a calibration traces unless told otherwise: the first six, those a
// laboratory report gives (issue #17's list). The volume's path before the peak is read
// and written always, and traced where a calibration names it ("features"): a
// laboratory's small-strain volume reading carries bedding and membrane penetration,
// and on the hidden rolling set it moved the refit's start by the data's noise
// (CALIBRATION.md, session 33).
std::vector<int> default_features();
std::vector<double> feature_vector(const CurveFeatures& f);

// Throws std::invalid_argument on a curve with fewer than 3 points below max_strain.
CurveFeatures curve_features(const TriaxialCurve& c, double max_strain);

// Linear interpolation of column `y` of a curve at axial strain `e` (clamped to its ends).
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double e);

// The curve read at the axial strains `at` (ascending): every column interpolated
// linearly there, the strains beyond the curve's last left out. A model's features are
// read on the measured curve's strains, so that both sides have the same first point
// (a measured curve rarely starts at zero strain, and E50 is read from its first point),
// the same spacing for the peak and the dilatancy windows, and the same last point.
TriaxialCurve sampled_at(const TriaxialCurve& c, const std::vector<double>& at);

// The mean of several runs' curves (the packings a measured specimen stands for), on the
// first curve's strains up to the shortest curve's end: every column the mean of the
// curves interpolated there (sigma2 when every curve has it). One curve gives itself; none
// an empty curve.
TriaxialCurve mean_curve(const std::vector<const TriaxialCurve*>& curves);

// The intermediate principal stress ratio b = (s2 - s3) / (s1 - s3) a curve was sheared
// at: the median over its records whose deviator s1 - s3 is at least a fifth of its
// largest (below, b is the ratio of two small numbers); 0 for a curve without sigma2
// (conventional triaxial compression, s2 = s3); NaN when no record has a deviator.
double measured_b(const TriaxialCurve& c);

// How far a model curve lies from a measured one: the RMS of the differences at the
// measured strains in (0, min(max_strain, the model's last strain)], each normalised by
// the measured curve's range there (at least 0.1 for the ratio and 1e-3 for eps_v).
struct CurveError {
  double stress_ratio = 0;  // RMS of (R_model - R_measured) / range(R_measured)
  double eps_v = 0;         // RMS of (eps_v_model - eps_v_measured) / range(eps_v_measured)
  int points = 0;
  // the weighted combination: sqrt((w_r e_r^2 + w_v e_v^2) / (w_r + w_v))
  double combined(double w_ratio, double w_eps_v) const;
};
CurveError curve_error(const TriaxialCurve& model, const TriaxialCurve& measured, double max_strain, StressRatio kind);
// The same for the mean of several model curves (packing seeds) at each measured strain,
// compared up to the shortest of them.
CurveError curve_error(const std::vector<const TriaxialCurve*>& models, const TriaxialCurve& measured, double max_strain,
                       StressRatio kind);

}  // namespace granlab
