// Band detection (analysis/band.hpp) on synthetic rotation fields with planted bands:
// inclinations 50, 60, 70 deg and thicknesses 5-15 d50 recovered within 2 deg and 20 %;
// a field with no band reports none; two conjugate bands are both found; a prism and a
// pyramid are told apart.
#include "analysis/band.hpp"

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

using namespace granlab;

namespace {

constexpr double kRad = std::numbers::pi / 180.0;

struct PlantedBand {
  Vec3 normal;   // unit
  double thickness;  // sharp: the band's width; gaussian: the full width at half maximum
  Vec3 spin;     // rotation vector added inside the band (at its mid-plane when gaussian), rad
  bool gaussian = false;  // the spin falls off as a Gaussian of the distance from the mid-plane
};

// Particles of diameter 1 on a jittered unit grid in a box of n1 x n2 x n3 (X1, X2, X3)
// around the origin; background rotations N(0, 0.05) per component; inside each planted
// band its spin, scaled by a factor of N(1, 0.5) (a Gaussian band: its spin times
// exp(-4 ln 2 s^2 / FWHM^2) at distance s from its mid-plane, on every particle).
RotationField synthetic_field(int n1, int n2, int n3, const std::vector<PlantedBand>& bands, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  RotationField f;
  for (int i = 0; i < n1; ++i)
    for (int j = 0; j < n2; ++j)
      for (int k = 0; k < n3; ++k) {
        const Vec3 x(i - 0.5 * (n1 - 1) + jitter(rng), j - 0.5 * (n2 - 1) + jitter(rng), k - 0.5 * (n3 - 1) + jitter(rng));
        Vec3 r(0.05 * noise(rng), 0.05 * noise(rng), 0.05 * noise(rng));
        for (const PlantedBand& b : bands) {
          const double s = b.normal.dot(x);
          if (b.gaussian)
            r += b.spin * (1 + 0.5 * noise(rng)) * std::exp(-4 * std::numbers::ln2 * s * s / (b.thickness * b.thickness));
          else if (std::abs(s) < 0.5 * b.thickness)
            r += b.spin * (1 + 0.5 * noise(rng));
        }
        f.position.push_back(x);
        f.rotation.push_back(r);
        f.diameter.push_back(1.0);
      }
  return f;
}

// A band seen in the X1-X3 view, its line at alpha deg from X3, spinning about X2.
PlantedBand x13_band(double alpha_deg, double thickness) {
  const double a = alpha_deg * kRad;
  return {Vec3(std::cos(a), 0, -std::sin(a)), thickness, Vec3(0, 0.2, 0)};
}

}  // namespace

TEST_CASE("planted bands: inclination within 2 deg and thickness within 20 %", "[band]") {
  for (double alpha : {50.0, 60.0, 70.0})
    for (double h : {5.0, 10.0, 15.0}) {
      const RotationField f = synthetic_field(50, 6, 50, {x13_band(alpha, h)}, static_cast<uint32_t>(alpha * 100 + h));
      const BandReport r = detect_bands(f);
      const ViewBands& v = r.views[1];
      std::printf("planted %2.0f deg %4.1f d50: found %6.2f deg (half-samples %.0f-%.0f) %5.2f d50 eta2 %.3f z %.1f confidence %.3f\n",
                  alpha, h, v.best.inclination_deg, v.best.inclination_range[0], v.best.inclination_range[1],
                  v.best.thickness_d50, v.best.eta2, v.best.z, v.best.confidence);
      REQUIRE(v.best.detected);
      CHECK(v.best.rotation_ratio > 3.0);
      CHECK(std::abs(v.best.inclination_deg - alpha) < 2.0);
      // a sharp band in a wide field fixes its angle: every half of the grains sees it
      REQUIRE(v.best.has_range);
      CHECK(v.best.inclination_range[0] <= alpha + 2.0);
      CHECK(v.best.inclination_range[1] >= alpha - 2.0);
      CHECK(v.best.inclination_range[1] - v.best.inclination_range[0] <= 6.0);
      CHECK(std::abs(v.best.thickness_d50 - h) < 0.2 * h);
      CHECK_FALSE(v.second.detected);
      CHECK(r.pattern == "prism");
    }
}

