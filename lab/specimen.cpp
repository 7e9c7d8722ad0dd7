#include "specimen.hpp"

#include "../analysis/macro.hpp"
#include "../clumps/scale.hpp"
#include "loose_specimen.hpp"

#include <algorithm>

namespace granlab {

namespace {

// The loose lattice draws its orientations from a stream of its own, apart from the
// grain sizes and shapes (the number is any odd offset; it fixes the specimens of every
// recorded result).
constexpr uint64_t kLatticeSeedOffset = 7919;
// Bins per segment of the grading in which sizes are drawn.
constexpr int kGradingBins = 64;

// Grain sizes: the grading is percent finer BY MASS (a sieve curve); sizes are drawn by
// number, n(d) proportional to the mass density over d^3, on a fine grid of each segment.
class GradingSampler {
 public:
  explicit GradingSampler(const std::vector<std::pair<double, double>>& g) {
    for (size_t s = 0; s + 1 < g.size(); ++s) {
      const double d0 = g[s].first, d1 = g[s + 1].first;
      const double mass = (g[s + 1].second - g[s].second) / 100;
      const int k = kGradingBins;
      for (int i = 0; i < k; ++i) {
        const double d = d0 + (i + 0.5) * (d1 - d0) / k;
        sizes_.push_back(d);
        widths_.push_back((d1 - d0) / k);
        weights_.push_back(mass / k / (d * d * d));
      }
    }
    double total = 0;
    for (double& w : weights_) total += w;
    double acc = 0;
    for (double w : weights_) cdf_.push_back(acc += w / total);
    for (size_t s = 0; s + 1 < g.size(); ++s)
      if (g[s].second <= 50 && g[s + 1].second >= 50 && g[s + 1].second > g[s].second) {
        d50_ = g[s].first + (50 - g[s].second) / (g[s + 1].second - g[s].second) * (g[s + 1].first - g[s].first);
        break;
      }
  }
  double draw(Rng& rng) const {
    const double u = rng.uniform();
    const size_t i = std::lower_bound(cdf_.begin(), cdf_.end(), u) - cdf_.begin();
    const size_t j = std::min(i, sizes_.size() - 1);
    return sizes_[j] + (rng.uniform() - 0.5) * widths_[j];  // uniform within the bin
  }
  double d50() const { return d50_; }

 private:
  std::vector<double> sizes_, widths_, weights_, cdf_;
  double d50_ = 0;
};

}  // namespace

Specimen Specimen::copy() const {
  Specimen c;
  c.world = std::make_unique<World>(*world);
  c.box = box;
  c.d50 = d50;
  c.solid_volume = solid_volume;
  return c;
}

Specimen build_specimen(const RunDef& def) {
  const SpecimenDef& s = def.specimen;
  if (s.templates.empty() || s.grading.size() < 2 || s.particles < 1)
    throw std::invalid_argument("the specimen needs particles, a template and a grading of two points or more");
  std::vector<TemplateShare> mix = s.mix;
  if (mix.empty()) mix.push_back({s.templates.front().first, 1.0});
  Specimen sp;
  sp.world = std::make_unique<World>();
  World& w = *sp.world;
  const int mat = w.add_material(def.material);
  const int wall = w.add_material(def.walls());
  Rng rng(s.seed);
  const GradingSampler grading(s.grading);
  sp.d50 = grading.d50();
  LooseSpecimenDef loose;
  loose.bodies = s.particles;
  loose.material = mat;
  loose.wall_material = wall;
  loose.spacing_factor = s.spacing;
  loose.aspect = s.aspect;
  loose.seed = s.seed + kLatticeSeedOffset;
  for (int i = 0; i < s.particles; ++i) {
    double u = rng.uniform(), acc = 0;
    size_t pick = mix.size() - 1;
    for (size_t k = 0; k < mix.size(); ++k)
      if (u < (acc += mix[k].fraction)) {
        pick = k;
        break;
      }
    const ClumpTemplate* shape = nullptr;
    for (const auto& [name, t] : s.templates)
      if (name == mix[pick].name) shape = &t;
    if (!shape) throw std::invalid_argument("the mix names a template the specimen does not have: " + mix[pick].name);
    const double d = grading.draw(rng);
    loose.body_templates.push_back(
        w.add_template(scale_template(*shape, d / shape->equivalent_diameter, shape->name)));
  }
  add_loose_specimen(w, loose);
  w.settings.damping = def.damping.model;
  w.settings.damping_coefficient = def.damping.coefficient;
  w.settings.dt = def.time_step.resolve(w.critical_time_step(1.0));
  w.finalize();
  sp.box = find_wall_box(w);
  sp.solid_volume = solid_volume(w);
  return sp;
}

}  // namespace granlab
