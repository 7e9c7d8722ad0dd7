// engine/energy.cpp -- the energy books (kinetic, elastic, and the checks that stop a run
// gone unphysical: overlaps beyond a fraction of a radius, energy from nowhere).
#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace granlab {

void World::check_health() const {
  if (max_overlap_ratio_seen_ <= settings.max_overlap_ratio) return;
  std::ostringstream msg;
  msg.precision(3);
  bool found = false;
  for_each_touching([&](const TouchingContact& c) {
    const double ratio = c.record.overlap / c.min_radius;
    if (found || ratio <= settings.max_overlap_ratio) return;
    found = true;
    msg << "overlap of " << ratio << " radii between body ";
    if (c.other < 0)
      msg << c.body << " and wall " << -1 - c.other;
    else
      msg << c.other << " and body " << c.body;
    msg << " at step " << step_count << " (limit " << settings.max_overlap_ratio
        << "): the contacts are too soft for the load (raise the stiffness or lower the"
        << " loading rate) or the time step too large";
  });
  throw InstabilityError(msg.str());
}

void World::check_energy_books(double factor) const {
  const Energy& e = energy;
  const double stored = e.kinetic_translation + e.kinetic_rotation + e.elastic;
  const double given = e.initial_kinetic + std::max(0.0, e.wall_work) + std::max(0.0, e.gravity_work) +
                       std::max(0.0, e.external_work);
  if (std::isfinite(stored) && stored <= factor * given + 1e-12) return;
  std::ostringstream msg;
  msg.precision(3);
  msg << "the stored energy grew to " << stored << " J at step " << step_count << " with " << given
      << " J given and worked in: ";
  const double critical = mass.empty() ? 0 : critical_time_step(1.0);
  if (critical > 0 && settings.dt > critical)
    msg << "the time step " << settings.dt << " s is " << settings.dt / critical
        << " times the critical step sqrt(m_min / K_max) = " << critical << " s";
  else
    msg << "the time step " << settings.dt << " s is below the critical " << critical
        << " s; look for overlaps at the start or a stiffness met too suddenly";
  throw InstabilityError(msg.str());
}

void World::update_energy_state() {
  double kt = 0, kr = 0, el = 0;
  for (int i = 0; i < body_count(); ++i) {
    kt += 0.5 * mass[i] * velocity[i].squaredNorm();
    kr += 0.5 * ang_velocity[i].dot(ang_momentum[i]);
  }
  // the springs of every touching contact: normal and tangential (contact_law.hpp), and
  // the rolling spring M^2 / (2 Kr)
  for_each_touching([&](const TouchingContact& c) {
    const ContactParams& p = pair_params[c.record.params];
    el += contact_elastic_energy(p, c.eff_radius, c.record.overlap, c.record.spring);
    if (rolling_) {
      const double kr_c = rolling_stiffness(p, c.eff_radius, c.record.overlap);
      el += kr_c > 0 ? 0.5 * c.couple.squaredNorm() / kr_c : 0.0;
    }
  });
  energy.kinetic_translation = kt;
  energy.kinetic_rotation = kr;
  energy.elastic = el;
  if (step_count == 0) energy.initial_kinetic = kt + kr;
}

}  // namespace granlab