// The slab that splits the ranks best is the band on a sharp-edged band but 1.4-1.8x the
// full width at half maximum on a smooth one; the profile width (band.hpp, step 6) reads
// both as the width a reader means, within 20 %.
TEST_CASE("the profile width reads smooth and sharp-edged bands within 20 %", "[band]") {
  for (bool gaussian : {false, true})
    for (double fwhm : {5.0, 7.0, 9.0}) {
      PlantedBand planted = x13_band(60, fwhm);
      planted.gaussian = gaussian;
      const RotationField f = synthetic_field(50, 6, 50, {planted}, static_cast<uint32_t>(fwhm * 10 + gaussian));
      const BandReport r = detect_bands(f);
      const ViewBands& v = r.views[1];
      std::printf("planted %s %.0f d50 at 60 deg: slab %5.2f d50, profile width %5.2f d50, at %.1f deg\n",
                  gaussian ? "Gaussian (FWHM)" : "sharp-edged", fwhm, v.best.thickness_d50, v.best.width_d50,
                  v.best.inclination_deg);
      REQUIRE(v.best.detected);
      CHECK(std::abs(v.best.inclination_deg - 60) < 3.0);
      CHECK(std::abs(v.best.width_d50 - fwhm) < 0.2 * fwhm);
    }
}

TEST_CASE("a field with no band reports none", "[band]") {
  const RotationField f = synthetic_field(24, 24, 24, {}, 7);
  const BandReport r = detect_bands(f);
  for (const ViewBands& v : r.views) {
    std::printf("no band, %s: eta2 %.4f null %.4f z %.2f\n", v.name.c_str(), v.best.eta2, v.best.null_eta2, v.best.z);
    CHECK_FALSE(v.best.detected);
  }
  CHECK_FALSE(r.plane.detected);
  CHECK(r.pattern == "none");
  CHECK(r.chosen() == nullptr);
}

TEST_CASE("a broad slab whose grains turn only a little more than the rest is a weak band, not a band", "[band]") {
  // ranks see order, not size: a slab 12 d50 thick (four tenths of the grains) adding a
  // spin as large as the background's noise passes z and the confidence, yet its grains
  // turn about 1.6 times as much as the rest, not the 5-17 times of seed 000's bands
  PlantedBand mild = x13_band(60, 12);
  mild.spin = Vec3(0, 0.05, 0);
  const RotationField f = synthetic_field(30, 6, 30, {mild}, 5);
  BandOptions ranks_only;
  ranks_only.min_rotation_ratio = 0;
  const ViewBands by_ranks = detect_bands(f, ranks_only).views[1];
  const BandReport r = detect_bands(f);
  const ViewBands& v = r.views[1];
  std::printf("mild slab: %.2f deg %.2f d50, z %.1f confidence %.3f rotation ratio %.2f\n", v.best.inclination_deg,
              v.best.thickness_d50, v.best.z, v.best.confidence, v.best.rotation_ratio);
  REQUIRE(by_ranks.best.detected);  // the first two bars alone would call it a band
  CHECK(v.best.significant);
  CHECK(std::abs(v.best.inclination_deg - 60) < 3.0);
  CHECK(v.best.rotation_ratio > 1.2);
  CHECK(v.best.rotation_ratio < 2.0);
  CHECK_FALSE(v.best.detected);
  CHECK(std::string(v.best.status()) == "weak");
  CHECK(r.pattern == "none");
}

