// engine/contact_law.hpp -- the force of one sub-sphere contact, a stateless function.
//
// Conventions: the normal n points from side A to side B; the relative velocity is
// that of B with respect to A at the contact point; the returned force acts on B (A
// receives its opposite). The tangential spring is the contact's only history.
#pragma once

#include "material.hpp"

#include <Eigen/Dense>

namespace granlab {

using Vec3 = Eigen::Vector3d;

struct ContactGeometry {
  Vec3 normal;         // unit, A -> B
  double overlap;      // m, > 0 when touching
  Vec3 rel_velocity;   // m/s, velocity of B minus velocity of A at the contact point
  double eff_mass;     // kg, mA mB / (mA + mB) (a wall counts as infinite mass)
  double eff_radius;   // m, rA rB / (rA + rB) (a wall counts as infinite radius)
};

struct ContactOutput {
  Vec3 force;               // N, on B: normal plus tangential
  double fn;                // N, normal force magnitude (>= 0 with the tension cut-off)
  double elastic_energy;    // J, stored in the normal and tangential springs now
  double friction_work;     // J, dissipated by Coulomb slip during this step
  double damping_work;      // J, dissipated by the dashpots during this step
};

// One step of the contact law. `spring` is the stored tangential spring force on B
// (world frame); it is rotated into the current contact plane (projected and rescaled
// to its old length), incremented by -Kt v_t dt, capped by mu Fn (Coulomb), and
// rewritten from the capped force (cf. LAMMPS granular tangential history).
ContactOutput contact_force(const ContactParams& p, const ContactGeometry& g, double dt,
                            Vec3& spring);

}  // namespace granlab
