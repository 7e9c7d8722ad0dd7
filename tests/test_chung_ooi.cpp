// Chung & Ooi (2011) benchmark tests 1-6 with the Hertz-Mindlin law.
// Inputs: tests/data/chung_ooi_2011_test_inputs.csv (copied from ../shared/data);
// references: Hertz values (tests 1-2) and the gross-sliding rigid-body formulas (4-6).
#include "csv_table.hpp"
#include "harness.hpp"

#include <catch2/catch.hpp>

using namespace granlab;
using test::CsvTable;

namespace {

struct Inputs {
  double young, poisson, density, radius;
};

Inputs inputs_for(int test_no, const std::string& material) {
  const CsvTable t = CsvTable::read(test::data_file("chung_ooi_2011_test_inputs.csv"));
  for (size_t r = 0; r < t.rows.size(); ++r)
    if (t.number(r, "test") == test_no && t.text(r, "material") == material)
      return {t.number(r, "E_Pa"), t.number(r, "nu"), t.number(r, "rho_kg_m3"), t.number(r, "R_m")};
  throw std::runtime_error("no Chung & Ooi input for " + material);
}

Material hertz(const Inputs& in, double friction, double restitution) {
  Material m;
  m.name = "ball";
  m.model = ContactModel::hertz_mindlin;
  m.young = in.young;
  m.poisson = in.poisson;
  m.density = in.density;
  m.friction = friction;
  m.restitution = restitution;
  return m;
}

// Hertz contact duration estimate, for choosing dt: t_c = 2.94 (m*^2 / (E*^2 R* v))^(1/5)
double hertz_duration(double m_eff, double e_star, double r_eff, double v) {
  return 2.943920 * std::pow(m_eff * m_eff / (e_star * e_star * r_eff * v), 0.2) *
         std::pow(15.0 / 16.0, 0.4);
}

struct Rebound {
  Vec3 v, w;
};

// A sphere hits the rigid plane z = 0 with normal speed vn, tangential (x) speed vt and
// spin wy about y; returns its velocities once it has left the wall.
Rebound oblique_impact(const Material& ball, double radius, double vn, double vt, double wy) {
  const double m = test::sphere_mass(radius, ball.density);
  const double e_star = ball.young / (1 - ball.poisson * ball.poisson);
  const double dt = hertz_duration(m, e_star, radius, vn) / 2000;
  test::WallImpact s(ball, test::rigid_wall(ContactModel::hertz_mindlin, ball.friction), radius,
                     Vec3(vt, 0, -vn), Vec3(0, wy, 0), dt);
  s.run_impact();
  return {s.world.velocity[0], s.world.ang_velocity[0]};
}

}  // namespace

TEST_CASE("Chung & Ooi tests 1-2: elastic normal impacts match Hertz within 1 %", "[chung_ooi][hertz]") {
  const CsvTable ref = CsvTable::read(test::data_file("chung_ooi_2011_hertz_reference_values.csv"));
  for (size_t r = 0; r < ref.rows.size(); ++r) {
    const int no = static_cast<int>(ref.number(r, "test"));
    if (no > 2) continue;
    const std::string mat = ref.text(r, "material");
    const Inputs in = inputs_for(no, mat);
    const Material ball = hertz(in, 0.0, 1.0);
    const double t_ref = ref.number(r, "t_contact_s");
    const double dt = t_ref / 4000;
    double peak = 0, duration = 0, overlap = 0;
    if (no == 1) {
      World w;
      const int mat_id = w.add_material(ball);
      const int t = w.add_template(test::sphere_template(in.radius));
      w.add_body(t, mat_id, Vec3(-in.radius * 1.00001, 0, 0), Quat::Identity(), Vec3(10, 0, 0));
      w.add_body(t, mat_id, Vec3(in.radius * 1.00001, 0, 0), Quat::Identity(), Vec3(-10, 0, 0));
      w.settings.dt = dt;
      w.finalize();
      bool touched = false;
      long steps = 0;
      for (long s = 0; s < 1000000; ++s) {
        w.step();
        const Contact& c = w.pairs.records.at(0);
        if (c.touching) {
          touched = true;
          ++steps;
          peak = std::max(peak, w.pairs.loads.at(0).force.norm());
          overlap = std::max(overlap, c.overlap);
        } else if (touched) {
          break;
        }
      }
      duration = steps * dt;
    } else {
      test::WallImpact s(ball, test::rigid_wall(ContactModel::hertz_mindlin, 0.0), in.radius,
                         Vec3(0, 0, -0.2), Vec3::Zero(), dt);
      const auto res = s.run_impact();
      peak = res.peak_force;
      duration = res.duration;
      overlap = res.max_overlap;
    }
    INFO("test " << no << " " << mat);
    CHECK(peak == Approx(ref.number(r, "F_max_N")).epsilon(0.01));
    CHECK(duration == Approx(t_ref).epsilon(0.01));
    CHECK(overlap == Approx(ref.number(r, "delta_max_m")).epsilon(0.01));
  }
}

TEST_CASE("Chung & Ooi test 3: the normal restitution out equals the restitution in", "[chung_ooi][hertz]") {
  for (const char* mat : {"aluminium oxide", "cast iron"}) {
    const Inputs in = inputs_for(3, mat);
    for (double e : {0.2, 0.4, 0.6, 0.8, 1.0}) {
      const Rebound r = oblique_impact(hertz(in, 0.0, e), in.radius, 3.9, 0, 0);
      INFO(mat << " e = " << e);
      CHECK(r.v.z() / 3.9 == Approx(e).epsilon(0.01));
    }
  }
}