TEST_CASE("two conjugate bands are both found", "[band]") {
  PlantedBand up = x13_band(60, 6), down = x13_band(120, 6);
  down.spin = -up.spin;  // conjugate bands shear in opposite senses
  const RotationField f = synthetic_field(50, 6, 50, {up, down}, 11);
  const ViewBands v = detect_bands(f).views[1];
  std::printf("conjugate: %.2f deg (dir %.1f) and %.2f deg (dir %.1f)\n", v.best.inclination_deg, v.best.direction_deg,
              v.second.inclination_deg, v.second.direction_deg);
  REQUIRE(v.best.detected);
  REQUIRE(v.second.detected);
  CHECK(v.conjugate);
  CHECK(std::abs(v.best.inclination_deg - 60) < 2.0);
  CHECK(std::abs(v.second.inclination_deg - 60) < 2.0);
  CHECK(std::abs(v.best.direction_deg - v.second.direction_deg) > 40);
}

TEST_CASE("a prism and a pyramid are told apart, and the 3D plane is fitted", "[band]") {
  const PlantedBand b13 = x13_band(60, 6);
  // the second band of a pyramid, seen in X2-X3: its line leans at 60 deg from X3
  const double a = 60 * kRad;
  const PlantedBand b23{Vec3(0, std::cos(a), -std::sin(a)), 6, Vec3(0.2, 0, 0)};
  const BandReport prism = detect_bands(synthetic_field(24, 24, 24, {b13}, 3));
  const BandReport pyramid = detect_bands(synthetic_field(24, 24, 24, {b13, b23}, 4));
  CHECK(prism.pattern == "prism");
  CHECK(pyramid.pattern == "pyramid");
  // a cube 24 grains across holds a second view's band of 6 d50
  CHECK(prism.pattern_testable);
  CHECK(pyramid.pattern_testable);
  CHECK(std::abs(pyramid.views[2].best.inclination_deg - 60) < 2.0);
  // the prism's 3D plane has the planted normal
  REQUIRE(prism.plane.detected);
  const double angle = std::acos(std::min(1.0, std::abs(prism.plane.normal.dot(b13.normal)))) / kRad;
  std::printf("prism plane: normal (%.3f %.3f %.3f), %.2f deg off, %.2f d50\n", prism.plane.normal.x(),
              prism.plane.normal.y(), prism.plane.normal.z(), angle, prism.plane.thickness_d50);
  CHECK(angle < 3.0);
  CHECK(std::abs(prism.plane.thickness_d50 - 6) < 1.2);
  CHECK(std::abs(prism.plane.width_d50 - 6) < 1.2);  // the profile along the mean spin, in 3D
}

// A slab six grains thick across X2 (the seed study's is 5.8 d50) cannot hold a band of
// 10 d50 in either view that holds X2: its X1-X3 band is a prism by the slab's shape, and
// the report says the pattern cannot tell. The span is the centroids' extent plus one
// d50: a grid of n grains with +-0.3 jitter spans n +- 0.6.
TEST_CASE("a specimen thinner across X2 than its band is wide cannot tell a pyramid from a prism", "[band]") {
  const BandReport thin = detect_bands(synthetic_field(50, 6, 50, {x13_band(60, 10)}, 5));
  REQUIRE(thin.views[1].best.detected);
  CHECK(thin.pattern == "prism");
  CHECK(thin.extent_d50[0] >= 49.4);
  CHECK(thin.extent_d50[0] <= 50.6);
  CHECK(thin.extent_d50[1] >= 5.4);
  CHECK(thin.extent_d50[1] <= 6.6);
  CHECK_FALSE(thin.pattern_testable);
  // the same band across a specimen 16 grains thick: a second view could show one
  const BandReport thick = detect_bands(synthetic_field(50, 16, 50, {x13_band(60, 10)}, 5));
  REQUIRE(thick.views[1].best.detected);
  CHECK(thick.pattern == "prism");
  CHECK(thick.pattern_testable);
  // no band in X1-X3: nothing to test
  const BandReport none = detect_bands(synthetic_field(24, 24, 24, {}, 6));
  CHECK(none.pattern == "none");
  CHECK_FALSE(none.pattern_testable);
}

