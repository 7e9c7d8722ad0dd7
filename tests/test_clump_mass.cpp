// Mass properties of clump templates: the union of the sub-spheres, not their sum.
#include "clumps/clump_template.hpp"

#include <catch2/catch.hpp>

#include <numbers>

using namespace granlab;
using std::numbers::pi;

namespace {

// Integral over x in [0, h] of a polynomial in x, by 3-point Gauss-Legendre (exact to degree 5).
template <class F>
double gauss3(double h, F f) {
  const double a = std::sqrt(3.0 / 5.0);
  const double w[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9}, x[3] = {-a, 0, a};
  double s = 0;
  for (int i = 0; i < 3; ++i) s += w[i] * f(0.5 * h * (x[i] + 1));
  return 0.5 * h * s;
}

}  // namespace

TEST_CASE("two overlapping equal spheres match the closed-form lens", "[clumps]") {
  const double r = 1.0e-3;
  for (double d : {0.5e-3, 1.0e-3, 1.5e-3}) {
    // spheres at x = -d/2 and x = +d/2; the lens spans x in [-h, h], h = r - d/2
    const double h = r - d / 2;
    auto rho2 = [&](double x) { return r * r - (x + d / 2) * (x + d / 2); };  // slice radius^2, x >= 0
    const double v_sphere = 4.0 / 3.0 * pi * r * r * r;
    const double v_lens = pi * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12;
    REQUIRE(v_lens == Approx(2 * gauss3(h, [&](double x) { return pi * rho2(x); })).epsilon(1e-12));
    const double lens_axial = 2 * gauss3(h, [&](double x) { return pi * rho2(x) * rho2(x) / 2; });
    const double lens_transverse =
        2 * gauss3(h, [&](double x) { return pi * (rho2(x) * x * x + rho2(x) * rho2(x) / 4); });
    const double union_volume = 2 * v_sphere - v_lens;
    const double i_axial = 2 * 0.4 * v_sphere * r * r - lens_axial;
    const double i_transverse = 2 * (0.4 * v_sphere * r * r + v_sphere * d * d / 4) - lens_transverse;

    const ClumpTemplate t = make_clump_template("pair", {{Vec3(-d / 2, 0, 0), r}, {Vec3(d / 2, 0, 0), r}});
    CHECK(t.volume == Approx(union_volume).epsilon(5e-3));
    CHECK(t.volume == Approx(union_volume).epsilon(2e-4));  // the stated accuracy at resolution 400
    // principal moments in ascending order: axial is the smallest for a dumbbell
    CHECK(t.inertia_per_density[0] == Approx(i_axial).epsilon(5e-3));
    CHECK(t.inertia_per_density[1] == Approx(i_transverse).epsilon(5e-3));
    CHECK(t.inertia_per_density[2] == Approx(i_transverse).epsilon(5e-3));
    CHECK(t.input_centroid.norm() < 1e-9);
    CHECK(t.bounding_radius == Approx(r + d / 2).epsilon(1e-9));
    // the naive sum of the spheres is measurably wrong here
    CHECK(std::abs(2 * v_sphere - union_volume) / union_volume > 0.01);
  }
}

TEST_CASE("a single sphere is exact and isotropic", "[clumps]") {
  const ClumpTemplate t = make_clump_template("s", {{Vec3(1, 2, 3), 0.5}});
  CHECK(t.is_sphere());
  CHECK(t.volume == Approx(4.0 / 3.0 * pi * 0.125).epsilon(1e-14));
  CHECK(t.inertia_per_density[0] == Approx(0.4 * t.volume * 0.25).epsilon(1e-14));
  CHECK(t.inertia_per_density[2] == t.inertia_per_density[0]);
  CHECK((t.input_centroid - Vec3(1, 2, 3)).norm() < 1e-14);
}

TEST_CASE("a four-sphere clump has a symmetric positive definite inertia diagonalised by its frame",
          "[clumps]") {
  const std::vector<SubSphere> s = {{Vec3(0, 0, 0), 1.0e-3},
                                    {Vec3(1.1e-3, 0.2e-3, 0), 0.9e-3},
                                    {Vec3(0.3e-3, 1.0e-3, 0.1e-3), 0.8e-3},
                                    {Vec3(0.4e-3, 0.3e-3, 0.9e-3), 0.7e-3}};
  const ClumpTemplate t = make_clump_template("four", s);
  const UnionMoments m = integrate_sphere_union(s);
  const Mat3 inertia = central_inertia(m);
  CHECK((inertia - inertia.transpose()).norm() < 1e-12 * inertia.norm());
  Eigen::SelfAdjointEigenSolver<Mat3> eig(inertia);
  CHECK(eig.eigenvalues().minCoeff() > 0);
  const Mat3 d = t.input_rotation.transpose() * inertia * t.input_rotation;
  CHECK(std::abs(d(0, 1)) + std::abs(d(0, 2)) + std::abs(d(1, 2)) < 1e-10 * d.trace());
  for (int k = 0; k < 3; ++k) CHECK(d(k, k) == Approx(t.inertia_per_density[k]).epsilon(1e-10));
  CHECK(t.input_rotation.determinant() == Approx(1.0));
  // the union is lighter than the sum of the spheres
  double sum = 0;
  for (const SubSphere& x : s) sum += 4.0 / 3.0 * pi * std::pow(x.radius, 3);
  CHECK(t.volume < sum);
  // the body-frame spheres have their union centroid at the origin (to the grid's accuracy)
  CHECK((integrate_sphere_union(t.spheres).first / t.volume).norm() < 1e-5 * 1e-3);
}
