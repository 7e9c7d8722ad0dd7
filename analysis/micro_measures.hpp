// analysis/micro_measures.hpp -- contact-network measures of a packing.
#pragma once

#include "../engine/world.hpp"

#include <optional>
#include <vector>

namespace granlab {

// Unbalanced force index (Ng 2006; seed 004 eq. 12):
//   Iuf = sqrt( mean_bodies |F_body|^2 / mean_contacts |F_contact|^2 )
// over the touching particle-particle and particle-wall contacts; 0 for no contact.
double unbalanced_force_index(const World& w);

// Mechanical coordination number (Thornton 2000): Zm = (2 Nc - N1) / (Np - N0 - N1),
// Nc counting touching particle pairs once however many sub-sphere pairs touch, N0 and
// N1 the particles with 0 and 1 particle contacts. Walls are not particles.
double mechanical_coordination_number(const World& w);
// The same from the particle contact numbers of any set of particles (sum c = 2 Nc);
// empty when no particle has two contacts or more.
std::optional<double> mechanical_coordination(const std::vector<double>& contacts);

// Per particle: the number of other particles it touches (a clump pair touching at
// several sub-spheres counts once; walls are not counted).
std::vector<int> particle_contact_numbers(const World& w);

// The mean normal tangent stiffness dFn/d(overlap) of the touching particle-particle
// sub-sphere contacts (N/m): kn for the linear law, Sn = 2 E* sqrt(R* overlap) for
// Hertz-Mindlin, so that Sn / (p d50) is the stiffness number kappa of the packing as it
// is loaded (Agnolin & Roux 2007: kappa = (E* / p)^(2/3) up to the packing's geometry).
// 0 for no touching pair.
double mean_normal_stiffness(const World& w);

}  // namespace granlab
