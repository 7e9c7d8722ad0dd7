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
  // the force acts on c.body; a pair's other body feels its opposite at the same point
  w.for_each_touching([&](const TouchingContact& c) {
    add_contact(w, c.body, c.load.force, c.load.point, out.sigma, out.moment);
    out.moment[c.body] += c.couple;
    if (c.other >= 0) {
      add_contact(w, static_cast<uint32_t>(c.other), -c.load.force, c.load.point, out.sigma, out.moment);
      out.moment[c.other] -= c.couple;
    }
  });
  for (const PointLoad& l : w.point_loads) add_contact(w, l.body, l.force, l.point, out.sigma, out.moment);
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
