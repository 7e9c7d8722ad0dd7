// analysis/band.cpp -- shear-band detection; the algorithm is described in band.hpp.
#include "band.hpp"

#include "../engine/random.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace granlab {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// Normalised ranks in [0, 1] (ties broken by index, so the result is deterministic).
std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<size_t> order(v.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> u(v.size(), 0.0);
  const double scale = v.size() > 1 ? 1.0 / static_cast<double>(v.size() - 1) : 0.0;
  for (size_t r = 0; r < order.size(); ++r) u[order[r]] = static_cast<double>(r) * scale;
  return u;
}

// The ranks less their mean at each height along `axis` (bins of 1 d50; band.hpp,
// step 1), plus the overall mean: what is left is the part of the field that a
// structure depending on height alone does not explain.
std::vector<double> without_height_profile(const std::vector<double>& u, const std::vector<Vec3>& x, int axis,
                                           double d50, bool remove) {
  if (!remove) return u;
  double lo = INFINITY;
  for (const Vec3& p : x) lo = std::min(lo, p[axis]);
  std::vector<int> bin(u.size());
  int nb = 0;
  for (size_t i = 0; i < u.size(); ++i) {
    bin[i] = static_cast<int>((x[i][axis] - lo) / d50);
    nb = std::max(nb, bin[i] + 1);
  }
  std::vector<double> sum(nb, 0.0);
  std::vector<long> count(nb, 0);
  double total = 0;
  for (size_t i = 0; i < u.size(); ++i) sum[bin[i]] += u[i], ++count[bin[i]], total += u[i];
  const double mean = total / static_cast<double>(u.size());
  std::vector<double> r(u.size());
  for (size_t i = 0; i < u.size(); ++i) r[i] = u[i] - sum[bin[i]] / count[bin[i]] + mean;
  return r;
}

// One exhaustive slab search over the given normals (see band.hpp, step 2), for several
// rank fields at once (the data and its permutations share the projections). Parallel
// over normals; the best slab of each field is the one of largest eta2, ties going to
// the earlier normal, so the result does not depend on the thread count.
struct SlabSearch {
  const std::vector<Vec3>& x;
  const std::vector<char>& use;  // particles taking part
  double bin;                    // m
  int k_min, k_max;              // slab thickness in bins
  double min_side;               // least share of particles on each side

  struct Best {
    Band band;
    long normal_index = -1;
    void take(const Band& b, long index) {
      if (b.eta2 > band.eta2 || (b.eta2 == band.eta2 && index < normal_index && b.eta2 > 0))
        band = b, normal_index = index;
    }
  };

  std::vector<Band> best(const std::vector<Vec3>& normals, const std::vector<const std::vector<double>*>& fields) const {
    const size_t nf = fields.size();
    std::vector<Band> result(nf);
    long n = 0;
    double sum = 0, sum2 = 0;  // the same for every field: they are permutations
    for (size_t i = 0; i < x.size(); ++i)
      if (use[i]) ++n, sum += (*fields[0])[i], sum2 += (*fields[0])[i] * (*fields[0])[i];
    if (n < 4) return result;
    const double mean = sum / n;
    const double ss = sum2 - n * mean * mean;
    if (!(ss > 0)) return result;
    const long side = std::max(1L, static_cast<long>(std::ceil(min_side * n)));
    std::vector<Best> overall(nf);
#pragma omp parallel
    {
      std::vector<Best> mine(nf);
      std::vector<int> bin_of(x.size());
      std::vector<long> count;
      std::vector<double> total;
#pragma omp for schedule(static)
      for (long q = 0; q < static_cast<long>(normals.size()); ++q) {
        const Vec3& normal = normals[q];
        double lo = INFINITY, hi = -INFINITY;
        for (size_t i = 0; i < x.size(); ++i)
          if (use[i]) {
            const double s = normal.dot(x[i]);
            lo = std::min(lo, s);
            hi = std::max(hi, s);
          }
        const int nb = static_cast<int>((hi - lo) / bin) + 1;
        for (size_t i = 0; i < x.size(); ++i)
          if (use[i]) bin_of[i] = std::min(nb - 1, static_cast<int>((normal.dot(x[i]) - lo) / bin));
        count.assign(nb + 1, 0);
        for (size_t i = 0; i < x.size(); ++i)
          if (use[i]) count[bin_of[i] + 1] += 1;
        for (int k = 0; k < nb; ++k) count[k + 1] += count[k];
        for (size_t f = 0; f < nf; ++f) {
          const std::vector<double>& u = *fields[f];
          total.assign(nb + 1, 0.0);
          for (size_t i = 0; i < x.size(); ++i)
            if (use[i]) total[bin_of[i] + 1] += u[i];
          for (int k = 0; k < nb; ++k) total[k + 1] += total[k];
          Band b;
          for (int k = k_min; k <= std::min(k_max, nb); ++k)
            for (int start = 0; start + k <= nb; ++start) {
              const long in = count[start + k] - count[start];
              const long out = n - in;
              if (in < side || out < side) continue;
              const double s_in = total[start + k] - total[start];
              const double m_in = s_in / in, m_out = (sum - s_in) / out;
              if (m_in <= m_out) continue;
              const double eta2 = in * static_cast<double>(out) * (m_in - m_out) * (m_in - m_out) / (n * ss);
              if (eta2 > b.eta2) {
                b.eta2 = eta2;
                b.offset = lo + (start + 0.5 * k) * bin;
                b.thickness = k * bin;
                b.inside = in;
              }
            }
          b.normal = normal;
          mine[f].take(b, q);
        }
      }
#pragma omp critical
      for (size_t f = 0; f < nf; ++f) overall[f].take(mine[f].band, mine[f].normal_index);
    }
    for (size_t f = 0; f < nf; ++f) result[f] = overall[f].band;
    return result;
  }
};

