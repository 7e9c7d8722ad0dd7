// analysis/stress.cpp -- see stress.hpp.
#include "stress.hpp"

namespace granlab {
namespace {

// f^c (x^c - x^p)^T and its moment, added to particle p
void add_contact(const World& w, uint32_t p, const Vec3& f, const Vec3& point, std::vector<Mat3>& s,
                 std::vector<Vec3>& m) {
  const Vec3 arm = point - w.position[p];
  s[p] -= f * arm.transpose();
  m[p] += arm.cross(f);
}

}  // namespace

ParticleStress particle_stresses(const World& w) {
  const int n = w.body_count();
  ParticleStress out;
  out.sigma.assign(n, Mat3::Zero());
  out.moment.assign(n, Vec3::Zero());
  for (size_t k = 0; k < w.contacts.size(); ++k) {
    const Contact& c = w.contacts[k];
    if (!c.touching) continue;
    const ContactLoad& l = w.loads[k];
    // l.force acts on side B; side A feels its opposite at the same point
    add_contact(w, w.sub_body[c.sub_b], l.force, l.point, out.sigma, out.moment);
    add_contact(w, w.sub_body[c.sub_a], -l.force, l.point, out.sigma, out.moment);
  }
  for (size_t k = 0; k < w.wall_contacts.size(); ++k) {
    const Contact& c = w.wall_contacts[k];
    if (!c.touching) continue;
    add_contact(w, w.sub_body[c.sub_a], w.wall_loads[k].force, w.wall_loads[k].point, out.sigma, out.moment);
  }
  for (const PointLoad& l : w.point_loads) add_contact(w, l.body, l.force, l.point, out.sigma, out.moment);
  if (w.rolling_resistance()) {
    for (size_t k = 0; k < w.contacts.size(); ++k) {
      const Contact& c = w.contacts[k];
      out.moment[w.sub_body[c.sub_b]] += w.couples[k];
      out.moment[w.sub_body[c.sub_a]] -= w.couples[k];
    }
    for (size_t k = 0; k < w.wall_contacts.size(); ++k) out.moment[w.sub_body[w.wall_contacts[k].sub_a]] += w.wall_couples[k];
  }
  for (int p = 0; p < n; ++p) out.sigma[p] /= w.templates[w.body_template[p]].volume;
  return out;
}

Mat3 love_weber_stress(const World& w, double volume) {
  const ParticleStress ps = particle_stresses(w);
  Mat3 s = Mat3::Zero();
  for (int p = 0; p < w.body_count(); ++p) s += ps.sigma[p] * w.templates[w.body_template[p]].volume;
  return s / volume;
}

Vec3 antisymmetric_axial(const Mat3& s) {
  return Vec3(0.5 * (s(2, 1) - s(1, 2)), 0.5 * (s(0, 2) - s(2, 0)), 0.5 * (s(1, 0) - s(0, 1)));
}

}  // namespace granlab
