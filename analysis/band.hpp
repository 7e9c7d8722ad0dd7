// analysis/band.hpp -- objective shear-band detection from particle rotation fields.
//
// Input: for each particle its initial centroid, its accumulated rotation vector and its
// diameter (seed 004 section 3: rotation maps). A band is a slab
//   |n . x - rho| < h / 2
// whose particles rotate more than the rest. The three views (X1-X2, X1-X3, X2-X3; X1
// the axial sigma1 direction, X3 the sigma3 direction) each use the rotation about the
// view's normal; the 3D plane uses the full rotation magnitude.
//
// Algorithm (per view, and for the 3D plane):
//  1. Rank transform: u_i = rank of |rotation_i| / (N - 1) in [0, 1]. Ranks make the
//     detection insensitive to the heavy tail of rotations and to their unit. Then the
//     height profile is removed: the mean rank in bins of 1 d50 along the view's
//     vertical axis (X1 in X1-X2 and X1-X3 and for the 3D plane, X2 in X2-X3: the
//     axis of the platens facing the view's ends) is subtracted (and the overall mean
//     added back). Rigid platens hold the grains at the specimen's ends (the dead zones
//     of end restraint) while the middle turns more (barrelling): a structure in height
//     alone, which is not a band, yet a slab search on the raw ranks explains it with a
//     flatter slab across the middle. In the specimens of benchmarks/RESULTS.md that
//     flattened clear bands by 15-25 deg (a band seen at 59 deg was put at 38) and made
//     horizontal "bands" of the end zones. A band crossing the specimen contributes
//     nearly the same to every height, so removing the profile leaves it; a band that
//     does not reach the ends (inclination below atan(height / width)) loses part of
//     its contrast. `remove_height_profile = false` gives the plain search.
//  2. Exhaustive slab search: for every normal direction n (views: 0-180 deg in 1 deg;
//     3D: a Fibonacci set of directions on the half sphere), the projections s = n . x
//     are binned at 0.5 d50; for every slab of h = 2 to 20 d50 (whole bins) and every
//     position, the explained variance of the in/out split
//       eta2 = n_in n_out (mean_in - mean_out)^2 / (N sum (u - mean)^2)
//     is formed from prefix sums (slabs with mean_in < mean_out, or holding fewer than
//     3 % of the particles on either side, are skipped). The best slab is refined by a
//     finer search around it (0.1 deg or 1 deg in 3D, 0.1 d50 bins).
//  3. Null: the same search on the ranks randomly permuted among the particles (fixed
//     seed, `permutations` times) gives eta2 of the best band in a field with no band
//     for the same geometry. z = (eta2 - mean_null) / sd_null;
//     confidence = (eta2 - mean_null) / (1 - mean_null), the variance explained beyond
//     chance, in [0, 1] (z uses the coarse search's eta2, the confidence the refined
//     one). A band is reported (detected) when z >= min_z and confidence >=
//     min_confidence; a slab with z >= min_z but less confidence is a weak band: a
//     structure beyond chance that explains less than min_confidence of the variance
//     (it is reported with its angle and marked weak, and no pattern is built on it).
//     A detected band must also rotate: the mean rotation magnitude (the one the search
//     ranked) inside the slab is at least min_rotation_ratio (2) times the mean outside
//     it. Ranks see order, not size, so a broad slab whose grains all turn a little more
//     than the rest can pass the first two bars; seed 000's bands turn 5-17 times as much
//     as the grains outside them, so a slab below twice is a weak band too.
//  4. A second band: the search is repeated on the particles outside the first; a band
//     found there (with its own null) whose direction differs by more than 20 deg is a
//     second band, and the two are conjugate when they lean to opposite sides of the
//     view's vertical axis at inclinations within 15 deg of each other.
//  5. How well the angle is fixed (views, a band beyond chance): the coarse search is
//     repeated on `half_samples` random halves of the particles; the 5-95 % range of
//     their inclinations is `inclination_range`. It asks how much the angle depends on
//     which grains are looked at: a sharp band in a wide specimen fixes it to a few
//     degrees; a band as thick as the specimen is wide, or two competing zones, leave a
//     wide range. (Half-samples spread about sqrt(2) wider than the full sample would;
//     the range is a guide, not a confidence interval.)
//  6. The band's width as a reader means it: the slab of step 2 is the one that splits
//     the ranks best, which on a band whose rotation falls off smoothly across it (a
//     Gaussian profile) is 1.3-1.8x the profile's full width at half maximum, while on a
//     sharp-edged band it is the band. So beside the slab the profile itself is read:
//     the particles taking part are binned at 0.5 d50 along the band normal; each bin
//     gives the interquartile mean of the rotation along the band's mean spin (in a view
//     the rotation about the view's normal, signed with the band's sense; for the 3D
//     plane the projection on the mean rotation vector of the slab's grains). Signed,
//     the spin-free grains' scatter averages out (a magnitude would add it to the
//     profile's tails and read a Gaussian band 10-16 % narrow); the interquartile mean
//     is steadier than a median where a bin's grains are split between those that turn
//     and those that do not. The profile bg + A exp(-|(s - c) / a|^p) is fitted to the
//     bins by least squares weighted by their particle counts, on a grid of shapes p = 2
//     (Gaussian) to 20 (nearly sharp-edged), centres c inside the slab (0.25 d50 apart)
//     and full widths 2 a (ln 2)^(1/p) from 1 d50 to twice the slab (0.1 d50 apart), bg
//     and A in closed form; the width is the best fit's full width at half maximum.
//     Planted Gaussian and sharp-edged bands of 5-9 d50 read within 2 %. Where two bands
//     cross inside one slab the profile has two humps, and the fit takes the dominant.
// Inclination: the acute angle between the band line and the view's horizontal axis
// (X3 in X1-X3 and X2-X3, X2 in X1-X2), as in seed 004 (angle with sigma3).
// Pattern (3D): "pyramid" when a band is found in X1-X3 and in X2-X3 or X1-X2 (the seed
// names X1-X3 and X2-X3; for b = 0 X2 and X3 are equivalent, so either second view
// counts); "prism" when in X1-X3 only; "none" when in no view; "other" otherwise.
// Both second views hold X2, so a specimen thinner across X2 than the X1-X3 band is wide
// can show a band in X1-X3 alone: a prism by its shape, whatever the grains do. The
// pattern then cannot tell a pyramid from a prism (pattern_testable false): the
// specimen's span across X2 (the span its grains fill: their centroids' extent plus one
// d50) must be at least that band's width (the fitted profile's FWHM where read, else its
// slab). It is the least a second view needs, not a promise that one would show.
#pragma once

