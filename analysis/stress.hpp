// analysis/stress.hpp -- stress from the contacts (Love-Weber), for the specimen and for
// each particle, with the antisymmetric part (seed 001 eq. 3.12-3.16).
//
// Particle stress (compression positive):
//   sigma^p_ij = -(1/V^p) sum_c f^c_i (x^c - x^p)_j
// over the particle's contacts c (with particles and walls), f^c the force on p at
// contact point x^c, x^p its centroid, V^p its solid volume. Its antisymmetric part is
// the moment of the contact forces about the centroid (eq. 3.13-3.16):
//   sigma^a_ij = (sigma_ij - sigma_ji) / 2,    M_k = sum_c ((x^c - x^p) x f^c)_k,
//   sigma^a_ij = -eps_ijk M_k / (2 V^p)        (with the sign of sigma^p above).
// M also holds the contact couples c^c of rolling resistance (engine/material.hpp), so
// it is the whole moment of the contacts on the particle, zero in static equilibrium;
// the couples do not enter sigma^p, which is built from the forces alone (seed 001
// eq. 3.12), so with rolling resistance sigma^a = +eps_ijk C_k / (2 V^p) at rest, C the
// sum of the couples.
// Specimen stress: sigma = (1/V) sum_p V^p sigma^p over the box volume V. Internal
// contacts then enter through their branch vectors (Love 1927, Weber 1966); the wall
// contacts close the boundary, so in equilibrium sigma equals the wall stresses.
#pragma once

#include "../engine/world.hpp"

#include <vector>

namespace granlab {

struct ParticleStress {
  std::vector<Mat3> sigma;   // Pa, per particle, compression positive
  std::vector<Vec3> moment;  // N m, moment of the contact forces about the centroid, plus the contact couples
};

ParticleStress particle_stresses(const World& w);

// The specimen's Love-Weber stress in a volume V (m^3), e.g. the wall box.
Mat3 love_weber_stress(const World& w, double volume);

// The axial vector a of a tensor's antisymmetric part: (s - s^T)/2 = [a]_x, i.e.
// a = ((s32 - s23)/2, (s13 - s31)/2, (s21 - s12)/2).
Vec3 antisymmetric_axial(const Mat3& s);

}  // namespace granlab
