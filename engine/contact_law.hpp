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
inline double rolling_stiffness(const ContactParams& p, double eff_radius, double overlap) {
  if (!(p.rolling_friction > 0)) return 0;
  const double kt = p.model == ContactModel::linear ? p.ks : hertz_stiffness(p, eff_radius, std::max(overlap, 0.0)).kt;
  return p.rolling_stiffness * kt * eff_radius * eff_radius;
}

struct RollingOutput {
  Vec3 moment;            // N m, the couple on B (A receives its opposite)
  double plastic_work;    // J, dissipated by rolling slip during this step
};

// One step of the rolling spring for L contacts side by side, lane by lane as
// contact_force_lanes (each lane the same operations in the same order, so that its
// result does not depend on L; the lanes overlap the square roots and divisions of
// independent contacts). `moment[l]` is the stored couple on B (world frame, the
// contact's rolling history): turned into the current contact plane keeping its length,
// incremented by -Kr omega_r dt with omega_r the rolling part of rel_omega[l]
// (omega_B - omega_A), capped at mu_r R* fn. A pair without rolling friction (or one a
// stage has set to 0) gets no couple, and its stored one is cleared. `plastic[l]`: the
// work of the rolling slip this step (J).
template <int L>
[[gnu::always_inline]] inline void rolling_moment_lanes(const ContactParams* const (&params)[L],
                                                        const ContactGeometry* const (&geom)[L], const double (&fn)[L],
                                                        const Vec3 (&rel_omega)[L], double dt, Vec3* const (&moment)[L],
                                                        double (&plastic)[L]) {
  double kr[L];
  bool rolls[L];
  for (int l = 0; l < L; ++l) {
    plastic[l] = 0;
    rolls[l] = params[l]->rolling_friction > 0;
    if (!rolls[l]) *moment[l] = Vec3::Zero();  // turns freely, keeps no couple
    kr[l] = rolling_stiffness(*params[l], geom[l]->eff_radius, geom[l]->overlap);
  }
  for (int l = 0; l < L; ++l)
    if (rolls[l]) rotate_into_plane(*moment[l], geom[l]->normal);
  for (int l = 0; l < L; ++l) {
    if (!rolls[l]) continue;
    Vec3& m = *moment[l];
    const Vec3& n = geom[l]->normal;
    const Vec3 rolling = rel_omega[l] - rel_omega[l].dot(n) * n;  // twisting is free
    m -= kr[l] * dt * rolling;
    const double cap = params[l]->rolling_friction * geom[l]->eff_radius * std::max(fn[l], 0.0);
    const double len = m.norm();
    if (len > cap) {
      if (kr[l] > 0) plastic[l] = cap * (len - cap) / kr[l];
      m *= len > 0 ? cap / len : 0.0;
    }
  }
}

// One step of the rolling spring for one contact (rolling_moment_lanes with one lane).
inline RollingOutput rolling_moment(const ContactParams& p, const ContactGeometry& g, double fn, const Vec3& rel_omega,
                                    double dt, Vec3& moment) {
  const ContactParams* const params[1] = {&p};
  const ContactGeometry* const geom[1] = {&g};
  const double fns[1] = {fn};
  const Vec3 omegas[1] = {rel_omega};
  Vec3* const moments[1] = {&moment};
  double plastic[1];
  rolling_moment_lanes<1>(params, geom, fns, omegas, dt, moments, plastic);
  return {moment, plastic[0]};
}

}  // namespace granlab