#include "../engine/world.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace granlab {

struct RotationField {
  std::vector<Vec3> position;   // m, initial centroids
  std::vector<Vec3> rotation;   // rad, accumulated rotation vectors
  std::vector<double> diameter; // m
};

// Median diameter by solid volume (d^3-weighted), as a sieve would give it.
double median_diameter(const std::vector<double>& d);

struct BandOptions {
  double min_thickness_d50 = 2;
  double max_thickness_d50 = 20;
  double min_side_fraction = 0.03;  // least share of particles inside and outside
  int permutations = 19;            // null fields per view search
  int permutations_3d = 9;          // null fields of the 3D plane search
  uint64_t seed = 20240601;
  double min_z = 5;
  double min_confidence = 0.05;
  double min_rotation_ratio = 2;    // mean rotation inside / outside of a detected band
  int directions_3d = 1500;         // coarse normals on the half sphere
  int half_samples = 40;            // random halves for the angle's spread of a view's band
  bool remove_height_profile = true; // step 1: the ranks less their mean at each height
};

struct Band {
  Vec3 normal = Vec3::Zero();  // unit, in the specimen frame (in the view plane for a view)
  double offset = 0;           // m, rho: n . x of the slab's mid-plane
  double thickness = 0;        // m, h
  double thickness_d50 = 0;
  double width = 0;            // m, full width at half maximum of the fitted rotation profile across it (step 6); 0 when not read
  double width_d50 = 0;
  double direction_deg = 0;    // views: the band line's angle from the horizontal axis, [0, 180)
  double inclination_deg = 0;  // views: acute angle to the horizontal axis; 3D: to the X2-X3 plane
  // views, a significant best band: the 5-95 % range of the inclination over random
  // halves of the particles (step 5); has_range says it is set
  std::array<double, 2> inclination_range{0, 0};
  bool has_range = false;
  double eta2 = 0;             // variance of the rotation ranks explained by the slab
  double null_eta2 = 0;        // mean eta2 of the best slab in permuted fields
  double z = 0;                // (eta2 - null mean) / null sd
  double confidence = 0;       // (eta2 - null mean) / (1 - null mean)
  double rotation_ratio = 0;   // mean rotation magnitude inside / outside
  long inside = 0;             // particles inside
  bool significant = false;   // z >= min_z
  bool detected = false;      // significant, confidence >= min_confidence, rotation_ratio >= min_rotation_ratio
  const char* status() const { return detected ? "detected" : significant ? "weak" : "none"; }
  bool contains(const Vec3& x) const { return std::abs(normal.dot(x) - offset) < 0.5 * thickness; }
};

struct ViewBands {
  std::string name;             // "X1-X3"
  int horizontal = 0, vertical = 0, normal_axis = 0;  // axis indices 0..2
  Band best;                    // detected or not (its numbers say how close it came)
  Band second;                  // a second band, when detected
  bool conjugate = false;
};

struct BandReport {
  double d50 = 0;                 // m
  std::array<ViewBands, 3> views; // X1-X2, X1-X3, X2-X3
  Band plane;                     // the 3D band plane
  std::string pattern;            // pyramid, prism, none, other
  std::array<double, 3> extent_d50{};  // the span the grains fill along X1, X2, X3 (centroids' extent + 1), in d50
  bool pattern_testable = false;  // an X1-X3 band was found and X2 spans at least its width (above)
  // The band used for inside/outside statistics: X1-X3's when found, else the plane's.
  const Band* chosen() const;
};

BandReport detect_bands(const RotationField& f, const BandOptions& opt = {});

// The theory angles (deg) from the peak friction angle phi and dilatancy angle psi (deg).
struct TheoryAngles {
  double mohr_coulomb, roscoe, arthur;
};
TheoryAngles band_theory_angles(double phi_deg, double psi_deg);

}  // namespace granlab
