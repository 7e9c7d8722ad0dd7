#include "clump_template.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace granlab {

namespace {

bool spheres_overlap(const std::vector<SubSphere>& s) {
  for (size_t i = 0; i < s.size(); ++i)
    for (size_t j = i + 1; j < s.size(); ++j)
      if ((s[i].center - s[j].center).norm() < s[i].radius + s[j].radius) return true;
  return false;
}

UnionMoments separate_sphere_moments(const std::vector<SubSphere>& spheres) {
  UnionMoments m;
  for (const SubSphere& s : spheres) {
    const double v = 4.0 / 3.0 * std::numbers::pi * s.radius * s.radius * s.radius;
    m.volume += v;
    m.first += v * s.center;
    // integral of x x^T over a ball about its own centre is (V r^2 / 5) I
    m.second += v * (s.radius * s.radius / 5.0 * Mat3::Identity() + s.center * s.center.transpose());
  }
  return m;
}

}  // namespace

UnionMoments integrate_sphere_union(const std::vector<SubSphere>& spheres, int resolution) {
  if (!spheres_overlap(spheres)) return separate_sphere_moments(spheres);

  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const SubSphere& s : spheres) {
    lo = lo.cwiseMin(s.center - Vec3::Constant(s.radius));
    hi = hi.cwiseMax(s.center + Vec3::Constant(s.radius));
  }
  const double hy = (hi.y() - lo.y()) / resolution;
  const double hz = (hi.z() - lo.z()) / resolution;
  const double dA = hy * hz;

  // Sums over lines of the exact chord integrals of 1, x, x^2 (with y, z weights).
  double v = 0, sx = 0, sxx = 0, sy = 0, sz = 0, syy = 0, szz = 0, syz = 0, sxy = 0, sxz = 0;
  std::vector<std::pair<double, double>> chords;
  chords.reserve(spheres.size());
  for (int iy = 0; iy < resolution; ++iy) {
    const double y = lo.y() + (iy + 0.5) * hy;
    for (int iz = 0; iz < resolution; ++iz) {
      const double z = lo.z() + (iz + 0.5) * hz;
      chords.clear();
      for (const SubSphere& s : spheres) {
        const double dy = y - s.center.y(), dz = z - s.center.z();
        const double h2 = s.radius * s.radius - dy * dy - dz * dz;
        if (h2 > 0) {
          const double h = std::sqrt(h2);
          chords.emplace_back(s.center.x() - h, s.center.x() + h);
        }
      }
      if (chords.empty()) continue;
      std::sort(chords.begin(), chords.end());
      double len = 0, ix = 0, ixx = 0;
      double a = chords[0].first, b = chords[0].second;
      auto close = [&](double a0, double b0) {
        len += b0 - a0;
        ix += (b0 * b0 - a0 * a0) / 2;
        ixx += (b0 * b0 * b0 - a0 * a0 * a0) / 3;
      };
      for (size_t k = 1; k < chords.size(); ++k) {
        if (chords[k].first > b) {
          close(a, b);
          a = chords[k].first;
          b = chords[k].second;
        } else {
          b = std::max(b, chords[k].second);
        }
      }
      close(a, b);
      v += len;
      sx += ix;
      sxx += ixx;
      sy += y * len;
      sz += z * len;
      syy += y * y * len;
      szz += z * z * len;
      syz += y * z * len;
      sxy += y * ix;
      sxz += z * ix;
    }
  }
  UnionMoments m;
  m.volume = v * dA;
  m.first = Vec3(sx, sy, sz) * dA;
  m.second << sxx, sxy, sxz, sxy, syy, syz, sxz, syz, szz;
  m.second *= dA;
  return m;
}

Mat3 central_inertia(const UnionMoments& m) {
  const Vec3 c = m.first / m.volume;
  const Mat3 s = m.second - m.volume * c * c.transpose();
  return s.trace() * Mat3::Identity() - s;
}

ClumpTemplate make_clump_template(std::string name, const std::vector<SubSphere>& spheres,
                                  int resolution) {
  if (spheres.empty()) throw std::invalid_argument("a clump template needs at least one sphere");
  for (const SubSphere& s : spheres)
    if (!(s.radius > 0) || !s.center.allFinite())
      throw std::invalid_argument("a sub-sphere needs a finite centre and a positive radius");

  ClumpTemplate t;
  t.name = std::move(name);
  const UnionMoments m = integrate_sphere_union(spheres, resolution);
  t.volume = m.volume;
  t.input_centroid = m.first / m.volume;
  const Mat3 inertia = central_inertia(m);

  Eigen::SelfAdjointEigenSolver<Mat3> eig(inertia);
  Mat3 axes = eig.eigenvectors();
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  t.input_rotation = axes;
  t.inertia_per_density = eig.eigenvalues();
  if (spheres.size() == 1) {
    // exact, and the body frame of a sphere is the input frame
    t.input_rotation = Mat3::Identity();
    const double r = spheres[0].radius;
    t.inertia_per_density = Vec3::Constant(0.4 * m.volume * r * r);
  }

  t.spheres.reserve(spheres.size());
  for (const SubSphere& s : spheres) {
    const Vec3 body = t.input_rotation.transpose() * (s.center - t.input_centroid);
    t.spheres.push_back({body, s.radius});
    t.bounding_radius = std::max(t.bounding_radius, body.norm() + s.radius);
  }
  t.equivalent_diameter = std::cbrt(6.0 * t.volume / std::numbers::pi);
  return t;
}

}  // namespace granlab
