// engine/contact_law.hpp -- the force of one sub-sphere contact, a stateless function.
//
// Conventions: the normal n points from side A to side B; the relative velocity is
// that of B with respect to A at the contact point; the returned force acts on B (A
// receives its opposite). The tangential spring is the contact's only history.
#pragma once

#include "material.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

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
  double friction_work;     // J, dissipated by Coulomb slip during this step
  double damping_work;      // J, dissipated by the dashpots during this step
};

// Hertz-Mindlin at overlap delta (material.hpp): the contact radius a = sqrt(R* delta),
// the normal tangent stiffness Sn = 2 E* a and the tangential stiffness Kt = 8 G* a.
struct HertzStiffness {
  double a, sn, kt;
};
inline HertzStiffness hertz_stiffness(const ContactParams& p, double eff_radius, double overlap) {
  const double a = std::sqrt(eff_radius * overlap);
  return {a, 2 * p.e_star * a, 8 * p.g_star * a};
}

// Turns a vector stored in a contact's old tangent plane into the plane normal to n,
// keeping its length (the history of a contact whose normal has turned).
inline void rotate_into_plane(Vec3& v, const Vec3& n) {
  const double old_len = v.norm();
  v -= v.dot(n) * n;
  const double new_len = v.norm();
  if (new_len > 0) v *= old_len / new_len;
}

// The energy stored in a touching contact's normal and tangential springs (J) at
// `overlap` with tangential spring force `spring`.
double contact_elastic_energy(const ContactParams& p, double eff_radius, double overlap, const Vec3& spring);

// One step of the contact law for L contacts side by side (lanes), each lane with the
// same operations in the same order as every other, so that a lane's result does not
// depend on L: the lanes exist so that the chains of square roots and divisions of
// independent contacts overlap in the processor instead of running one after the other.
// `spring[l]` is the stored tangential spring force on B (world frame); it is rotated
// into the current contact plane (projected and rescaled to its old length),
// incremented by -Kt v_t dt, capped by mu Fn (Coulomb), and rewritten from the capped
// force (cf. LAMMPS granular tangential history).
// Inline: it runs on every touching contact of every step, inside the force loops.
template <int L>
[[gnu::always_inline]] inline void contact_force_lanes(const ContactParams* const (&params)[L], const ContactGeometry* const (&geom)[L],
                                                       double dt, Vec3* const (&springs)[L], ContactOutput (&out)[L]) {
  double rate[L], fn_el[L], kt[L], ct[L];
  Vec3 vt[L];
  for (int l = 0; l < L; ++l) {
    const ContactParams& p = *params[l];
    const ContactGeometry& g = *geom[l];
    const Vec3& n = g.normal;
    const double vn = g.rel_velocity.dot(n);  // < 0 while approaching
    rate[l] = -vn;                            // overlap rate, m/s
    vt[l] = g.rel_velocity - vn * n;
    double fn_damp;
    if (p.model == ContactModel::linear) {
      fn_el[l] = p.kn * g.overlap;
      fn_damp = 2 * p.damping_ratio * std::sqrt(g.eff_mass * p.kn) * rate[l];
      kt[l] = p.ks;
      ct[l] = 2 * p.tangential_damping_ratio * std::sqrt(g.eff_mass * p.ks);
    } else {
      const HertzStiffness h = hertz_stiffness(p, g.eff_radius, g.overlap);
      fn_el[l] = 4.0 / 3.0 * p.e_star * h.a * g.overlap;
      fn_damp = p.beta_n * std::sqrt(g.eff_mass * h.sn) * rate[l];
      kt[l] = h.kt;
      ct[l] = p.hertz_tangential_damping ? p.beta_n * std::sqrt(g.eff_mass * kt[l]) : 0.0;
    }
    double fn = fn_el[l] + fn_damp;
    if (p.tension_cutoff) fn = std::max(fn, 0.0);
    out[l].fn = fn;
    out[l].damping_work = (fn - fn_el[l]) * rate[l] * dt;
  }
  for (int l = 0; l < L; ++l) rotate_into_plane(*springs[l], geom[l]->normal);
  for (int l = 0; l < L; ++l) {
    Vec3& spring = *springs[l];
    spring -= kt[l] * dt * vt[l];
    Vec3 ft = spring - ct[l] * vt[l];
    const double cap = params[l]->friction * out[l].fn;
    const double ft_len = ft.norm();
    out[l].friction_work = 0;
    if (ft_len > cap) {
      const Vec3 capped = ft_len > 0 ? Vec3(ft * (cap / ft_len)) : Vec3::Zero();
      // plastic slip this step = (|trial| - cap) / Kt, done against the capped force
      if (kt[l] > 0) out[l].friction_work = cap * (ft_len - cap) / kt[l];
      ft = capped;
      spring = ft + ct[l] * vt[l];  // rewrite the spring from the capped force
    } else {
      out[l].damping_work += ct[l] * vt[l].squaredNorm() * dt;
    }
    out[l].force = out[l].fn * geom[l]->normal + ft;
  }
}

// One step of the contact law for one contact (contact_force_lanes with one lane).
[[gnu::always_inline]] inline ContactOutput contact_force(const ContactParams& p, const ContactGeometry& g, double dt, Vec3& spring) {
  const ContactParams* const params[1] = {&p};
  const ContactGeometry* const geom[1] = {&g};
  Vec3* const springs[1] = {&spring};
  ContactOutput out[1];
  contact_force_lanes<1>(params, geom, dt, springs, out);
  return out[0];
}

// Rolling resistance (material.hpp): the rolling stiffness Kr (N m/rad) of a touching
// contact; 0 when the pair has no rolling friction.
double rolling_stiffness(const ContactParams& p, double eff_radius, double overlap);

struct RollingOutput {
  Vec3 moment;            // N m, the couple on B (A receives its opposite)
  double plastic_work;    // J, dissipated by rolling slip during this step
};

// One step of the rolling spring. `moment` is the stored couple on B (world frame, the
// contact's rolling history): turned into the current contact plane keeping its length,
// incremented by -Kr omega_r dt with omega_r the rolling part of rel_omega
// (omega_B - omega_A), capped at mu_r R* fn. A pair without rolling friction (or one a
// stage has set to 0) gets no couple, and its stored one is cleared.
RollingOutput rolling_moment(const ContactParams& p, const ContactGeometry& g, double fn,
                             const Vec3& rel_omega, double dt, Vec3& moment);

}  // namespace granlab
