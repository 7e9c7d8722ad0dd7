// lab/servo.hpp -- stress control of a pair of opposite walls (design.md, seed 004
// section 2.5.3; the PFC form of the gain, with the wall contacts' dashpots added).
//
//   v = v_g + v_i + G (sigma_target - sigma),   G = alpha A / (Nc (Kn dt + c))
//   v_i += beta G (sigma_target - sigma)                  (integral part, removes the lag)
//   v_g = mean over the pair's walls of the inward velocity of the bodies touching each
//         wall, weighted by their normal contact forces (World::wall_contact_velocity)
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
//
// The feed-forward v_g moves the walls with the grains they hold, as a pressure membrane
// does, so that the stress terms only correct the overlaps. Without it the integral part
// has to learn every change of the specimen's own deformation rate: when a dense specimen
// at b = 1 loses 80 % of sigma1 in a few hundred steps (stick-slip), its sigma3 faces
// turn from expanding to contracting within that time, and the integral lagged by 2-3 %
// of sigma3 for a record or two (seed 004's specimen at b = 1: 17 of 1,315 records over
// 1 %). With v_g the same run holds sigma3 within 0.08 % in every record through eleven
// falls of sigma1 by more than 30 % (benchmarks/RESULTS.md).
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
  bool feed_forward = true;     // v_g above; false: the wall speed is the stress terms alone
  double dashpot = -1;    // N s/m, c of a wall contact (found at the first update)
  // Sets the two walls' velocities to bring the axis stress to `target`; v_max in m/s.
  void update(World& w, const WallBox& box, double target, double v_max);
  // v_g: the inward speed that moves each wall with the bodies touching it (0 when the
  // feed-forward is off or no body touches the pair)
  double grain_speed(const World& w, const WallBox& box) const;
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
