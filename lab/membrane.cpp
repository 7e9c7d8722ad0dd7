#include "membrane.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace granlab {

namespace {

// Outward sign of a face: the min face looks towards -axis, the max face towards +axis.
double outward(int face) { return face == 0 ? -1.0 : 1.0; }

int wall_of(const WallBox& box, int axis, int face) { return face == 0 ? box.lo[axis] : box.hi[axis]; }

}  // namespace

PressureMembrane::PressureMembrane(World& w, const WallBox& box, int axis, double cell, double drape)
    : axis_(axis), a_((axis + 1) % 3), b_((axis + 2) % 3) {
  if (axis < 0 || axis > 2) throw std::invalid_argument("membrane: axis must be 0..2");
  if (!(cell > 0)) throw std::invalid_argument("membrane: the cell size must be positive");
  const Vec3 l = box_lengths(w, box);
  n_ = {std::max(1, static_cast<int>(std::lround(l[a_] / cell))), std::max(1, static_cast<int>(std::lround(l[b_] / cell)))};
  owner_.assign(2 * per_face(), -1);
  top_.assign(2 * per_face(), 0.0);
  for (double r : w.sub_radius) r_max_ = std::max(r_max_, r);
  if (drape < 0) throw std::invalid_argument("membrane: the drape must not be negative");
  drape_ = drape > 0 ? drape : 0.05 * r_max_;
  // lay it on: the walls' positions now are the membrane's reference
  find_owners(w, box, 1e300);
  find_candidates(w, box, 1e300, drape_ + w.settings.skin);
  const std::array<double, 2> mean = mean_surface();
  for (int f = 0; f < 2; ++f) {
    offset_[f] = outward(f) * w.walls[wall_of(box, axis_, f)].position - mean[f];
    w.set_wall_active(wall_of(box, axis_, f), false);
    w.walls[wall_of(box, axis_, f)].velocity = 0;
  }
  owners_rebuild_ = w.rebuild_count;
  drop_loads(w, box);
}

// The point loads through this membrane's two walls are taken off, the others' kept in
// their order (a second membrane's, on another axis).
void PressureMembrane::drop_loads(World& w, const WallBox& box) const {
  const int lo = wall_of(box, axis_, 0), hi = wall_of(box, axis_, 1);
  std::erase_if(w.point_loads, [&](const PointLoad& l) { return l.through_wall == lo || l.through_wall == hi; });
}

// Calls cell(c) for each cell index c (within a face) whose square the outline of sub s,
// seen along the axis, overlaps.
template <class F>
void PressureMembrane::for_cells_of(const World& w, const WallBox& box, int s, F&& cell) const {
  const double lo_a = w.walls[box.lo[a_]].position, lo_b = w.walls[box.lo[b_]].position;
  const double ha = (w.walls[box.hi[a_]].position - lo_a) / n_[0];
  const double hb = (w.walls[box.hi[b_]].position - lo_b) / n_[1];
  const Vec3& p = w.sub_position[s];
  const double r = w.sub_radius[s];
  const int ia0 = std::clamp(static_cast<int>(std::floor((p[a_] - r - lo_a) / ha)), 0, n_[0] - 1);
  const int ia1 = std::clamp(static_cast<int>(std::floor((p[a_] + r - lo_a) / ha)), 0, n_[0] - 1);
  const int ib0 = std::clamp(static_cast<int>(std::floor((p[b_] - r - lo_b) / hb)), 0, n_[1] - 1);
  const int ib1 = std::clamp(static_cast<int>(std::floor((p[b_] + r - lo_b) / hb)), 0, n_[1] - 1);
  for (int ia = ia0; ia <= ia1; ++ia) {
    // distance from the centre to the cell's square, per axis
    const double da = std::max(0.0, std::abs(lo_a + (ia + 0.5) * ha - p[a_]) - 0.5 * ha);
    for (int ib = ib0; ib <= ib1; ++ib) {
      const double db = std::max(0.0, std::abs(lo_b + (ib + 0.5) * hb - p[b_]) - 0.5 * hb);
      if (da * da + db * db < r * r) cell(static_cast<size_t>(ia) * n_[1] + ib);
    }
  }
}

void PressureMembrane::find_owners(const World& w, const WallBox& box, double depth) {
  const size_t per_face = this->per_face();
  std::fill(owner_.begin(), owner_.end(), -1);
  // pass 0: the subs within `depth` of each face's wall; pass 1 (only if a cell found
  // none): every sub, for the cells still without one
  for (int pass = 0; pass < 2; ++pass) {
    std::array<bool, 2> scan{false, false};
    std::array<double, 2> limit{};
    for (int f = 0; f < 2; ++f) {
      const int* first = &owner_[f * per_face];
      scan[f] = pass == 0 || std::find(first, first + per_face, -1) != first + per_face;
      limit[f] = pass == 0 ? outward(f) * w.walls[wall_of(box, axis_, f)].position - depth : -1e300;
    }
    if (!scan[0] && !scan[1]) break;
    if (pass == 1) open_.assign(owner_.begin(), owner_.end());  // >= 0: taken in pass 0
    for (int s = 0; s < w.sub_count(); ++s) {
      for (int f = 0; f < 2; ++f) {
        const double t = outward(f) * w.sub_position[s][axis_] + w.sub_radius[s];  // its top
        if (!scan[f] || t < limit[f]) continue;
        for_cells_of(w, box, s, [&](size_t cell) {
          const size_t c = f * per_face + cell;
          if (pass == 1 && open_[c] >= 0) return;
          if (owner_[c] < 0 || t > top_[c]) {  // ties keep the lower sub index
            owner_[c] = s;
            top_[c] = t;
          }
        });
      }
    }
  }
  for (int f = 0; f < 2; ++f)
    hits_[f] = static_cast<int>(std::count_if(owner_.begin() + f * per_face, owner_.begin() + (f + 1) * per_face,
                                              [](int o) { return o >= 0; }));
}

