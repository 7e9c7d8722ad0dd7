// Torque-free rotation of an asymmetric clump (the rigid-body splitting integrator).
#include "harness.hpp"

#include <catch2/catch.hpp>

using namespace granlab;

namespace {

ClumpTemplate asymmetric_clump() {
  return make_clump_template("asym", {{Vec3(0, 0, 0), 1.0e-3},
                                      {Vec3(1.4e-3, 0, 0), 0.8e-3},
                                      {Vec3(0, 0.9e-3, 0), 0.6e-3}});
}

struct Tumbler {
  World w;
  explicit Tumbler(const Vec3& omega_body) {
    Material m;
    m.name = "grain";
    const int mat = w.add_material(m);
    const int t = w.add_template(asymmetric_clump());
    const Quat q(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()));
    w.add_body(t, mat, Vec3::Zero(), q, Vec3::Zero(), q * omega_body);
    // 1e-3 rad per step at |omega| = 10 rad/s
    w.settings.dt = 1e-4;
    w.finalize();
  }
  Vec3 omega_body() const { return w.orientation[0].conjugate() * w.ang_velocity[0]; }
  Vec3 momentum() const {
    const Eigen::Matrix3d r = w.orientation[0].toRotationMatrix();
    return r * w.inertia[0].cwiseProduct(r.transpose() * w.ang_velocity[0]);
  }
  double energy() const {
    const Vec3 wb = omega_body();
    return 0.5 * wb.dot(w.inertia[0].cwiseProduct(wb));
  }
};

}  // namespace

TEST_CASE("torque-free tumbling keeps angular momentum and energy for 1e5 steps", "[rotation]") {
  Tumbler tb(Vec3(3, 7, 5));
  const Vec3 l0 = tb.momentum();
  const double e0 = tb.energy();
  double worst_l = 0, worst_e = 0;
  for (int s = 0; s < 100000; ++s) {
    tb.w.step();
    if (s % 100 == 0) {
      worst_l = std::max(worst_l, (tb.momentum() - l0).norm() / l0.norm());
      worst_e = std::max(worst_e, std::abs(tb.energy() - e0) / e0);
    }
  }
  CHECK(worst_l < 1e-4);
  CHECK(worst_e < 1e-4);
  // the principal moments are distinct: a real test of the asymmetric top
  const Vec3 i = tb.w.inertia[0];
  CHECK(i[1] / i[0] > 1.05);
  CHECK(i[2] / i[1] > 1.05);
}

TEST_CASE("rotation about the intermediate axis flips, about the others it is stable (Dzhanibekov)",
          "[rotation]") {
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 w = Vec3::Constant(1e-3 * 10);
    w[axis] = 10;
    Tumbler tb(w);
    double min_along = 1e9;
    for (int s = 0; s < 100000; ++s) {
      tb.w.step();
      min_along = std::min(min_along, tb.omega_body()[axis] / 10);
    }
    INFO("principal axis " << axis);
    if (axis == 1) CHECK(min_along < -0.9);  // turned over
    else CHECK(min_along > 0.9);             // kept its spin axis
  }
}
