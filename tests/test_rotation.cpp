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

TEST_CASE("a free sphere's orientation turns at omega exactly, slow or fast, and stays unit", "[rotation]") {
  // A sphere spinning freely about a fixed axis: after N steps its orientation is the
  // rotation by |omega| N dt about that axis (the one-step rotation is exact for a sphere).
  // 1e-4 and 5e-2 rad per step: the half angle below and above the series' 1e-2 bound.
  for (const double per_step : {1e-4, 5e-2}) {
    World w;
    Material m;
    const int mat = w.add_material(m);
    const int ball = w.add_template(make_clump_template("ball", {{Vec3::Zero(), 1e-3}}));
    const Vec3 axis = Vec3(1, -2, 2).normalized();
    const double omega = 10;
    const Quat q0(Eigen::AngleAxisd(0.7, Vec3(0, 1, 1).normalized()));
    w.add_body(ball, mat, Vec3::Zero(), q0, Vec3::Zero(), omega * axis);
    w.settings.dt = per_step / omega;
    w.finalize();
    const int steps = 20000;
    double worst_norm = 0;
    for (int s = 0; s < steps; ++s) {
      w.step();
      worst_norm = std::max(worst_norm, std::abs(w.orientation[0].norm() - 1));
    }
    const Quat expected = Quat(Eigen::AngleAxisd(omega * steps * w.settings.dt, axis)) * q0;
    INFO(per_step << " rad per step: angle to the exact orientation "
                  << w.orientation[0].angularDistance(expected) << " rad, |q| - 1 at most " << worst_norm);
    // the angle is a sum of 2e4 one-step rotations: its rounding grows as sqrt(N) eps
    CHECK(w.orientation[0].angularDistance(expected) < 1e-11);
    CHECK(worst_norm < 1e-14);
  }
}

TEST_CASE("a body turned non-finite stops the step naming it, and a huge finite state does not", "[rotation]") {
  // The motion phase tests finiteness by one sum per block (0 times the states' sum); a
  // NaN or an infinity anywhere must stop the run naming the body, and a state whose
  // sum overflows while every component is finite must not.
  auto world = [](int bodies) {
    auto w = std::make_unique<World>();
    Material m;
    const int mat = w->add_material(m);
    const int ball = w->add_template(make_clump_template("ball", {{Vec3::Zero(), 1e-3}}));
    for (int i = 0; i < bodies; ++i) w->add_body(ball, mat, Vec3(0.01 * i, 0, 0), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
    w->settings.dt = 1e-6;
    w->finalize();
    return w;
  };
  for (const double bad : {NAN, INFINITY, -INFINITY}) {
    auto w = world(70);  // two reduction blocks: the bad body in the second
    w->step();
    w->velocity[66].y() = bad;
    try {
      w->step();
      FAIL("no stop for a velocity of " << bad);
    } catch (const InstabilityError& e) {
      CHECK(std::string(e.what()).find("body 66 has a non-finite state") != std::string::npos);
    }
  }
  auto w = world(3);
  w->step();
  w->velocity[1] = Vec3(1.5e308, 1.5e308, 0);  // finite, but its sum overflows
  w->settings.dt = 1e-300;                       // so that the position stays finite
  CHECK_NOTHROW(w->step());
  CHECK(w->velocity[1].allFinite());
}
