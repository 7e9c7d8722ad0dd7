// Shape indices (analysis/shape.hpp): closed forms for a sphere and for two-sphere
// clumps, exact disc-union outlines, and the template library's P2 and P3 against seed
// 004 table 1 (sphericity 93 % / 70 %, angularity 8 / 15 deg, within 2 % and 1.5 deg).
#include "analysis/shape.hpp"
#include "app/config/json_reader.hpp"

#include "cli.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

using namespace granlab;
using granlab::test::CliResult;
using granlab::test::granlab_cli;

namespace {

constexpr double kPi = std::numbers::pi;

// Area of the union of two discs of radius r whose centres are d apart (d < 2r).
double two_disc_area(double r, double d) {
  const double lens = 2 * r * r * std::acos(d / (2 * r)) - 0.5 * d * std::sqrt(4 * r * r - d * d);
  return 2 * kPi * r * r - lens;
}

std::vector<SubSphere> library_template(const std::string& name) {
  const Json j = read_json_file(std::string(GRANLAB_SOURCE_DIR) + "/clumps/library/" + name + ".json");
  std::vector<SubSphere> s;
  for (const auto& row : j.at("spheres")) s.push_back({Vec3(row[0], row[1], row[2]), row[3]});
  return s;
}

}  // namespace

TEST_CASE("a sphere has sphericity 1 and angularity 0", "[shape]") {
  const ShapeIndices s = shape_indices({{Vec3(0.3, -1, 2), 0.7}});
  CHECK(s.sphericity == Approx(1.0).epsilon(1e-12));
  CHECK(s.angularity_deg == Approx(0.0).margin(1e-12));
  CHECK(s.a == Approx(1.4));
  CHECK(s.view_area[0] == Approx(kPi * 0.49).epsilon(1e-12));
}

TEST_CASE("two-disc outline: area, perimeter and the two corners in closed form", "[shape]") {
  const double r = 1.3;
  for (double d_over_r : {0.3, 1.0, 1.7}) {
    const double d = d_over_r * r;
    const DiscOutline o = trace_disc_union({{Vec2(0, 0), r}, {Vec2(d, 0), r}});
    const double alpha = std::acos(d / (2 * r));
    CHECK(o.area == Approx(two_disc_area(r, d)).epsilon(1e-12));
    CHECK(o.perimeter == Approx(2 * r * (2 * kPi - 2 * alpha)).epsilon(1e-12));
    REQUIRE(o.corner_turn_deg.size() == 2);
    // the outward normals at a notch are pi - 2 alpha apart
    for (double t : o.corner_turn_deg) CHECK(t == Approx(180.0 - 2 * alpha * 180 / kPi).epsilon(1e-9));
  }
}

TEST_CASE("a ring of discs: the hole's loop is not part of the outline", "[shape]") {
  // six unit discs on a circle of radius 1.9 overlap their neighbours and leave a hole
  std::vector<Disc> ring;
  for (int k = 0; k < 6; ++k) ring.push_back({1.9 * Vec2(std::cos(k * kPi / 3), std::sin(k * kPi / 3)), 1.0});
  const DiscOutline o = trace_disc_union(ring);
  CHECK(o.corner_turn_deg.size() == 6);  // the six outer notches only
  // the outer outline encloses the hole: more than the union of the discs
  const double lens = 2 * std::acos(1.9 / 2) - 0.5 * 1.9 * std::sqrt(4 - 1.9 * 1.9);
  CHECK(o.area > 6 * kPi - 6 * lens);
}

TEST_CASE("a two-sphere clump matches its closed-form sphericity and angularity", "[shape]") {
  // Seen along its axis it is a circle (Ang 0); from the two sides a two-disc outline
  // with two notches of delta = 180 - 2 acos(d / 2r) deg each (eq. 2 fine limit).
  const double r = 0.5;
  for (double d_over_r : {0.5, 1.0, 1.5}) {
    const double d = d_over_r * r;
    // anywhere, along any axis
    const Vec3 axis = Vec3(1, -2, 0.5).normalized();
    const Vec3 at(0.2, 0.1, -0.3);
    const ShapeIndices s = shape_indices({{at, r}, {at + d * axis, r}});
    const double delta = 180.0 - 2 * std::acos(d / (2 * r)) * 180 / kPi;
    const double side = 2 * delta * delta / (3 * 180.0 * 180.0);
    const double area = two_disc_area(r, d);
    const double ai = 2 * area * side / (2 * area + kPi * r * r);
    CHECK(s.sphericity == Approx(std::cbrt(4 * r * r / ((d + 2 * r) * (d + 2 * r)))).epsilon(1e-12));
    CHECK(s.angularity_deg == Approx(180 * ai).epsilon(1e-9));
  }
}

TEST_CASE("library P2 and P3 reproduce seed 004 table 1", "[shape]") {
  const ShapeIndices p1 = shape_indices(library_template("P1"));
  const ShapeIndices p2 = shape_indices(library_template("P2"));
  const ShapeIndices p3 = shape_indices(library_template("P3"));
  std::printf("library: P1 %.4f / %.3f deg, P2 %.4f / %.3f deg, P3 %.4f / %.3f deg\n", p1.sphericity,
              p1.angularity_deg, p2.sphericity, p2.angularity_deg, p3.sphericity, p3.angularity_deg);
  CHECK(p1.sphericity == Approx(1.0));
  CHECK(p1.angularity_deg == Approx(0.0).margin(1e-12));
  CHECK(std::abs(p2.sphericity - 0.93) < 0.02);
  CHECK(std::abs(p2.angularity_deg - 8.0) < 1.5);
  CHECK(std::abs(p3.sphericity - 0.70) < 0.02);
  CHECK(std::abs(p3.angularity_deg - 15.0) < 1.5);
  CHECK(library_template("P2").size() == 4);
  CHECK(library_template("P3").size() == 4);
}

TEST_CASE("the four-sphere search meets its targets and is reproducible", "[shape]") {
  for (auto [psi, ai] : {std::pair{0.93, 8.0}, std::pair{0.80, 12.0}, std::pair{0.70, 15.0}}) {
    const ShapeSearchResult a = search_four_sphere_clump(psi, ai);
    const ShapeSearchResult b = search_four_sphere_clump(psi, ai);
    CHECK(a.indices.sphericity == Approx(psi).margin(0.002));
    CHECK(a.indices.angularity_deg == Approx(ai).margin(0.1));
    REQUIRE(a.spheres.size() == 4);
    for (int k = 0; k < 4; ++k) CHECK(a.spheres[k].center == b.spheres[k].center);
  }
}

TEST_CASE("granlab shape prints sphericity and angularity_deg as JSON", "[shape][cli]") {
  const CliResult r = granlab_cli({"shape", std::string(GRANLAB_SOURCE_DIR) + "/clumps/library/P3.json"}, GRANLAB_BINARY_DIR);
  REQUIRE(r.status == 0);
  const Json j = Json::parse(r.out);
  CHECK(j.at("sphericity").get<double>() == Approx(0.70).margin(0.001));
  CHECK(j.at("angularity_deg").get<double>() == Approx(15.0).margin(0.01));
  // a bad target is refused with exit status 2
  CHECK(granlab_cli({"shape", "--sphericity", "1.5", "--angularity", "8"}, GRANLAB_BINARY_DIR).status == 2);
}