// Band-line normals of a view: the line leans at alpha from the horizontal axis.
Vec3 view_normal(int h, int v, double alpha_deg) {
  const double a = alpha_deg / kDeg;
  Vec3 n = Vec3::Zero();
  n[h] = -std::sin(a);
  n[v] = std::cos(a);
  return n;
}

double line_direction_deg(const Vec3& normal, int h, int v) {
  // the line is perpendicular to the normal in the view plane: t = (n_v, -n_h)
  double a = std::atan2(-normal[h], normal[v]) * kDeg;
  a = std::fmod(a + 360.0, 180.0);
  return a;
}

std::vector<Vec3> fibonacci_half_sphere(int n) {
  std::vector<Vec3> out;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < n; ++k) {
    const double z = (k + 0.5) / n;  // upper half sphere about X1
    const double r = std::sqrt(1 - z * z);
    out.emplace_back(z, r * std::cos(golden * k), r * std::sin(golden * k));
  }
  return out;
}

// Normals within a cone of half-angle `spread` deg around n, on a step-deg grid.
std::vector<Vec3> normals_around(const Vec3& n, double spread, double step) {
  const Vec3 helper = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 p = n.cross(helper).normalized(), q = n.cross(p);
  std::vector<Vec3> out;
  const int m = static_cast<int>(std::round(spread / step));
  for (int i = -m; i <= m; ++i)
    for (int j = -m; j <= m; ++j)
      out.push_back((n + std::tan(i * step / kDeg) * p + std::tan(j * step / kDeg) * q).normalized());
  return out;
}

// The interquartile mean (the mean of the middle half): robust to the few grains that
// spin far more than the rest, and steadier than the median where the rotations are
// split between grains that turn and grains that do not, as inside a band.
double midmean(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t q = v.size() / 4;
  double sum = 0;
  for (size_t k = q; k < v.size() - q; ++k) sum += v[k];
  return sum / static_cast<double>(v.size() - 2 * q);
}

