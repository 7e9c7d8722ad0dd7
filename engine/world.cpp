// engine/world.cpp -- set-up (bodies, walls, materials, finalize), the time step and
// the step itself; the phases are in neighbours.cpp, contacts.cpp and integrate.cpp,
// the energy books in energy.cpp.
#include "world.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <sstream>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace granlab {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

std::vector<std::pair<size_t, size_t>> World::meeting_materials() const {
  std::vector<char> on_body(materials.size(), 0), on_wall(materials.size(), 0);
  for (int m : body_material) on_body[m] = 1;
  for (const Wall& w : walls) on_wall[w.material] = 1;
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t a = 0; a < materials.size(); ++a)
    for (size_t b = a; b < materials.size(); ++b)
      if ((on_body[a] && (on_body[b] || on_wall[b])) || (on_body[b] && on_wall[a])) pairs.emplace_back(a, b);
  return pairs;
}

int World::add_material(const Material& m) {
  if (finalized_) throw std::logic_error("add_material after finalize");
  materials.push_back(m);
  return static_cast<int>(materials.size()) - 1;
}

int World::add_template(const ClumpTemplate& t) {
  if (finalized_) throw std::logic_error("add_template after finalize");
  templates.push_back(t);
  return static_cast<int>(templates.size()) - 1;
}

int World::add_body(int tmpl, int material, const Vec3& x, const Quat& q, const Vec3& v,
                    const Vec3& w) {
  if (finalized_) throw std::logic_error("add_body after finalize");
  if (tmpl < 0 || tmpl >= static_cast<int>(templates.size()))
    throw std::invalid_argument("add_body: no such template");
  if (material < 0 || material >= static_cast<int>(materials.size()))
    throw std::invalid_argument("add_body: no such material");
  if (body_count() >= (1 << 24)) throw std::invalid_argument("add_body: too many bodies");
  const ClumpTemplate& t = templates[tmpl];
  const double rho = materials[material].density;
  const Quat qn = q.normalized();
  position.push_back(x);
  orientation.push_back(qn);
  velocity.push_back(v);
  ang_velocity.push_back(w);
  const Vec3 inertia_b = rho * t.inertia_per_density;
  const Eigen::Matrix3d r = qn.toRotationMatrix();
  ang_momentum.push_back(r * inertia_b.cwiseProduct(r.transpose() * w));
  force.push_back(Vec3::Zero());
  torque.push_back(Vec3::Zero());
  mass.push_back(rho * t.volume);
  inertia.push_back(inertia_b);
  body_template.push_back(tmpl);
  body_material.push_back(material);
  first_sub.push_back(static_cast<uint32_t>(sub_position.size()));
  rotation_accum.push_back(Vec3::Zero());
  friction_dissipated.push_back(0);
  contact_count.push_back(0);
  double reach = 0;
  for (const SubSphere& s : t.spheres) {
    sub_offset.push_back(s.center);
    sub_radius.push_back(s.radius);
    sub_body.push_back(static_cast<uint32_t>(position.size() - 1));
    sub_position.push_back(x + qn * s.center);
    reach = std::max(reach, s.center.norm());
  }
  body_reach_.push_back(reach);
  return body_count() - 1;
}

int World::add_wall(const Wall& w) {
  if (finalized_) throw std::logic_error("add_wall after finalize");
  if (w.axis < 0 || w.axis > 2 || (w.side != 0 && w.side != 1))
    throw std::invalid_argument("add_wall: axis must be 0..2 and side 0 or 1");
  if (w.material < 0 || w.material >= static_cast<int>(materials.size()))
    throw std::invalid_argument("add_wall: no such material");
  if (walls.size() >= 255) throw std::invalid_argument("add_wall: too many walls");
  walls.push_back(w);
  return static_cast<int>(walls.size()) - 1;
}

void World::set_wall_active(int wall, bool active) {
  if (wall < 0 || wall >= static_cast<int>(walls.size())) throw std::invalid_argument("set_wall_active: no such wall");
  if (walls[wall].active == active) return;
  walls[wall].active = active;
  wall_force[wall] = Vec3::Zero();
  wall_contact_count[wall] = 0;
  wall_contact_velocity[wall] = 0;
  // the last step's record of its contacts no longer acts: take it out of the bodies'
  // sums, so that what analysis reads of that step (Iuf, Love-Weber) is what holds now
  for (size_t k = 0; k < wall_contacts.size(); ++k) {
    Contact& c = wall_contacts[k];
    if (static_cast<int>(c.sub_b) != wall || !c.touching) continue;
    ContactLoad& load = wall_contacts.loads[k];
    const uint32_t body = sub_body[c.sub_a];
    force[body] -= load.force;
    torque[body] -= (load.point - position[body]).cross(load.force);
    --contact_count[body];
    load.force = Vec3::Zero();
    c.touching = 0;
    c.spring = Vec3::Zero();
    if (rolling_) {
      torque[body] -= wall_contacts.couples[k];
      wall_contacts.couples[k] = Vec3::Zero();
    }
  }
  rebuild_pending_ = true;
}

