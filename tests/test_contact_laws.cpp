// The linear law against the closed-form head-on impact of two spheres.
#include "harness.hpp"

#include <catch2/catch.hpp>

#include <cstring>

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

TEST_CASE("the contact law in two lanes gives each contact the bits it gets alone", "[contact]") {
  // The force phase runs touching pairs through contact_force_lanes<2>; a lane's result
  // must not depend on its neighbour (the engine's bit-identity across thread counts
  // and against the one-lane law rests on it). Sticking and sliding linear contacts, a
  // Hertz-Mindlin one, with turned springs, against contact_force one at a time.
  Material lin = test::linear_grain(1e5, 8e4, 0.3, 0.2);
  lin.tangential_damping_ratio = 0.05;
  Material hz;
  hz.model = ContactModel::hertz_mindlin;
  hz.restitution = 0.7;
  hz.friction = 0.4;
  const ContactParams pl = pair_params(lin, lin), ph = pair_params(hz, hz);
  auto geometry = [](double theta, double overlap, const Vec3& v) {
    ContactGeometry g;
    g.normal = Vec3(std::cos(theta), std::sin(theta) * 0.6, std::sin(theta) * 0.8);
    g.overlap = overlap;
    g.rel_velocity = v;
    g.eff_mass = 3.7e-6;
    g.eff_radius = 4.1e-4;
    return g;
  };
  const ContactGeometry g[4] = {geometry(0.3, 2e-6, Vec3(1e-4, -2e-5, 3e-5)),   // sticks
                                geometry(1.1, 5e-6, Vec3(-3e-2, 4e-2, 1e-2)),    // slides
                                geometry(2.0, 1e-7, Vec3(2e-3, 1e-3, -4e-3)),    // Hertz
                                geometry(-0.7, 3e-6, Vec3(-1e-3, 5e-2, 2e-3))};  // slides
  const ContactParams* law[4] = {&pl, &pl, &ph, &pl};
  const Vec3 spring0[4] = {Vec3(0.01, -0.02, 0.005), Vec3(0.1, 0.05, -0.2), Vec3(-1e-3, 2e-3, 1e-3), Vec3(0, 0, 0)};
  const double dt = 1e-7;
  int sliding = 0;
  for (int first = 0; first < 4; ++first) {
    const int second = (first + 1) % 4;
    Vec3 s_alone[2] = {spring0[first], spring0[second]}, s_lanes[2] = {spring0[first], spring0[second]};
    const ContactOutput alone[2] = {contact_force(*law[first], g[first], dt, s_alone[0]),
                                    contact_force(*law[second], g[second], dt, s_alone[1])};
    const ContactParams* const params[2] = {law[first], law[second]};
    const ContactGeometry* const geom[2] = {&g[first], &g[second]};
    Vec3* const springs[2] = {&s_lanes[0], &s_lanes[1]};
    ContactOutput lanes[2];
    contact_force_lanes<2>(params, geom, dt, springs, lanes);
    for (int l = 0; l < 2; ++l) {
      INFO("contacts " << first << " and " << second << ", lane " << l);
      CHECK(std::memcmp(&lanes[l].force, &alone[l].force, sizeof(Vec3)) == 0);
      CHECK(std::memcmp(&s_lanes[l], &s_alone[l], sizeof(Vec3)) == 0);
      CHECK(std::memcmp(&lanes[l].fn, &alone[l].fn, sizeof(double)) == 0);
      CHECK(std::memcmp(&lanes[l].friction_work, &alone[l].friction_work, sizeof(double)) == 0);
      CHECK(std::memcmp(&lanes[l].damping_work, &alone[l].damping_work, sizeof(double)) == 0);
      CHECK(alone[l].fn > 0);
      sliding += alone[l].friction_work > 0;
    }
  }
  CHECK(sliding >= 2);      // slip was exercised, not only sticking
  CHECK(sliding <= 6);      // and sticking too
}
