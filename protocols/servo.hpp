// protocols/servo.hpp -- stress control of a pair of opposite walls (design.md, seed 004
// section 2.5.3; the PFC form of the gain, with the wall contacts' dashpots added).
//
//   v = v_i + G (sigma_target - sigma),   G = alpha A / (Nc (Kn dt + c))
//   v_i += beta G (sigma_target - sigma)                  (integral part, removes the lag)
// with A the current face area, Nc the mean number of contacts per wall of the pair (at
// least 1), Kn the wall contact stiffness and c the normal dashpot of a wall contact, v
// the inward speed of each wall (opposite walls move symmetrically), capped at
// |v| <= v_max. A wall held at speed v for one step changes the force of each of its
// contacts by Kn v dt through the spring and at once by c v through the dashpot; so
// alpha = 0.5 moves the walls in one step by half of what would close the error if only
// its contacts deformed (the packing behind them is softer, so the step closes less).
// The gain of PFC, alpha A / (Kn Nc dt), leaves the dashpot out: with the error e_n of
// step n it gives e_{n+1} = e_n - a e_n - d (e_n - e_{n-1}), a = alpha, d = alpha r,
// r = c / (Kn dt), which is stable only while a + 2 d < 2. Slender clumps take a small
// dt (their rotation limits it), r passes 1 and the walls ring at every step (seed P3
// clumps: sigma3 35 % off its target). With the dashpot in G, a = alpha / (1 + r),
// d = alpha r / (1 + r), stable for any r when alpha < 1.
#pragma once

#include "../analysis/wall_stress.hpp"
#include "../engine/world.hpp"

namespace granlab {

struct ServoAxis {
  int axis = 0;
  double alpha = 0.8;   // proportional relaxation factor
  double beta = 0.1;    // integral factor per step (defaults from the tracking study in tests/test_lab.cpp)
  double v_integral = 0;  // m/s, the integral part (state)
  bool dashpot_in_gain = true;  // false: PFC's gain alpha A / (Kn Nc dt) (rings for small dt)
  double dashpot = -1;    // N s/m, c of a wall contact (found at the first update)
  // Sets the two walls' velocities to bring the axis stress to `target`; v_max in m/s.
  void update(World& w, const WallBox& box, double target, double v_max);
};

// The normal dashpot coefficient of a contact between a wall of `axis` and a body, N s/m,
// averaged over the bodies (2 zeta sqrt(m Kn) for linear contacts, beta_n sqrt(m Sn) for
// Hertz with Sn at the stiffness of World::max_contact_stiffness, which the gain uses).
double wall_contact_dashpot(const World& w, const WallBox& box, int axis);

// Inward speed of each wall of `axis` (m/s) that strains the box at `rate` (1/s).
double wall_speed_for_rate(const World& w, const WallBox& box, int axis, double rate);
// Moves the two walls of `axis` inward at `speed` each (negative: outward).
void set_axis_speed(World& w, const WallBox& box, int axis, double speed);

}  // namespace granlab