// The full width at half maximum of the profile of w across band b (band.hpp, step 6),
// over the particles in `use`; 0 when the profile has no readable peak.
double profile_width(const std::vector<Vec3>& x, const std::vector<double>& w, const std::vector<char>& use, const Band& b,
                     double d50) {
  const double bin = 0.5 * d50;
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < x.size(); ++i)
    if (use[i]) {
      const double s = b.normal.dot(x[i]) - b.offset;
      lo = std::min(lo, s), hi = std::max(hi, s);
    }
  if (!(hi > lo)) return 0;
  const int nb = static_cast<int>((hi - lo) / bin) + 1;
  std::vector<std::vector<double>> in_bin(nb);
  for (size_t i = 0; i < x.size(); ++i)
    if (use[i]) in_bin[std::min(nb - 1, static_cast<int>((b.normal.dot(x[i]) - b.offset - lo) / bin))].push_back(w[i]);
  constexpr size_t kLeast = 5;  // a mean of fewer particles is noise
  std::vector<double> s, y, weight;  // bin centres, midmeans, particles (their variance goes as 1/n)
  for (int k = 0; k < nb; ++k)
    if (in_bin[k].size() >= kLeast) {
      s.push_back(lo + (k + 0.5) * bin);
      y.push_back(midmean(in_bin[k]));
      weight.push_back(static_cast<double>(in_bin[k].size()));
    }
  if (s.size() < 6) return 0;
  // the profile bg + A exp(-|(s - c) / a|^p), fitted by weighted least squares on a grid
  // of shapes p (Gaussian to nearly sharp-edged), centres c in the slab and widths a,
  // with bg and A in closed form for each
  double best = INFINITY, width = 0;
  std::vector<double> g(s.size());
  const double half_slab = 0.5 * b.thickness;
  for (double p : {2.0, 3.0, 4.0, 6.0, 10.0, 20.0}) {
    const double to_fwhm = 2 * std::pow(std::numbers::ln2, 1 / p);
    for (double c = -half_slab; c <= half_slab + 1e-12; c += 0.25 * d50)
      for (double fwhm = 1.0 * d50; fwhm <= 2 * b.thickness + 1e-12; fwhm += 0.1 * d50) {
        const double a = fwhm / to_fwhm;
        double sw = 0, sg = 0, sy = 0, sgg = 0, sgy = 0, syy = 0;
        for (size_t k = 0; k < s.size(); ++k) {
          const double u = std::abs(s[k] - c) / a;
          g[k] = u > 6 ? 0.0 : std::exp(-std::pow(u, p));
          const double wk = weight[k];
          sw += wk, sg += wk * g[k], sy += wk * y[k], sgg += wk * g[k] * g[k], sgy += wk * g[k] * y[k];
          syy += wk * y[k] * y[k];
        }
        const double det = sw * sgg - sg * sg;
        if (!(det > 0)) continue;
        const double amp = (sw * sgy - sg * sy) / det, bg = (sy - amp * sg) / sw;
        if (!(amp > 0)) continue;
        // the weighted residual sum of squares of that fit
        const double rss = syy - 2 * (bg * sy + amp * sgy) + bg * bg * sw + 2 * bg * amp * sg + amp * amp * sgg;
        if (rss < best) best = rss, width = fwhm;
      }
  }
  return width;
}

struct Detector {
  const RotationField& f;
  const BandOptions& opt;
  double d50;

  // The slab search at a bin of `step` d50 over the particles in `use`.
  SlabSearch slab_search(const std::vector<char>& use, double step) const {
    return {f.position, use, step * d50, std::max(1, static_cast<int>(std::round(opt.min_thickness_d50 / step))),
            static_cast<int>(std::round(opt.max_thickness_d50 / step)), opt.min_side_fraction};
  }

  // The best slab's line inclination on the coarse ring alone (no null, no refinement),
  // for the half-samples of the angle's spread (band.hpp, step 5).
  double coarse_inclination(const std::vector<double>& u, const std::vector<char>& use, const std::vector<Vec3>& coarse,
                            int h, int v) const {
    const Band b = slab_search(use, 0.5).best(coarse, {&u})[0];
    const double a = line_direction_deg(b.normal, h, v);
    return std::min(a, 180.0 - a);
  }

