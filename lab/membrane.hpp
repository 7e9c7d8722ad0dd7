// lab/membrane.hpp -- a flexible pressure membrane on the two faces of one axis.
//
// Lade's cubical apparatus (Lade 1978), whose true triaxial tests seed 004 takes as its
// benchmark (Lade & Wang 2001), loads sigma1 and sigma2 through rigid platens and sigma3
// through the cell pressure acting on a rubber membrane. Six rigid walls force every
// face to stay a plane that moves as a whole, which admits no single sliding block: a
// band that crosses a sigma3 face would need a step in it. The membrane lets that face take any
// shape, so that a band can cross it.
//
// The model: a frictionless membrane that carries the pressure p to the outermost grains
// and has no stiffness of its own. Each face is cut into n_a x n_b cells over the
// current extent of the other two axes (cells of about `cell` m, their number fixed when
// the membrane is laid on). Of the sub-spheres whose outline, seen along the axis,
// overlaps a cell, the one whose top (centre + radius along the outward normal) stands
// furthest out is the one the membrane rests on there; it takes the cell's share
// p L_a L_b / n_hit as a force along the inward normal at its top, through its own
// centre (no torque about it; about the clump's centroid, the lever of the sub-sphere's
// offset): a World::PointLoad, which the Love-Weber stress counts as a wall contact.
// n_hit counts the cells some sub-sphere covers, so the face always takes p L_a L_b.
//
// The resting sub-spheres are found again after each neighbour rebuild (between two, no
// sub-sphere moves half a skin) and their tops followed at every step.
//
// Measurement: the membrane's mean surface on each face is the mean over the covered
// cells of their resting sub-sphere's top. The axis's two walls, made inactive, follow
// it: each is moved by the change of its face's mean surface since the membrane was laid
// on, so the box's edge length (and with it the strains, the volume and the void ratio
// of analysis/macro.hpp) is continuous at the change of boundary. The point loads name
// their face's wall (PointLoad::through_wall), so that wall_stresses reads p from them.
#pragma once

#include "../analysis/wall_stress.hpp"
#include "../engine/state_io.hpp"
#include "../engine/world.hpp"

#include <array>
#include <vector>

namespace granlab {

class PressureMembrane {
 public:
  // Takes over the two walls of `axis` (inactive from the next step on); `cell` in m.
  PressureMembrane(World& w, const WallBox& box, int axis, double cell);
  // Sets World::point_loads for the next step at pressure p (Pa) and moves the axis's
  // walls with the mean surfaces. Call before each step.
  void apply(World& w, const WallBox& box, double pressure);
  int axis() const { return axis_; }
  std::array<int, 2> cells() const { return {n_[0], n_[1]}; }
  // Hit cells of each face at the last apply (0: the min face, 1: the max face).
  int hit_cells(int face) const { return hits_[face]; }
  // Its whole state as bytes, and back (checkpoints).
  void save(StateWriter& out) const;
  static PressureMembrane load(StateReader& in);

 private:
  PressureMembrane() = default;
  int axis_ = 2, a_ = 0, b_ = 1;       // the membrane's axis and the two axes along its faces
  std::array<int, 2> n_;   // cells along a_ and b_
  std::array<double, 2> offset_{0, 0};  // wall position minus mean surface, per face, when laid on
  std::array<int, 2> hits_{0, 0};
  std::vector<int> owner_;      // per face and cell: its sub-sphere (-1: none yet)
  std::vector<double> top_;     // per face and cell: the owner's outermost point
  std::vector<int> open_;       // owner_ after the first pass of find_owners
  double r_max_ = 0;            // m, the largest sub-sphere radius
  uint64_t owners_rebuild_ = 0; // World::rebuild_count when the owners were found
  // outermost sub-sphere per cell of each face; subs deeper than `depth` behind the
  // walls' current positions are skipped unless a cell has no hit without them (a
  // second pass over every sub then serves those cells)
  void find_owners(const World& w, const WallBox& box, double depth);
  std::array<double, 2> mean_surface() const;
  size_t per_face() const { return static_cast<size_t>(n_[0]) * n_[1]; }
};

}  // namespace granlab
