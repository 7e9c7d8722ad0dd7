// engine/world_state.cpp -- the world's whole state as bytes (World::save, World::load):
// every array, the contact histories, the neighbour bookkeeping and the energy books,
// so that a loaded world steps on bit for bit as the saved one would have.
#include "world.hpp"

#include "state_io.hpp"

namespace granlab {

namespace {

// The fields of each part, in one order for writing and reading (IO: StateWriter with
// const parts, StateReader with mutable ones).
template <class IO, class M>
void material_fields(IO& io, M& m) {
  io.field(m.name);
  io.field(m.density), io.field(m.model), io.field(m.kn), io.field(m.ks), io.field(m.young), io.field(m.poisson);
  io.field(m.friction), io.field(m.damping_ratio), io.field(m.tangential_damping_ratio), io.field(m.restitution);
  io.field(m.rigid), io.field(m.tension_cutoff), io.field(m.tangential_damping), io.field(m.rolling_friction);
  io.field(m.rolling_stiffness);
}

template <class IO, class T>
void template_fields(IO& io, T& t) {
  io.field(t.name);
  io.field(t.spheres);
  io.field(t.volume), io.field(t.inertia_per_density), io.field(t.bounding_radius), io.field(t.equivalent_diameter);
  io.field(t.input_rotation), io.field(t.input_centroid);
}

template <class IO, class L>
void list_fields(IO& io, L& l) {
  io.field(l.records), io.field(l.loads), io.field(l.couples);
}

}  // namespace

template <class IO, class W>
void World::state_fields(IO& io, W& w) {
  io.field(w.settings), io.field(w.pair_params);
  io.field(w.position), io.field(w.orientation), io.field(w.velocity), io.field(w.ang_momentum);
  io.field(w.ang_velocity), io.field(w.force), io.field(w.torque), io.field(w.point_loads), io.field(w.mass);
  io.field(w.inertia), io.field(w.body_template), io.field(w.body_material), io.field(w.first_sub);
  io.field(w.rotation_accum), io.field(w.friction_dissipated), io.field(w.contact_count);
  io.field(w.sub_position), io.field(w.sub_offset), io.field(w.sub_radius), io.field(w.sub_body);
  io.field(w.walls), io.field(w.wall_force), io.field(w.wall_contact_count), io.field(w.wall_contact_velocity);
  list_fields(io, w.pairs);
  list_fields(io, w.wall_contacts);
  io.field(w.energy), io.field(w.time), io.field(w.step_count), io.field(w.rebuild_count), io.field(w.timers);
  io.field(w.finalized_), io.field(w.rebuild_pending_), io.field(w.rolling_);
  io.field(w.ref_position_), io.field(w.turn_since_rebuild_), io.field(w.wall_ref_), io.field(w.body_reach_);
  io.field(w.body_contact_start_), io.field(w.body_contact_entry_), io.field(w.body_wall_start_);
  io.field(w.max_overlap_ratio_seen_), io.field(w.max_displacement_), io.field(w.max_stiffness_);
}

void World::save(StateWriter& out) const {
  out.put<uint64_t>(materials.size());
  for (const Material& m : materials) material_fields(out, m);
  out.put<uint64_t>(templates.size());
  for (const ClumpTemplate& t : templates) template_fields(out, t);
  state_fields(out, *this);
}

void World::load(StateReader& in) {
  materials.resize(in.get<uint64_t>());
  for (Material& m : materials) material_fields(in, m);
  templates.resize(in.get<uint64_t>());
  for (ClumpTemplate& t : templates) template_fields(in, t);
  state_fields(in, *this);
  motion_ = {};  // derived from the loaded bodies at the next step
  index_pairs();
}

}  // namespace granlab