  // coarse search, its null, then the refinement
  // h, v: the view's axes (is_view), for the refinement of the line direction
  Band find(const std::vector<double>& u, const std::vector<char>& use, const std::vector<Vec3>& coarse,
            bool is_view, int h, int v, uint64_t seed) const {
    const SlabSearch search = slab_search(use, 0.5);  // bins of 0.5 d50

    // the data and, for the null, its ranks permuted among the particles taking part
    std::vector<size_t> taking;
    for (size_t i = 0; i < use.size(); ++i)
      if (use[i]) taking.push_back(i);
    const int perms = is_view ? opt.permutations : opt.permutations_3d;
    std::vector<std::vector<double>> shuffled(perms, u);
    Rng state(seed);
    std::vector<const std::vector<double>*> fields{&u};
    for (int p = 0; p < perms; ++p) {
      if (p > 0) shuffled[p] = shuffled[p - 1];
      for (size_t k = taking.size(); k > 1; --k) {
        const size_t j = state.next() % k;
        std::swap(shuffled[p][taking[k - 1]], shuffled[p][taking[j]]);
      }
      fields.push_back(&shuffled[p]);
    }
    const std::vector<Band> found = search.best(coarse, fields);
    Band b = found[0];
    if (b.eta2 <= 0) return b;
    if (perms > 0) {
      double null_sum = 0, null_sum2 = 0;
      for (int p = 1; p <= perms; ++p) null_sum += found[p].eta2, null_sum2 += found[p].eta2 * found[p].eta2;
      const double mean = null_sum / perms;
      const double var = std::max(0.0, null_sum2 / perms - mean * mean);
      b.null_eta2 = mean;
      b.z = (b.eta2 - mean) / std::max(std::sqrt(var), 1e-12);
    }

    // refinement around the coarse optimum
    std::vector<Vec3> fine;
    if (is_view) {
      const double a0 = line_direction_deg(b.normal, h, v);
      for (int k = -10; k <= 10; ++k) fine.push_back(view_normal(h, v, a0 + 0.1 * k));
    } else {
      fine = normals_around(b.normal, 3.0, 0.5);
    }
    const SlabSearch refine = slab_search(use, 0.1);  // bins of 0.1 d50
    const Band r = refine.best(fine, {&u})[0];
    if (r.eta2 > b.eta2) {
      const double null_eta2 = b.null_eta2, z = b.z;
      b = r;
      b.null_eta2 = null_eta2;
      b.z = z;
    }
    b.thickness_d50 = b.thickness / d50;
    b.confidence = std::max(0.0, (b.eta2 - b.null_eta2) / (1 - b.null_eta2));
    b.significant = b.z >= opt.min_z;
    b.detected = b.significant && b.confidence >= opt.min_confidence;
    if (b.normal[0] < 0 || (b.normal[0] == 0 && b.normal[1] + b.normal[2] < 0)) {
      b.normal = -b.normal;
      b.offset = -b.offset;
    }
    return b;
  }
};

}  // namespace

double median_diameter(const std::vector<double>& d) {
  if (d.empty()) throw std::invalid_argument("median_diameter: no particles");
  std::vector<double> s = d;
  std::sort(s.begin(), s.end());
  double total = 0;
  for (double x : s) total += x * x * x;
  double acc = 0;
  for (double x : s) {
    acc += x * x * x;
    if (acc >= 0.5 * total) return x;
  }
  return s.back();
}

const Band* BandReport::chosen() const {
  if (views[1].best.detected) return &views[1].best;
  if (plane.detected) return &plane;
  return nullptr;
}