void PressureMembrane::find_candidates(const World& w, const WallBox& box, double depth, double window) {
  const size_t cells = owner_.size(), per_face = this->per_face();
  std::vector<std::vector<int>> found(cells);
  for (size_t c = 0; c < cells; ++c)
    if (owner_[c] >= 0) found[c].push_back(owner_[c]);
  for (int f = 0; f < 2; ++f) {
    const double limit = outward(f) * w.walls[wall_of(box, axis_, f)].position - depth;
    for (int s = 0; s < w.sub_count(); ++s) {
      const double t = outward(f) * w.sub_position[s][axis_] + w.sub_radius[s];
      if (t < limit) continue;
      for_cells_of(w, box, s, [&](size_t cell) {
        const size_t c = f * per_face + cell;
        if (owner_[c] >= 0 && s != owner_[c] && t >= top_[c] - window) found[c].push_back(s);
      });
    }
  }
  cand_start_.assign(cells + 1, 0);
  cand_.clear();
  for (size_t c = 0; c < cells; ++c) {
    cand_.insert(cand_.end(), found[c].begin(), found[c].end());
    cand_start_[c + 1] = static_cast<int>(cand_.size());
  }
}

std::array<double, 2> PressureMembrane::mean_surface() const {
  std::array<double, 2> mean{0, 0};
  for (int f = 0; f < 2; ++f) {
    double sum = 0;
    for (size_t c = f * per_face(); c < (f + 1) * per_face(); ++c)
      if (owner_[c] >= 0) sum += top_[c];
    if (hits_[f] == 0) throw std::runtime_error("membrane: no grain under a face");
    mean[f] = sum / hits_[f];
  }
  return mean;
}

void PressureMembrane::apply(World& w, const WallBox& box, double pressure) {
  // the resting sub-spheres change only as the grains move past one another, which a
  // neighbour rebuild bounds (no sub-sphere moves half a skin between rebuilds): they
  // are found again after each, and their tops followed at every step. A sub-sphere
  // more than two of the largest diameters behind the wall cannot be the outermost one
  // of a cell unless the face has a hole there (then the second pass finds it).
  if (w.rebuild_count != owners_rebuild_) {
    find_owners(w, box, 4 * r_max_);
    find_candidates(w, box, 4 * r_max_, drape_ + w.settings.skin);
    owners_rebuild_ = w.rebuild_count;
  }
  const size_t per_face = this->per_face();
  auto top_of = [&](int s, int f) { return outward(f) * w.sub_position[s][axis_] + w.sub_radius[s]; };
  for (int f = 0; f < 2; ++f)
    for (size_t c = f * per_face; c < (f + 1) * per_face; ++c)
      if (owner_[c] >= 0) {
        double t = -1e300;
        for (int k = cand_start_[c]; k < cand_start_[c + 1]; ++k) t = std::max(t, top_of(cand_[k], f));
        top_[c] = t;
      }
  drop_loads(w, box);
  const Vec3 l = box_lengths(w, box);
  const std::array<double, 2> mean = mean_surface();
  for (int f = 0; f < 2; ++f) {
    const double f_cell = pressure * l[a_] * l[b_] / hits_[f];
    Vec3 push = Vec3::Zero();
    push[axis_] = -outward(f) * f_cell;  // inward
    for (size_t c = f * per_face; c < (f + 1) * per_face; ++c) {
      if (owner_[c] < 0) continue;
      // the cell's share over the tops within the drape of the outermost, by their height
      // above its foot (the outermost weighs drape: the sum is never 0)
      const double foot = top_[c] - drape_;
      double sum = 0;
      for (int k = cand_start_[c]; k < cand_start_[c + 1]; ++k) sum += std::max(0.0, top_of(cand_[k], f) - foot);
      for (int k = cand_start_[c]; k < cand_start_[c + 1]; ++k) {
        const int s = cand_[k];
        const double weight = std::max(0.0, top_of(s, f) - foot) / sum;
        if (weight == 0) continue;
        Vec3 point = w.sub_position[s];  // where the membrane touches it, on its line through the centre
        point[axis_] += outward(f) * w.sub_radius[s];
        w.point_loads.push_back({w.sub_body[s], weight * push, point, wall_of(box, axis_, f)});
      }
    }
    const int wall = wall_of(box, axis_, f);
    w.walls[wall].position = outward(f) * (mean[f] + offset_[f]);
  }
}

void PressureMembrane::save(StateWriter& out) const {
  out.put(axis_), out.put(a_), out.put(b_), out.put(n_), out.put(offset_), out.put(hits_);
  out.put(owner_), out.put(top_), out.put(cand_start_), out.put(cand_), out.put(drape_), out.put(open_);
  out.put(r_max_), out.put(owners_rebuild_);
}

PressureMembrane PressureMembrane::load(StateReader& in) {
  PressureMembrane m;
  in.get(m.axis_), in.get(m.a_), in.get(m.b_), in.get(m.n_), in.get(m.offset_), in.get(m.hits_);
  in.get(m.owner_), in.get(m.top_), in.get(m.cand_start_), in.get(m.cand_), in.get(m.drape_), in.get(m.open_);
  in.get(m.r_max_), in.get(m.owners_rebuild_);
  return m;
}

}  // namespace granlab
