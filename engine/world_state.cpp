// engine/world_state.cpp -- the world's whole state as bytes (World::save, World::load):
// every array, the contact histories, the neighbour bookkeeping and the energy books,
// so that a loaded world steps on bit for bit as the saved one would have.
#include "world.hpp"

#include "state_io.hpp"

namespace granlab {

namespace {

void put(StateWriter& out, const Material& m) {
  out.put(m.name);
  out.put(m.density), out.put(m.model), out.put(m.kn), out.put(m.ks), out.put(m.young), out.put(m.poisson);
  out.put(m.friction), out.put(m.damping_ratio), out.put(m.tangential_damping_ratio), out.put(m.restitution);
  out.put(m.rigid), out.put(m.tension_cutoff), out.put(m.tangential_damping), out.put(m.rolling_friction);
  out.put(m.rolling_stiffness);
}

void get(StateReader& in, Material& m) {
  in.get(m.name);
  in.get(m.density), in.get(m.model), in.get(m.kn), in.get(m.ks), in.get(m.young), in.get(m.poisson);
  in.get(m.friction), in.get(m.damping_ratio), in.get(m.tangential_damping_ratio), in.get(m.restitution);
  in.get(m.rigid), in.get(m.tension_cutoff), in.get(m.tangential_damping), in.get(m.rolling_friction);
  in.get(m.rolling_stiffness);
}

void put(StateWriter& out, const ClumpTemplate& t) {
  out.put(t.name);
  out.put(t.spheres);
  out.put(t.volume), out.put(t.inertia_per_density), out.put(t.bounding_radius), out.put(t.equivalent_diameter);
  out.put(t.input_rotation), out.put(t.input_centroid);
}

void get(StateReader& in, ClumpTemplate& t) {
  in.get(t.name);
  in.get(t.spheres);
  in.get(t.volume), in.get(t.inertia_per_density), in.get(t.bounding_radius), in.get(t.equivalent_diameter);
  in.get(t.input_rotation), in.get(t.input_centroid);
}

void put(StateWriter& out, const ContactList& l) { out.put(l.records), out.put(l.loads), out.put(l.couples); }
void get(StateReader& in, ContactList& l) { in.get(l.records), in.get(l.loads), in.get(l.couples); }

}  // namespace

void World::save(StateWriter& out) const {
  out.put<uint64_t>(materials.size());
  for (const Material& m : materials) put(out, m);
  out.put<uint64_t>(templates.size());
  for (const ClumpTemplate& t : templates) put(out, t);
  out.put(settings), out.put(pair_params);
  out.put(position), out.put(orientation), out.put(velocity), out.put(ang_momentum), out.put(ang_velocity);
  out.put(force), out.put(torque), out.put(point_loads), out.put(mass), out.put(inertia), out.put(body_template);
  out.put(body_material), out.put(first_sub), out.put(rotation_accum), out.put(friction_dissipated);
  out.put(contact_count);
  out.put(sub_position), out.put(sub_offset), out.put(sub_radius), out.put(sub_body);
  out.put(walls), out.put(wall_force), out.put(wall_contact_count), out.put(wall_contact_velocity);
  put(out, pairs);
  put(out, wall_contacts);
  out.put(energy), out.put(time), out.put(step_count), out.put(rebuild_count), out.put(timers);
  out.put(finalized_), out.put(rebuild_pending_), out.put(rolling_);
  out.put(ref_position_), out.put(turn_since_rebuild_), out.put(wall_ref_), out.put(body_reach_);
  out.put(body_contact_start_), out.put(body_contact_entry_), out.put(body_wall_start_);
  out.put(max_overlap_ratio_seen_), out.put(max_displacement_), out.put(max_stiffness_);
}

void World::load(StateReader& in) {
  materials.resize(in.get<uint64_t>());
  for (Material& m : materials) get(in, m);
  templates.resize(in.get<uint64_t>());
  for (ClumpTemplate& t : templates) get(in, t);
  in.get(settings), in.get(pair_params);
  in.get(position), in.get(orientation), in.get(velocity), in.get(ang_momentum), in.get(ang_velocity);
  in.get(force), in.get(torque), in.get(point_loads), in.get(mass), in.get(inertia), in.get(body_template);
  in.get(body_material), in.get(first_sub), in.get(rotation_accum), in.get(friction_dissipated);
  in.get(contact_count);
  in.get(sub_position), in.get(sub_offset), in.get(sub_radius), in.get(sub_body);
  in.get(walls), in.get(wall_force), in.get(wall_contact_count), in.get(wall_contact_velocity);
  get(in, pairs);
  get(in, wall_contacts);
  in.get(energy), in.get(time), in.get(step_count), in.get(rebuild_count), in.get(timers);
  in.get(finalized_), in.get(rebuild_pending_), in.get(rolling_);
  in.get(ref_position_), in.get(turn_since_rebuild_), in.get(wall_ref_), in.get(body_reach_);
  in.get(body_contact_start_), in.get(body_contact_entry_), in.get(body_wall_start_);
  in.get(max_overlap_ratio_seen_), in.get(max_displacement_), in.get(max_stiffness_);
}

}  // namespace granlab