BandReport detect_bands(const RotationField& f, const BandOptions& opt) {
  const size_t n = f.position.size();
  if (n < 10) throw std::invalid_argument("detect_bands: fewer than 10 particles");
  if (f.rotation.size() != n || f.diameter.size() != n)
    throw std::invalid_argument("detect_bands: positions, rotations and diameters differ in number");
  BandReport rep;
  rep.d50 = median_diameter(f.diameter);
  const Detector det{f, opt, rep.d50};
  const std::vector<char> all(n, 1);
  // the last bar of detection (band.hpp, step 3): the band's grains rotate
  auto judge = [&](Band& b, const std::vector<double>& w, const std::vector<char>& use, int axis) {
    double si = 0, so = 0;
    long ni = 0, no = 0;
    for (size_t i = 0; i < n; ++i) {
      if (!use[i]) continue;
      if (b.contains(f.position[i])) si += w[i], ++ni;
      else so += w[i], ++no;
    }
    b.rotation_ratio = ni > 0 && no > 0 && so > 0 ? (si / ni) / (so / no) : 0.0;
    b.detected = b.detected && b.rotation_ratio >= opt.min_rotation_ratio;
    if (b.eta2 > 0) {
      // the profile of the rotation along the band's mean spin (about the view's normal
      // in a view, with the band's sense), signed, so that the spin-free grains' noise
      // averages out instead of adding to the magnitude
      Vec3 mean = Vec3::Zero();
      for (size_t i = 0; i < n; ++i)
        if (use[i] && b.contains(f.position[i])) mean += f.rotation[i];
      Vec3 along = Vec3::Zero();
      if (axis >= 0) along[axis] = mean[axis] < 0 ? -1.0 : 1.0;
      else if (mean.norm() > 0) along = mean.normalized();
      std::vector<double> spin(n);
      for (size_t i = 0; i < n; ++i) spin[i] = f.rotation[i].dot(along);
      b.width = profile_width(f.position, spin, use, b, rep.d50);
      b.width_d50 = b.width / rep.d50;
    }
  };

  const int axes[3][3] = {{1, 0, 2}, {2, 0, 1}, {2, 1, 0}};  // horizontal, vertical, normal
  const char* names[3] = {"X1-X2", "X1-X3", "X2-X3"};
  for (int k = 0; k < 3; ++k) {
    ViewBands& vb = rep.views[k];
    vb.name = names[k];
    vb.horizontal = axes[k][0];
    vb.vertical = axes[k][1];
    vb.normal_axis = axes[k][2];
    std::vector<double> w(n);
    for (size_t i = 0; i < n; ++i) w[i] = std::abs(f.rotation[i][vb.normal_axis]);
    const std::vector<double> u = without_height_profile(ranks(w), f.position, vb.vertical, rep.d50, opt.remove_height_profile);
    std::vector<Vec3> coarse;
    for (int a = 0; a < 180; ++a) coarse.push_back(view_normal(vb.horizontal, vb.vertical, a));
    auto finish = [&](Band& b) {
      b.direction_deg = line_direction_deg(b.normal, vb.horizontal, vb.vertical);
      b.inclination_deg = std::min(b.direction_deg, 180.0 - b.direction_deg);
    };
    vb.best = det.find(u, all, coarse, true, vb.horizontal, vb.vertical, opt.seed + k);
    finish(vb.best);
    judge(vb.best, w, all, vb.normal_axis);
    if (vb.best.significant && opt.half_samples > 1) {
      // the angle's spread: the same search on random halves of the particles
      std::vector<double> incl;
      Rng state(opt.seed + 1000 + k);
      std::vector<size_t> order(n);
      for (int r = 0; r < opt.half_samples; ++r) {
        for (size_t i = 0; i < n; ++i) order[i] = i;
        std::vector<char> half(n, 0);
        for (size_t m = 0; m < n / 2; ++m) {
          const size_t j = m + state.next() % (n - m);
          std::swap(order[m], order[j]);
          half[order[m]] = 1;
        }
        incl.push_back(det.coarse_inclination(u, half, coarse, vb.horizontal, vb.vertical));
      }
      std::sort(incl.begin(), incl.end());
      const size_t cut = incl.size() / 20;  // 5 % off each end
      vb.best.inclination_range = {incl[cut], incl[incl.size() - 1 - cut]};
      vb.best.has_range = true;
    }
    if (!vb.best.detected) continue;
    std::vector<char> outside(n);
    for (size_t i = 0; i < n; ++i) outside[i] = !vb.best.contains(f.position[i]);
    Band second = det.find(u, outside, coarse, true, vb.horizontal, vb.vertical, opt.seed + 10 + k);
    finish(second);
    judge(second, w, outside, vb.normal_axis);
    double apart = std::abs(second.direction_deg - vb.best.direction_deg);
    apart = std::min(apart, 180.0 - apart);
    if (second.detected && apart > 20.0) {
      vb.second = second;
      const bool opposite = (vb.best.direction_deg < 90.0) != (second.direction_deg < 90.0);
      vb.conjugate = opposite && std::abs(vb.best.inclination_deg - second.inclination_deg) < 15.0;
    }
  }

  std::vector<double> w(n);
  for (size_t i = 0; i < n; ++i) w[i] = f.rotation[i].norm();
  rep.plane = det.find(without_height_profile(ranks(w), f.position, 0, rep.d50, opt.remove_height_profile), all,
                       fibonacci_half_sphere(opt.directions_3d), false, 0, 0, opt.seed + 100);
  judge(rep.plane, w, all, -1);
  rep.plane.inclination_deg = std::acos(std::min(1.0, std::abs(rep.plane.normal[0]))) * kDeg;

  const bool x13 = rep.views[1].best.detected;
  const bool others = rep.views[0].best.detected || rep.views[2].best.detected;
  rep.pattern = x13 ? (others ? "pyramid" : "prism") : (others ? "other" : "none");
  Vec3 lo = f.position.front(), hi = lo;
  for (const Vec3& x : f.position) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  for (int a = 0; a < 3; ++a) rep.extent_d50[a] = (hi[a] - lo[a]) / rep.d50 + 1;
  if (x13) {
    const Band& b = rep.views[1].best;
    rep.pattern_testable = rep.extent_d50[1] >= (b.width_d50 > 0 ? b.width_d50 : b.thickness_d50);
  }
  return rep;
}

TheoryAngles band_theory_angles(double phi_deg, double psi_deg) {
  return {45.0 + 0.5 * phi_deg, 45.0 + 0.5 * psi_deg, 45.0 + 0.25 * (phi_deg + psi_deg)};
}

}  // namespace granlab