TEST_CASE("Chung & Ooi test 4: oblique impacts follow the gross-sliding limit", "[chung_ooi][hertz]") {
  const CsvTable ref = CsvTable::read(test::data_file("chung_ooi_2011_rigid_body_sliding_limit_computed.csv"));
  const CsvTable kratos = CsvTable::read(test::data_file("chung_ooi_2011_test4_test6_digitised_kratos.csv"));
  for (const auto& [mat, series] : {std::pair{"aluminium oxide", "al_oxide"}, std::pair{"aluminium alloy", "al_alloy"}}) {
    const Inputs in = inputs_for(4, mat);
    const Material ball = hertz(in, 0.092, 0.98);
    for (size_t r = 0; r < ref.rows.size(); ++r) {
      if (ref.number(r, "test") != 4 || ref.text(r, "material_or_case") != series) continue;
      const double theta = ref.number(r, "theta_i_deg") * std::numbers::pi / 180;
      const double vt = 3.9 * std::sin(theta), vn = 3.9 * std::cos(theta);
      const Rebound b = oblique_impact(ball, in.radius, vn, vt, 0);
      INFO(mat << " at " << ref.number(r, "theta_i_deg") << " deg");
      CHECK(b.v.x() / vt == Approx(ref.number(r, "tangential_COR")).epsilon(0.03));
      CHECK(std::abs(b.w.y()) == Approx(ref.number(r, "omega_final_abs_rad_s")).epsilon(0.03));
    }
    // the no-slip regime, qualitatively as in the digitised reference curve: the
    // tangential restitution falls from near 1 at grazing-free 5 deg to a minimum
    // between 10 and 30 deg and rises again; within 0.1 of the curve there
    double min_et = 1e9, min_angle = 0;
    for (size_t r = 0; r < kratos.rows.size(); ++r) {
      if (kratos.number(r, "test") != 4 || kratos.text(r, "quantity") != "tangential_COR" ||
          kratos.text(r, "series") != series)
        continue;
      const double deg = kratos.number(r, "x");
      if (deg > 31) continue;
      const double theta = deg * std::numbers::pi / 180;
      const Rebound b = oblique_impact(ball, in.radius, 3.9 * std::cos(theta), 3.9 * std::sin(theta), 0);
      const double et = b.v.x() / (3.9 * std::sin(theta));
      INFO(mat << " no-slip regime at " << deg << " deg: e_t = " << et);
      if (deg > 7) CHECK(std::abs(et - kratos.number(r, "y")) < 0.1);
      if (et < min_et) min_et = et, min_angle = deg;
    }
    CHECK(min_angle > 9);
    CHECK(min_angle < 31);
  }
}

TEST_CASE("Chung & Ooi test 5: constant normal, varying tangential velocity", "[chung_ooi][hertz]") {
  const Inputs in = inputs_for(5, "steel");
  const double mu = 0.3, vn = 5.0;
  const Material ball = hertz(in, mu, 1.0);
  for (double x : {8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0}) {  // every sliding row (threshold x = 7)
    const Rebound b = oblique_impact(ball, in.radius, vn, x * mu * vn, 0);
    const double contact_vt = b.v.x() - in.radius * b.w.y();
    INFO("V_t/(mu V_n) = " << x);
    CHECK(contact_vt / (mu * b.v.z()) == Approx(x - 7.0).epsilon(0.03));
    CHECK(in.radius * std::abs(b.w.y()) / (mu * vn) == Approx(5.0).epsilon(0.03));
  }
}

TEST_CASE("Chung & Ooi test 6: constant normal velocity, varying initial spin", "[chung_ooi][hertz]") {
  for (const char* mat : {"aluminium alloy", "nylon"}) {
    const Inputs in = inputs_for(6, mat);
    const double vn = 0.2;
    const Material ball = hertz(in, 0.4, 0.5);
    // every sliding row of the reference table, down to 1.2 times the threshold x = 2.1
    for (double x : {2.5, 3.0, 4.0, 5.0, 6.0, 6.1057}) {
      // spin only: the contact point slides at x V_n while the centroid has no tangential speed
      const Rebound b = oblique_impact(ball, in.radius, vn, 0, -x * vn / in.radius);
      const double contact_vt = b.v.x() - in.radius * b.w.y();
      INFO(mat << " V_t/V_n = " << x);
      CHECK(contact_vt / b.v.z() == Approx((x - 2.1) / 0.5).epsilon(0.03));
    }
  }
}

TEST_CASE("without the tangential dashpot a damped impact near the sliding threshold keeps too much slip",
          "[chung_ooi][hertz]") {
  const Inputs in = inputs_for(6, "aluminium alloy");
  Material ball = hertz(in, 0.4, 0.5);
  ball.tangential_damping = false;
  const double vn = 0.2, x = 2.5;
  const Rebound b = oblique_impact(ball, in.radius, vn, 0, -x * vn / in.radius);
  const double tan_recoil = (b.v.x() - in.radius * b.w.y()) / b.v.z();
  // the normal dashpot carries force from first touch while the Mindlin spring starts at
  // zero: about 2 % of the friction impulse is missing, +10 % on the recoil tangent here
  CHECK(tan_recoil > 1.05 * (x - 2.1) / 0.5);
}

