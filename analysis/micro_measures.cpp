#include "micro_measures.hpp"

#include "../engine/contact_law.hpp"

#include <cmath>

namespace granlab {

double unbalanced_force_index(const World& w) {
  double contact_sq = 0;
  long nc = 0;
  for (const auto* list : {&w.pairs.loads, &w.wall_contacts.loads})
    for (const ContactLoad& c : *list) {
      const double f2 = c.force.squaredNorm();
      contact_sq += f2;
      nc += f2 > 0;
    }
  if (nc == 0 || w.body_count() == 0) return 0;
  std::vector<Vec3> net(w.force.begin(), w.force.end());  // contacts, then the point loads
  for (const PointLoad& l : w.point_loads) net[l.body] += l.force;
  double body_sq = 0;
  for (int i = 0; i < w.body_count(); ++i) body_sq += (net[i] + w.mass[i] * w.settings.gravity).squaredNorm();
  return std::sqrt((body_sq / w.body_count()) / (contact_sq / nc));
}

std::vector<int> particle_contact_numbers(const World& w) {
  std::vector<int> degree(w.body_count(), 0);
  // contacts are sorted by (sub_a, sub_b) with sub-spheres numbered body by body, so the
  // sub-sphere pairs of one body pair need not be adjacent: mark pairs per lower body
  uint32_t last_a = UINT32_MAX, last_b = UINT32_MAX;
  std::vector<uint32_t> seen_with;  // bodies already counted for the current lower body
  uint32_t current = UINT32_MAX;
  for (const Contact& c : w.pairs) {
    if (!c.touching) continue;
    const uint32_t a = w.sub_body[c.sub_a], b = w.sub_body[c.sub_b];
    if (a != current) {
      current = a;
      seen_with.clear();
    }
    if (a == last_a && b == last_b) continue;
    bool counted = false;
    for (uint32_t x : seen_with) counted = counted || x == b;
    last_a = a, last_b = b;
    if (counted) continue;
    seen_with.push_back(b);
    ++degree[a], ++degree[b];
  }
  return degree;
}

std::optional<double> mechanical_coordination(const std::vector<double>& contacts) {
  double sum = 0;
  long n0 = 0, n1 = 0;
  for (double c : contacts) {
    sum += c;
    n0 += c == 0;
    n1 += c == 1;
  }
  const long denom = static_cast<long>(contacts.size()) - n0 - n1;
  if (denom <= 0) return std::nullopt;
  return (sum - n1) / denom;
}

double mechanical_coordination_number(const World& w) {
  const std::vector<int> degree = particle_contact_numbers(w);
  return mechanical_coordination(std::vector<double>(degree.begin(), degree.end())).value_or(0.0);
}

double mean_normal_stiffness(const World& w) {
  double sum = 0, first = 0;
  long n = 0;
  bool uniform = true;  // every contact of one stiffness (one linear material): that stiffness, exactly
  w.for_each_touching([&](const TouchingContact& c) {
    if (c.other < 0) return;  // a wall's stiffness is the wall material's, not the packing's
    const ContactParams& p = w.pair_params[c.record.params];
    const double k = p.model == ContactModel::linear ? p.kn : hertz_stiffness(p, c.eff_radius, c.record.overlap).sn;
    if (n == 0) first = k;
    uniform = uniform && k == first;
    sum += k;
    ++n;
  });
  if (n == 0) return 0.0;
  return uniform ? first : sum / n;
}

}  // namespace granlab
