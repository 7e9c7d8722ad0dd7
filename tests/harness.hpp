// tests/harness.hpp -- small worlds for the verification tests.
#pragma once

#include "engine/world.hpp"

#include <cmath>
#include <numbers>

namespace granlab::test {

inline ClumpTemplate sphere_template(double r) { return make_clump_template("sphere", {{Vec3::Zero(), r}}); }

inline double sphere_mass(double r, double rho) { return rho * 4.0 / 3.0 * std::numbers::pi * r * r * r; }

// A linear-law grain material.
inline Material linear_grain(double kn, double ks, double friction, double damping_ratio) {
  Material m;
  m.name = "grain";
  m.kn = kn;
  m.ks = ks;
  m.friction = friction;
  m.damping_ratio = damping_ratio;
  return m;
}

// A rigid wall material for the given law (rigid: adds no compliance).
inline Material rigid_wall(ContactModel model, double friction) {
  Material w;
  w.name = "wall";
  w.model = model;
  w.rigid = true;
  w.friction = friction;
  return w;
}

// Impact of a sphere on a rigid plane z = 0 (the wall's normal is +z).
struct WallImpact {
  World world;
  WallImpact(const Material& ball, const Material& wall, double radius, const Vec3& velocity,
             const Vec3& angular_velocity, double dt) {
    const int mb = world.add_material(ball);
    const int mw = world.add_material(wall);
    const int t = world.add_template(sphere_template(radius));
    world.add_body(t, mb, Vec3(0, 0, radius * 1.0001), Quat::Identity(), velocity, angular_velocity);
    Wall w;
    w.axis = 2;
    w.side = 0;
    w.position = 0;
    w.material = mw;
    world.add_wall(w);
    world.settings.dt = dt;
    world.finalize();
  }
  // Runs until the sphere has left the wall (after touching); returns the peak force,
  // the contact duration and the maximum overlap.
  struct Result {
    double peak_force = 0, duration = 0, max_overlap = 0;
  };
  Result run_impact(long max_steps = 10000000) {
    Result r;
    bool touched = false;
    long touching_steps = 0;
    for (long s = 0; s < max_steps; ++s) {
      world.step();
      const bool touching = !world.wall_contacts.empty() && world.wall_contacts[0].touching;
      if (touching) {
        touched = true;
        ++touching_steps;
        r.peak_force = std::max(r.peak_force, world.wall_contacts.loads[0].force.z());
        r.max_overlap = std::max(r.max_overlap, world.wall_contacts[0].overlap);
      } else if (touched) {
        break;
      }
    }
    r.duration = touching_steps * world.settings.dt;
    return r;
  }
};

}  // namespace granlab::test
