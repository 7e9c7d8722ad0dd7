// analysis/macro.hpp -- the macroscopic state of a specimen between six walls.
//
// Conventions (design.md): compression positive for stress and strain; X1 = sigma1
// (loading) axis = world x, X2 = y, X3 = z. Strains from wall positions relative to a
// reference box (the start of shearing): eps_i = (L_i0 - L_i) / L_i0; volumetric strain
// eps_v = (V - V0) / V0, DILATION POSITIVE (seed 004 eq. 14).
#pragma once

#include "../engine/world.hpp"
#include "wall_stress.hpp"

#include <string>
#include <vector>

namespace granlab {

struct MacroState {
  uint64_t step = 0;
  double time = 0;          // s
  Vec3 eps = Vec3::Zero();  // eps1, eps2, eps3 (compression positive)
  double eps_v = 0;         // (V - V0) / V0, dilation positive
  Vec3 sigma = Vec3::Zero();  // Pa, wall normal stresses on the X1, X2, X3 walls
  double b = 0;             // (s2 - s3) / (s1 - s3); 0 while s1 == s3
  double sin_phi = 0;       // (s1 - s3) / (s1 + s3) (seed 004 eq. 13)
  double void_ratio = 0;    // (V - Vs) / Vs, Vs = sum of the clumps' union volumes
  double zm = 0;            // mechanical coordination number (Thornton 2000)
  double iuf = 0;           // unbalanced force index (Ng 2006)
  double inertial_number = 0;  // eps_rate d50 sqrt(rho / p) with p the mean wall stress
  Vec3 lw_sigma = Vec3::Zero();  // Pa, diagonal of the Love-Weber stress (analysis/stress.hpp)
  double lw_antisym = 0;    // Pa, mean over particles of |axial vector| of sigma^p's antisymmetric part
};

struct ReferenceBox {
  Vec3 lengths = Vec3::Ones();
  double volume = 1;
};

ReferenceBox reference_box(const World& w, const WallBox& box);

// Solid volume of the clumps (union volume of each).
double solid_volume(const World& w);

// Void ratio of the box: (V - Vs) / Vs.
double void_ratio(const World& w, const WallBox& box, double solid_volume);

// strain_rate: the axial strain rate now (1/s); d50 and density for I.
MacroState measure_macro(const World& w, const WallBox& box, const ReferenceBox& ref,
                         double solid_volume, double strain_rate, double d50, double density);

// b = (s2 - s3) / (s1 - s3) of wall stresses; 0 while s1 == s3.
double b_value(const Vec3& sigma);

// Sets the wall stresses of a record and what follows from them (b, sin_phi, I).
void set_wall_stresses(MacroState& m, const Vec3& sigma, double strain_rate, double d50, double density);

// Column names of a macro record, in the order of macro_values (after `stage`).
const std::vector<std::string>& macro_columns();
std::vector<double> macro_values(const MacroState& m);

}  // namespace granlab
