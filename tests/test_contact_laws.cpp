// The linear law against the closed-form head-on impact of two spheres.
#include "harness.hpp"

#include <catch2/catch.hpp>

using namespace granlab;

namespace {

struct PairImpact {
  double duration = 0, restitution = 0;
};

// Two equal spheres approaching head-on at +-v along x; returns the contact duration
// (interpolated at the overlap's zero crossings) and the restitution.
PairImpact head_on(double damping_ratio, bool tension_cutoff) {
  Material m;
  m.name = "grain";
  m.model = ContactModel::linear;
  m.kn = 1.0e5;
  m.ks = 0;
  m.friction = 0;
  m.density = 2650;
  m.damping_ratio = damping_ratio;
  m.tension_cutoff = tension_cutoff;
  const double r = 1e-3, v = 0.1;
  World w;
  const int mat = w.add_material(m);
  const int t = w.add_template(test::sphere_template(r));
  w.add_body(t, mat, Vec3(-r - 1e-6, 0, 0), Quat::Identity(), Vec3(v, 0, 0));
  w.add_body(t, mat, Vec3(r + 1e-6, 0, 0), Quat::Identity(), Vec3(-v, 0, 0));
  const double m_eff = test::sphere_mass(r, m.density) / 2;
  const double period = std::numbers::pi * std::sqrt(m_eff / m.kn);
  w.settings.dt = period / 4000;
  w.finalize();
  double t_start = -1, t_end = -1, prev_overlap = w.pairs.records.at(0).overlap;
  for (long s = 0; s < 100000 && t_end < 0; ++s) {
    w.step();
    const Contact& c = w.pairs.records.at(0);
    // the force at step s used the positions at time (s) * dt, before this step's move
    const double t_now = (w.step_count - 1) * w.settings.dt;
    if (prev_overlap <= 0 && c.overlap > 0)
      t_start = t_now - w.settings.dt * c.overlap / (c.overlap - prev_overlap);
    if (t_start >= 0 && prev_overlap > 0 && c.overlap <= 0)
      t_end = t_now - w.settings.dt * c.overlap / (c.overlap - prev_overlap);
    prev_overlap = c.overlap;
  }
  // run on until clearly apart, then read the velocities
  for (int s = 0; s < 1000; ++s) w.step();
  PairImpact out;
  out.duration = t_end - t_start;
  out.restitution = (w.velocity[1].x() - w.velocity[0].x()) / (2 * v);
  return out;
}

}  // namespace

TEST_CASE("undamped linear head-on impact lasts pi sqrt(m*/Kn)", "[contact][linear]") {
  const double r = 1e-3, m_eff = test::sphere_mass(r, 2650) / 2;
  const double expected = std::numbers::pi * std::sqrt(m_eff / 1.0e5);
  const PairImpact p = head_on(0.0, true);
  CHECK(p.duration == Approx(expected).epsilon(5e-3));
  CHECK(p.restitution == Approx(1.0).epsilon(1e-3));
}

TEST_CASE("linear dashpot restitution without a tension cut-off is exp(-pi b / sqrt(1 - b^2))",
          "[contact][linear]") {
  for (double beta : {0.05, 0.1, 0.3, 0.5}) {
    const double expected = std::exp(-std::numbers::pi * beta / std::sqrt(1 - beta * beta));
    const PairImpact p = head_on(beta, false);
    INFO("damping ratio " << beta);
    CHECK(p.restitution == Approx(expected).epsilon(1e-2));
  }
}

TEST_CASE("linear dashpot restitution with a tension cut-off matches Schwager & Poschel (2008)",
          "[contact][linear]") {
  // x(t) = (v/w) e^{-b t} sin(w t); the force Kn x + c x' vanishes when x'' = 0, at
  // tan(w t_c) = 2 b w / (b^2 - w^2); e = e^{-b t_c} |cos(w t_c) - (b/w) sin(w t_c)|
  for (double zeta : {0.1, 0.3, 0.5, 0.8}) {
    const double w0 = 1, b = zeta * w0, w = std::sqrt(w0 * w0 - b * b);
    double wt = std::atan2(2 * b * w, b * b - w * w);  // in (0, pi)
    const double tc = wt / w;
    const double expected = std::exp(-b * tc) * std::abs(std::cos(wt) - b / w * std::sin(wt));
    const PairImpact p = head_on(zeta, true);
    INFO("damping ratio " << zeta);
    CHECK(p.restitution == Approx(expected).epsilon(1e-2));
    // the cut-off restitution is higher than the plain dashpot's
    CHECK(p.restitution > std::exp(-std::numbers::pi * zeta / std::sqrt(1 - zeta * zeta)));
  }
}

TEST_CASE("the Hertz dashpot coefficient reproduces the requested restitution", "[contact][hertz]") {
  CHECK(hertz_beta_for_restitution(1.0, true) == 0.0);
  for (double e : {0.98, 0.9, 0.5, 0.2}) {
    const double beta = hertz_beta_for_restitution(e, true);
    CHECK(hertz_restitution(beta, true) == Approx(e).epsilon(1e-6));
  }
}

TEST_CASE("materials of different laws refuse to meet", "[contact]") {
  Material a, b;
  a.model = ContactModel::linear;
  b.model = ContactModel::hertz_mindlin;
  CHECK_THROWS_AS(pair_params(a, b), std::invalid_argument);
}
