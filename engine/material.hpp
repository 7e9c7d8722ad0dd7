// engine/material.hpp -- materials, their pairing rules and the contact laws' parameters.
//
// Two contact laws are carried (seed 004 section 2.2; Chung & Ooi 2011):
//   linear         Fn = Kn * overlap + Cn * overlap_rate          (seed 004 eq. 4)
//                  dFt = -Ks * v_t * dt, |Ft| <= mu * Fn          (seed 004 eq. 5)
//                  Cn = 2 * damping_ratio * sqrt(m_eff * Kn)      (dashpot, fraction of critical)
//   hertz_mindlin  Fn = 4/3 E* sqrt(R* overlap) overlap + beta_n sqrt(m_eff Sn) overlap_rate
//                  Sn = 2 E* sqrt(R* overlap),  Kt = 8 G* sqrt(R* overlap)  (Mindlin, no-slip)
//                  dFt = -Kt * v_t * dt, Ft = spring - beta_n sqrt(m_eff Kt) v_t,
//                  |Ft| <= mu * Fn (the tangential dashpot, Tsuji et al. 1992, on by default:
//                  without it the normal dashpot carries force at first touch before the
//                  Mindlin spring can mobilise friction, and a heavily damped impact near
//                  the sliding threshold recovers 4-10 % too much tangential velocity,
//                  Chung & Ooi test 6)
//                  beta_n is solved once so that a free binary impact rebounds with the
//                  material's coefficient of restitution e exactly (the dimensionless
//                  Hertz-dashpot equation has a velocity-independent restitution).
// The normal force never pulls (tension cut-off: Fn = max(0, Fn)) unless the law's
// `tension_cutoff` is switched off (it exists for the closed-form damping checks).
//
// Rolling resistance (optional, either law; off when rolling_friction = 0): a contact
// couple from an elastic-plastic rolling spring (Iwashita & Oda 1998; Ai et al. 2011,
// Powder Technol. 206, model C without its dashpot; PFC's rolling-resistance linear
// model):
//   dM = -Kr * omega_r * dt,  |M| <= mu_r * R* * Fn,  Kr = beta_r * Kt * R*^2
// omega_r is the rolling part of the relative angular velocity (omega_B - omega_A less
// its component along the normal: twisting is free), R* the effective radius of the
// two sub-spheres (a wall: the sub-sphere's radius), Kt the tangential stiffness (Ks,
// or Mindlin's 8 G* a), mu_r the rolling friction coefficient and beta_r the rolling
// stiffness factor. M acts on B, -M on A: a pure couple. For a clump it acts between
// the sub-spheres of two clumps; the clumps' shape already resists rolling, and mu_r
// adds what the sub-spheres' smooth outline lacks (the angularity of real grains).
// Its plastic work is slip dissipation (Energy::friction), its spring energy elastic.
#pragma once

#include <string>
#include <vector>

namespace granlab {

enum class ContactModel { linear, hertz_mindlin };

struct Material {
  std::string name;
  double density = 2650;        // kg/m^3 (seed 004 table 2: unit weight 2.65e4 N/m^3)
  ContactModel model = ContactModel::linear;
  double kn = 2.0e10;           // N/m, linear normal stiffness of a contact of this material
  double ks = 1.3e10;           // N/m, linear tangential stiffness
  double young = 7.0e10;        // Pa, Hertz-Mindlin
  double poisson = 0.3;         // -, Hertz-Mindlin
  double friction = 0.5;        // -, Coulomb coefficient mu
  double damping_ratio = 0.1;   // -, linear: normal dashpot as a fraction of critical
  double tangential_damping_ratio = 0;  // -, linear: tangential dashpot, fraction of critical
  double restitution = 1.0;     // -, Hertz-Mindlin: normal coefficient of restitution
  bool rigid = false;           // walls: infinitely stiff, they add no compliance
  bool tension_cutoff = true;   // normal force clipped at zero
  bool tangential_damping = true;  // Hertz-Mindlin: tangential dashpot with the normal's beta
  double rolling_friction = 0;       // -, mu_r of the rolling resistance (0: none)
  double rolling_stiffness = 1;      // -, beta_r: Kr = beta_r Kt R*^2
  bool operator==(const Material&) const = default;
};

// Parameters of a contact between two materials, after the mixing rules:
//   stiffness (linear): the harmonic mean K = 2 K1 K2 / (K1 + K2) (two half-contacts of
//     stiffness 2 K1 and 2 K2 in series), so two grains of one material meet with that
//     material's K; a rigid side is left out and the other side's K is used as it is;
//   Hertz: 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2, 1/G* = 2(2-nu1)(1+nu1)/E1 + ... (a rigid
//     side adds nothing);
//   friction: the smaller of the two mu (walls carry their own, seed 004 table 2);
//     rolling friction likewise; the rolling stiffness factor: the mean over the sides
//     that have rolling friction;
//   damping ratio, restitution: the mean over the non-rigid sides.
struct ContactParams {
  ContactModel model = ContactModel::linear;
  double kn = 0, ks = 0;        // N/m (linear)
  double e_star = 0, g_star = 0;  // Pa (Hertz-Mindlin)
  double friction = 0;
  double damping_ratio = 0;     // linear normal dashpot
  double tangential_damping_ratio = 0;
  double beta_n = 0;            // Hertz dashpot coefficient solved from restitution
  double restitution = 1;
  bool tension_cutoff = true;
  bool hertz_tangential_damping = true;
  double rolling_friction = 0;  // mu_r (0: no rolling resistance)
  double rolling_stiffness = 1; // beta_r
};

// Throws std::invalid_argument when the two materials use different contact laws.
ContactParams pair_params(const Material& a, const Material& b);

// The Hertz dashpot coefficient beta (F_d = beta sqrt(m Sn) rate) whose binary impact
// restitution is e, found by bisection on the dimensionless equation of motion
// x'' = -x^{3/2} - beta sqrt(3/2) x^{1/4} x' (integrated with RK4 to 1e-9). e = 1 gives 0.
double hertz_beta_for_restitution(double e, bool tension_cutoff);
// The forward map: restitution of a binary Hertz impact with dashpot coefficient beta.
double hertz_restitution(double beta, bool tension_cutoff);

}  // namespace granlab
