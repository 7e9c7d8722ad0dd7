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
// furthest out, t_max, is the one the membrane rests on there. The cell's share
// p L_a L_b / n_hit goes to the sub-spheres whose tops lie within `drape` of t_max, in
// proportion to t - (t_max - drape), as a force along the inward normal at each one's
// top, through its own centre (no torque about it; about the clump's centroid, the lever
// of the sub-sphere's offset): World::PointLoads, which the Love-Weber stress counts as
// wall contacts. n_hit counts the cells some sub-sphere covers, so the face always takes
// p L_a L_b. The drape (a rubber membrane lies on the grains just behind the outermost
// one too) makes the loads continuous in the grains' positions: a cell whose whole load
// jumped to whichever grain stood out furthest made the two grains of a near tie trade
// it back and forth (the one unloaded springs out past the other), an agitation that
// kept the unbalanced force index near 0.05 and the neighbour list rebuilding every 60
// steps in a specimen at rest (600 clumps consolidated on the membrane; with the loads
// frozen on their grains it settled below 0.01 in 22,000 steps). drape = 0.05 of the
// largest sub-sphere radius by default: above the spring-out d / kappa down to kappa
// of about 40, small against the grains.
//
// The candidate sub-spheres of each cell (tops within drape + skin of t_max) are found
// again after each neighbour rebuild (between two, no sub-sphere moves half a skin, so
// none outside them comes within drape of the top) and their tops followed at every step.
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
  // Takes over the two walls of `axis` (inactive from the next step on); `cell` in m;
  // `drape` in m (0: 0.05 of the largest sub-sphere radius).
  PressureMembrane(World& w, const WallBox& box, int axis, double cell, double drape = 0);
  // Sets its point loads in World::point_loads for the next step at pressure p (Pa) and
  // moves the axis's walls with the mean surfaces. Call before each step. The loads of
  // a membrane on another axis are left as they are: two membranes on two axes load a
  // grain at an edge through both.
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
  void drop_loads(World& w, const WallBox& box) const;
  int axis_ = 2, a_ = 0, b_ = 1;       // the membrane's axis and the two axes along its faces
  std::array<int, 2> n_;   // cells along a_ and b_
  std::array<double, 2> offset_{0, 0};  // wall position minus mean surface, per face, when laid on
  std::array<int, 2> hits_{0, 0};
  std::vector<int> owner_;      // per face and cell: its outermost sub-sphere (-1: none yet)
  std::vector<double> top_;     // per face and cell: the outermost point t_max
  std::vector<int> cand_start_; // per face and cell: its candidates cand_[start, next start)
  std::vector<int> cand_;       // sub-spheres, the owner at the rebuild first, then by index
  double drape_ = 0;            // m
  std::vector<int> open_;       // owner_ after the first pass of find_owners
  double r_max_ = 0;            // m, the largest sub-sphere radius
  uint64_t owners_rebuild_ = 0; // World::rebuild_count when the owners were found
  // outermost sub-sphere per cell of each face; subs deeper than `depth` behind the
  // walls' current positions are skipped unless a cell has no hit without them (a
  // second pass over every sub then serves those cells)
  void find_owners(const World& w, const WallBox& box, double depth);
  // each cell's candidates: its owner and the subs within `depth` whose tops lie within
  // `window` of the cell's top
  void find_candidates(const World& w, const WallBox& box, double depth, double window);
  template <class F>
  void for_cells_of(const World& w, const WallBox& box, int s, F&& cell) const;
  std::array<double, 2> mean_surface() const;
  size_t per_face() const { return static_cast<size_t>(n_[0]) * n_[1]; }
};

}  // namespace granlab