TEST_CASE("theory angles and the volume median diameter", "[band]") {
  const TheoryAngles t = band_theory_angles(40, 10);
  CHECK(t.mohr_coulomb == Approx(65));
  CHECK(t.roscoe == Approx(50));
  CHECK(t.arthur == Approx(57.5));
  // one grain of 2 outweighs seven of 1 (8 > 7): the volume median is 2
  CHECK(median_diameter({1, 1, 1, 1, 1, 1, 1, 2}) == Approx(2));
  CHECK(median_diameter({1, 1, 1, 1, 1, 1, 1, 1, 1, 2}) == Approx(1));
}

TEST_CASE("a faint band's angle varies over half-samples, a sharp band's does not", "[band]") {
  // the same 60-deg band, 6 d50 thick, in a field 30 x 6 x 30, spinning 0.2 rad (sharp)
  // and 0.03 rad (faint: the background's own rotations have an sd of 0.05)
  std::array<double, 2> width{};
  for (int k = 0; k < 2; ++k) {
    PlantedBand b = x13_band(60.0, 6.0);
    b.spin *= k == 0 ? 1.0 : 0.15;
    const RotationField f = synthetic_field(30, 6, 30, {b}, 777);
    const BandReport r = detect_bands(f);
    const Band& best = r.views[1].best;
    std::printf("60 deg, 6 d50, spin %.2f: found %6.2f deg, half-samples %.0f-%.0f, %s (z %.1f, confidence %.3f)\n",
                b.spin.y(), best.inclination_deg, best.inclination_range[0], best.inclination_range[1], best.status(),
                best.z, best.confidence);
    REQUIRE(best.has_range);
    width[k] = best.inclination_range[1] - best.inclination_range[0];
  }
  CHECK(width[0] <= 4.0);
  CHECK(width[1] >= width[0] + 5.0);
}

TEST_CASE("dead zones at the platens do not flatten a band: the height profile is removed first", "[band]") {
  // A 2 : 1 prism (32 x 6 x 16 d50) whose grains within 8 d50 of the platens turn a
  // quarter as much as those between (end restraint and barrelling: a structure in
  // height alone), crossed by a faint band at 60 deg from one end to the other (it
  // meets the ends inside the dead zones, as a real band does). The plain slab search
  // puts a thick slab flatter, across the middle (29 deg, 17 d50 when written); with the
  // height profile removed the band is found.
  const PlantedBand band = x13_band(60, 4);
  RotationField f = synthetic_field(32, 6, 16, {}, 2024);
  std::mt19937 rng(99);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (size_t i = 0; i < f.position.size(); ++i) {
    const Vec3& x = f.position[i];
    if (std::abs(x.x()) > 8) f.rotation[i] *= 0.25;
    if (std::abs(band.normal.dot(x)) < 0.5 * band.thickness) f.rotation[i] += 0.25 * band.spin * (1 + 0.5 * noise(rng));
  }
  BandOptions plain;
  plain.remove_height_profile = false;
  const Band raw = detect_bands(f, plain).views[1].best;
  const Band found = detect_bands(f).views[1].best;
  std::printf("dead ends: plain search %.1f deg %.1f d50 (%s), height profile removed %.1f deg %.1f d50 (%s)\n",
              raw.inclination_deg, raw.thickness_d50, raw.status(), found.inclination_deg, found.thickness_d50,
              found.status());
  CHECK(std::abs(raw.inclination_deg - 60) > 5.0);  // the bias this step removes
  REQUIRE(found.detected);
  CHECK(std::abs(found.inclination_deg - 60) < 2.0);
  CHECK(std::abs(found.thickness_d50 - 4) < 0.2 * 4);
}