void World::finalize() {
  if (materials.empty()) throw std::invalid_argument("the world has no material");
  const size_t nm = materials.size();
  pair_params.assign(nm * nm, ContactParams{});
  for (const auto& [a, b] : meeting_materials()) {
    pair_params[a * nm + b] = granlab::pair_params(materials[a], materials[b]);
    pair_params[b * nm + a] = pair_params[a * nm + b];
  }
  if (settings.skin <= 0) {
    double rmin = 1e300;
    for (double r : sub_radius) rmin = std::min(rmin, r);
    settings.skin = sub_radius.empty() ? 1e-3 : 0.1 * rmin;
  }
  if (!(settings.dt > 0)) throw std::invalid_argument("the time step must be positive");
  wall_force.assign(walls.size(), Vec3::Zero());
  wall_contact_count.assign(walls.size(), 0);
  wall_contact_velocity.assign(walls.size(), 0.0);
  max_stiffness_ = max_contact_stiffness();
  rolling_ = false;
  for (const ContactParams& p : pair_params) rolling_ = rolling_ || p.rolling_friction > 0;
  finalized_ = true;
  update_sub_positions();
  rebuild_neighbours();
}

double World::max_contact_stiffness() const {
  if (finalized_) return max_stiffness_;  // fixed by finalize (callers may read it every step)
  double kmax = 0, rmin = 1e300;
  for (double r : sub_radius) rmin = std::min(rmin, r);
  for (const auto& [a, b] : meeting_materials()) {
    const ContactParams p = granlab::pair_params(materials[a], materials[b]);
    if (p.model == ContactModel::linear) {
      kmax = std::max({kmax, p.kn, p.ks});
    } else {
      // two of the smallest spheres (R* = rmin / 2) at an overlap of rmin / 100
      const HertzStiffness h = hertz_stiffness(p, 0.5 * rmin * 0.01, rmin);
      kmax = std::max({kmax, h.sn, h.kt});
    }
  }
  return kmax;
}

double World::critical_time_step(double fraction) const {
  const double kmax = max_contact_stiffness();
  if (!(kmax > 0) || mass.empty()) throw std::invalid_argument("critical_time_step: empty world");
  double dt = 1e300;
  for (int i = 0; i < body_count(); ++i) {
    dt = std::min(dt, std::sqrt(mass[i] / kmax));
    const ClumpTemplate& t = templates[body_template[i]];
    if (!t.is_sphere()) {
      double lever = 0;
      for (const SubSphere& s : t.spheres) lever = std::max(lever, s.center.norm() + s.radius);
      dt = std::min(dt, std::sqrt(inertia[i].minCoeff() / (kmax * lever * lever)));
    }
  }
  return fraction * dt;
}

void World::step() {
  if (!finalized_) throw std::logic_error("World::step before finalize");
  if (step_count == 0) update_energy_state();  // the books open with the energy the bodies were given
  auto t0 = Clock::now();
  if (needs_rebuild()) rebuild_neighbours();
  timers.neighbours += seconds_since(t0);

  t0 = Clock::now();
  compute_contact_forces();
  timers.forces += seconds_since(t0);
  check_health();

  t0 = Clock::now();
  move_bodies();
  timers.bodies += seconds_since(t0);
  time += settings.dt;
  ++step_count;
}

size_t World::memory_bytes() const {
  size_t bytes = 0;
  auto add = [&](const auto& v) { bytes += v.capacity() * sizeof(v[0]); };
  add(position), add(orientation), add(velocity), add(ang_momentum), add(ang_velocity);
  add(force), add(torque), add(mass), add(inertia), add(body_template), add(body_material);
  add(first_sub), add(rotation_accum), add(friction_dissipated), add(contact_count);
  add(sub_position), add(sub_offset), add(sub_radius), add(sub_body);
  for (const ContactList* list : {&pairs, &wall_contacts}) add(list->records), add(list->loads), add(list->couples);
  add(ref_position_), add(turn_since_rebuild_);
  add(body_reach_), add(body_contact_start_), add(body_contact_entry_), add(body_wall_start_);
  add(motion_.dt_over_mass), add(motion_.inv_inertia), add(motion_.isotropic), add(pair_touching_);
  add(pair_subs_);
  return bytes;
}

}  // namespace granlab
