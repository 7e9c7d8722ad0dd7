#include "run_config.hpp"

#include "scene.hpp"

#include <unistd.h>

#include <cmath>
#include <sstream>

namespace granlab {

namespace {

SpecimenDef read_specimen(const JsonNode& n) {
  n.allow_only({"particles", "templates", "mix", "grading", "spacing", "aspect", "seed"});
  SpecimenDef s;
  s.particles = static_cast<int>(n.integer("particles", s.particles, 0, (1L << 24) - 16));
  if (!n.has("particles")) throw ConfigError(n.child_path("particles"), "required key is missing");
  if (s.particles < 1) throw ConfigError(n.child_path("particles"), "expected at least one particle");
  const JsonNode t = n.at("templates");
  t.expect_object();
  if (t.json().empty()) t.fail("expected at least one template");
  for (auto it = t.json().begin(); it != t.json().end(); ++it)
    s.templates.emplace_back(it.key(), read_template(JsonNode(it.value(), t.child_path(it.key())), it.key()));
  {
    // the world's arrays take under 1 KiB per sub-sphere with its contacts on a dense
    // packing (benchmarks/RESULTS.md); 1.5 KiB for clumps' extra contacts, against this
    // machine's memory, before anything is allocated
    size_t spheres = 1;
    for (const auto& [name, tp] : s.templates) spheres = std::max(spheres, tp.spheres.size());
    const double need = 1536.0 * static_cast<double>(spheres) * s.particles;
    const double have = static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGE_SIZE));
    if (have > 0 && need > 0.8 * have) {
      std::ostringstream msg;
      msg.precision(3);
      msg << "about " << need / (1 << 30) << " GiB for " << s.particles << " particles of up to " << spheres
          << " sub-spheres: more than this machine's " << have / (1 << 30) << " GiB allows";
      throw ConfigError(n.child_path("particles"), msg.str());
    }
  }
  if (n.has("mix")) {
    const JsonNode mix = n.at("mix");
    const size_t m = mix.expect_array();
    if (m == 0) mix.fail("expected at least one entry");
    double total = 0;
    for (size_t i = 0; i < m; ++i) {
      const JsonNode e = mix.at(i);
      e.allow_only({"template", "fraction"});
      TemplateShare share{e.string("template"), e.number_in("fraction", 1.0, 0, 1, true)};
      bool known = false;
      for (const auto& [name, tp] : s.templates) known = known || name == share.name;
      if (!known) throw ConfigError(e.child_path("template"), "no template named \"" + share.name + "\" in /specimen/templates");
      total += share.fraction;
      s.mix.push_back(share);
    }
    if (std::abs(total - 1) > 1e-9) mix.fail("the fractions must add up to 1");
  } else if (s.templates.size() != 1) {
    throw ConfigError(n.child_path("mix"), "required when there is more than one template");
  }
  const JsonNode g = n.at("grading");
  const size_t ng = g.expect_array();
  if (ng < 2) g.fail("expected at least two points [d, percent_finer]");
  for (size_t i = 0; i < ng; ++i) {
    const JsonNode p = g.at(i);
    if (p.expect_array() != 2) p.fail("expected [d (m), percent finer]");
    const double d = p.at(size_t{0}).as_number(), f = p.at(size_t{1}).as_number();
    if (!(d > 0)) throw ConfigError(p.child_path(0), "the size must be positive");
    if (f < 0 || f > 100) throw ConfigError(p.child_path(1), "the percent finer must lie in [0, 100]");
    if (i > 0 && !(d > s.grading.back().first)) throw ConfigError(p.child_path(0), "sizes must increase down the table");
    if (i > 0 && f < s.grading.back().second) throw ConfigError(p.child_path(1), "the percent finer must not decrease (the table is not monotone)");
    s.grading.emplace_back(d, f);
  }
  if (s.grading.front().second != 0) throw ConfigError(g.child_path(0) + "/1", "the grading must start at 0 % finer");
  if (s.grading.back().second != 100) throw ConfigError(g.child_path(ng - 1) + "/1", "the grading must end at 100 % finer");
  s.spacing = n.number_in("spacing", s.spacing, 1.0, 10, true);
  s.aspect = n.vec3("aspect", s.aspect);
  for (int a = 0; a < 3; ++a)
    if (!(s.aspect[a] > 0) || !(s.aspect[a] <= 100))
      throw ConfigError(n.child_path("aspect") + "/" + std::to_string(a), "each side ratio must lie in (0, 100]");
  s.seed = static_cast<uint64_t>(n.integer("seed", static_cast<long>(s.seed), 0, 1L << 53));
  return s;
}

RateDef read_rate(const JsonNode& n) {
  RateDef r;
  if (n.has("strain_rate") && n.has("inertial_number"))
    throw ConfigError(n.child_path("inertial_number"), "give either strain_rate or inertial_number, not both");
  if (n.has("strain_rate"))
    r.strain_rate = n.number_in("strain_rate", r.strain_rate, 0, 1e9, true);
  else
    r.inertial_number = n.number_in("inertial_number", r.inertial_number, 0, 1, true);
  return r;
}

double required_stress(const JsonNode& n) {
  if (!n.has("stress")) throw ConfigError(n.child_path("stress"), "required key is missing");
  return n.number_in("stress", 0, 0, 1e12, true);
}

std::optional<double> optional_number(const JsonNode& n, const char* key, double lo, double hi) {
  if (!n.has(key)) return std::nullopt;
  return n.number_in(key, 0, lo, hi);
}

long max_steps(const JsonNode& n, long fallback) { return n.integer("max_steps", fallback, 1, 1L << 50); }

CompactionEnd compaction_end(const JsonNode& n) {
  return n.choice("until", "mean_stress", {"mean_stress", "every_axis"}) == "every_axis" ? CompactionEnd::every_axis
                                                                                         : CompactionEnd::mean_stress;
}

PrepareDef read_prepare(const JsonNode& n) {
  n.allow_only({"type", "void_ratio", "relative_density", "stress", "tolerance", "friction", "trials",
                "strain_rate", "inertial_number", "max_steps", "rolling_friction", "settle", "until", "search"});
  PrepareDef s;
  const bool by_e = n.has("void_ratio"), by_dr = n.has("relative_density");
  if (by_e == by_dr)
    throw ConfigError(n.path(), by_e ? "expected one target, \"void_ratio\" or \"relative_density\", not both"
                                     : "expected a target: \"void_ratio\" (e0) or \"relative_density\" (Dr in [0, 1])");
  if (by_e) s.void_ratio = n.number_in("void_ratio", s.void_ratio, 0, 100, true);
  if (by_dr) s.relative_density = n.number_in("relative_density", 0, 0, 1);
  s.stress = required_stress(n);
  s.tolerance = n.number_in("tolerance", s.tolerance, 0, 1, true);
  if (n.has("friction")) {
    const JsonNode f = n.at("friction");
    if (f.expect_array() != 2) f.fail("expected [lowest, highest] compaction friction");
    s.friction = {f.at(size_t{0}).as_number(), f.at(size_t{1}).as_number()};
    if (!(s.friction->first >= 0 && s.friction->second > s.friction->first)) f.fail("expected 0 <= lowest < highest");
  }
  s.trials = static_cast<int>(n.integer("trials", s.trials, 2, 100));
  s.search = n.choice("search", "bisection", {"bisection", "false_position"}) == "false_position" ? PrepareSearch::false_position
                                                                                                   : PrepareSearch::bisection;
  s.rolling_friction = optional_number(n, "rolling_friction", 0, 10);
  s.until = compaction_end(n);
  if (n.has("settle")) {
    const JsonNode t = n.at("settle");
    t.expect_object();
    t.allow_only({"tolerance", "max_unbalanced"});
    s.settle_tolerance = t.number_in("tolerance", s.settle_tolerance, 0, 1, true);
    s.settle_unbalanced = t.number_in("max_unbalanced", s.settle_unbalanced, 0, 1, true);
  }
  s.rate = read_rate(n);
  s.max_steps = max_steps(n, s.max_steps);
  return s;
}

CompactionDef read_compaction(const JsonNode& n) {
  n.allow_only({"type", "stress", "strain_rate", "inertial_number", "friction", "void_ratio", "max_steps",
                "rolling_friction", "until"});
  CompactionDef s;
  s.stress = required_stress(n);
  s.rate = read_rate(n);
  s.friction = optional_number(n, "friction", 0, 10);
  s.rolling_friction = optional_number(n, "rolling_friction", 0, 10);
  s.until = compaction_end(n);
  if (n.has("void_ratio")) {
    const JsonNode v = n.at("void_ratio");
    if (v.expect_array() != 2) v.fail("expected [lowest, highest]");
    const double lo = v.at(size_t{0}).as_number(), hi = v.at(size_t{1}).as_number();
    if (!(lo > 0 && hi >= lo)) v.fail("expected 0 < lowest <= highest");
    s.void_ratio = {lo, hi};
  }
  s.max_steps = max_steps(n, s.max_steps);
  return s;
}

RelaxationDef read_relaxation(const JsonNode& n) {
  n.allow_only({"type", "max_unbalanced", "max_steps"});
  RelaxationDef s;
  s.max_unbalanced = n.number_in("max_unbalanced", s.max_unbalanced, 0, 1, true);
  s.max_steps = max_steps(n, s.max_steps);
  return s;
}

ConsolidationDef read_consolidation(const JsonNode& n) {
  n.allow_only({"type", "stress", "tolerance", "max_unbalanced", "alpha", "beta", "max_steps", "sigma3_boundary",
                "sigma2_boundary", "membrane_cell"});
  ConsolidationDef s;
  if (n.choice("sigma3_boundary", "walls", {"walls", "membrane"}) == "membrane") s.sigma3_boundary = FaceBoundary::membrane;
  if (n.choice("sigma2_boundary", "walls", {"walls", "membrane"}) == "membrane") s.sigma2_boundary = FaceBoundary::membrane;
  if (n.has("membrane_cell") && s.sigma3_boundary != FaceBoundary::membrane && s.sigma2_boundary != FaceBoundary::membrane)
    throw ConfigError(n.child_path("membrane_cell"), "only with \"sigma3_boundary\" or \"sigma2_boundary\": \"membrane\"");
  s.membrane_cell = n.number_in("membrane_cell", s.membrane_cell, 0.05, 10, true);
  s.alpha = n.number_in("alpha", s.alpha, 0, 10, true);
  s.beta = n.number_in("beta", s.beta, 0, 1);
  s.stress = required_stress(n);
  s.tolerance = n.number_in("tolerance", s.tolerance, 0, 1, true);
  s.max_unbalanced = n.number_in("max_unbalanced", s.max_unbalanced, 0, 1, true);
  s.max_steps = max_steps(n, s.max_steps);
  return s;
}

ShearDef read_shear(const JsonNode& n) {
  n.allow_only({"type", "path", "b", "plane_strain", "sigma2", "sigma3", "strain_rate", "inertial_number",
                "axial_strain", "max_steps", "sigma3_boundary", "sigma2_boundary", "membrane_cell", "volume_gain",
                "volume_integral", "friction", "ramp_strain"});
  ShearDef s;
  static const ShearPath paths[] = {ShearPath::true_triaxial, ShearPath::triaxial_compression,
                                    ShearPath::triaxial_extension, ShearPath::plane_strain,
                                    ShearPath::constant_volume, ShearPath::lateral_stress};
  const std::string path = n.choice("path", shear_path_name(s.path),
                                    {"true_triaxial", "triaxial_compression", "triaxial_extension",
                                     "plane_strain", "constant_volume", "lateral_stress"});
  for (ShearPath p : paths)
    if (path == shear_path_name(p)) s.path = p;
  if (n.has("b") && s.path != ShearPath::true_triaxial)
    throw ConfigError(n.child_path("b"), "b is set by the path \"" + path + "\"; use path true_triaxial to choose it");
  s.b = n.number_in("b", s.b, 0, 1);
  if (n.has("plane_strain") && s.path != ShearPath::constant_volume)
    throw ConfigError(n.child_path("plane_strain"), "only for path constant_volume (use path plane_strain)");
  s.plane_strain = n.boolean("plane_strain", s.plane_strain);
  if (s.path == ShearPath::lateral_stress && !n.has("sigma2"))
    throw ConfigError(n.child_path("sigma2"), "required for path lateral_stress");
  if (n.has("sigma2") && s.path != ShearPath::lateral_stress)
    throw ConfigError(n.child_path("sigma2"), "only for path lateral_stress");
  if (n.has("sigma2")) s.sigma2 = n.number_in("sigma2", 0, 0, 1e12, true);
  if (n.has("sigma3")) s.sigma3 = n.number_in("sigma3", 0, 0, 1e12, true);
  if (n.choice("sigma3_boundary", "walls", {"walls", "membrane"}) == "membrane") s.sigma3_boundary = FaceBoundary::membrane;
  const bool membrane = s.sigma3_boundary == FaceBoundary::membrane;
  const bool servoed_volume = membrane && s.path == ShearPath::constant_volume;
  for (const char* key : {"volume_gain", "volume_integral"})
    if (n.has(key) && !servoed_volume)
      throw ConfigError(n.child_path(key), "only for path constant_volume with \"sigma3_boundary\": \"membrane\"");
  s.volume_gain = n.number_in("volume_gain", s.volume_gain, 0, 100, true);
  s.volume_integral = n.number_in("volume_integral", s.volume_integral, 0, 1);
  if (n.choice("sigma2_boundary", "walls", {"walls", "membrane"}) == "membrane") {
    if (!s.true_triaxial() && s.path != ShearPath::lateral_stress)
      throw ConfigError(n.child_path("sigma2_boundary"),
                        "a membrane on the sigma2 faces only on the stress-controlled paths (true_triaxial, "
                        "triaxial_compression, triaxial_extension, lateral_stress): path " + path +
                            " moves the X2 walls itself");
    s.sigma2_boundary = FaceBoundary::membrane;
  }
  if (n.has("membrane_cell") && !membrane && s.sigma2_boundary != FaceBoundary::membrane)
    throw ConfigError(n.child_path("membrane_cell"), "only with \"sigma3_boundary\" or \"sigma2_boundary\": \"membrane\"");
  s.membrane_cell = n.number_in("membrane_cell", s.membrane_cell, 0.05, 10, true);
  s.rate = read_rate(n);
  s.axial_strain = n.number_in("axial_strain", s.axial_strain, 0, 0.9, true);
  s.ramp_strain = n.number_in("ramp_strain", s.ramp_strain, 0, s.axial_strain);
  s.max_steps = max_steps(n, s.max_steps);
  s.friction = optional_number(n, "friction", 0, 10);
  return s;
}

StageDef read_stage(const JsonNode& n) {
  const std::string type = n.choice("type", "", {"prepare", "compaction", "relaxation", "consolidation", "shear"});
  if (type == "prepare") return read_prepare(n);
  if (type == "compaction") return read_compaction(n);
  if (type == "relaxation") return read_relaxation(n);
  if (type == "consolidation") return read_consolidation(n);
  return read_shear(n);
}

}  // namespace

RunDef read_run(const Json& json) {
  const JsonNode root(json, "");
  root.allow_only({"name", "description", "material", "wall_material", "global_damping", "time_step",
                   "specimen", "stages", "servo", "output", "sweep"});
  RunDef r;
  r.material = read_material(root.at("material"), "grain");
  if (root.has("wall_material")) {
    r.wall_material = read_material(root.at("wall_material"), "wall");
    if (r.wall_material->model != r.material.model)
      throw ConfigError("/wall_material/model", "must be the material's contact law");
  }
  if (root.has("global_damping")) r.damping = read_global_damping(root.at("global_damping"), r.damping);
  if (root.has("time_step")) r.time_step = read_time_step(root.at("time_step"));
  r.specimen = read_specimen(root.at("specimen"));
  const JsonNode stages = root.at("stages");
  const size_t ns = stages.expect_array();
  if (ns == 0) stages.fail("expected at least one stage");
  bool sheared = false;
  std::optional<double> membrane_cell;  // membranes laid on at a consolidation, with their cells
  bool laid[2] = {false, false};        // on the sigma3 faces, on the sigma2 faces
  for (size_t i = 0; i < ns; ++i) {
    r.stages.push_back(read_stage(stages.at(i)));
    const StageDef& st = r.stages.back();
    if (std::holds_alternative<ShearDef>(st)) {
      if (sheared) throw ConfigError(stages.child_path(i), "one shear stage per run (sweep for more)");
      sheared = true;
    }
    // once laid on, a membrane stays: what follows it must load the specimen through it
    const auto* c = std::get_if<ConsolidationDef>(&st);
    const auto* sh = std::get_if<ShearDef>(&st);
    const FaceBoundary faces[2] = {c ? c->sigma3_boundary : sh ? sh->sigma3_boundary : FaceBoundary::walls,
                                   c ? c->sigma2_boundary : sh ? sh->sigma2_boundary : FaceBoundary::walls};
    const char* const keys[2] = {"sigma3_boundary", "sigma2_boundary"};
    for (int k = 0; k < 2; ++k)
      if (laid[k] && faces[k] != FaceBoundary::membrane)
        throw ConfigError(stages.child_path(i), std::string("follows a consolidation on a membrane: only a consolidation or a shear stage with \"") +
                                                    keys[k] + "\": \"membrane\" may");
    const bool lays = c && ((faces[0] == FaceBoundary::membrane && !laid[0]) || (faces[1] == FaceBoundary::membrane && !laid[1]));
    if (membrane_cell && !lays) {
      const double cell = c ? c->membrane_cell : sh->membrane_cell;
      const JsonNode node = stages.at(i);
      if (node.has("membrane_cell") && cell != *membrane_cell)
        throw ConfigError(node.child_path("membrane_cell"), "the membrane laid on at the consolidation keeps its cells (" +
                                                                Json(*membrane_cell).dump() + " d50)");
    }
    if (lays) {
      for (int k = 0; k < 2; ++k) laid[k] = laid[k] || faces[k] == FaceBoundary::membrane;
      membrane_cell = c->membrane_cell;
    }
  }
  if (root.has("servo")) {
    const JsonNode sv = root.at("servo");
    sv.allow_only({"alpha", "beta", "speed_factor", "gain", "feed_forward"});
    ServoDef& s = r.servo;
    s.alpha = sv.number_in("alpha", s.alpha, 0, 10, true);
    s.beta = sv.number_in("beta", s.beta, 0, 1);
    s.speed_factor = sv.number_in("speed_factor", s.speed_factor, 0, 1e6, true);
    s.feed_forward = sv.boolean("feed_forward", s.feed_forward);
    s.dashpot_in_gain = sv.choice("gain", s.dashpot_in_gain ? "springs_and_dashpots" : "springs",
                                  {"springs_and_dashpots", "springs"}) == "springs_and_dashpots";
  }
  if (root.has("output")) {
    const JsonNode o = root.at("output");
    o.allow_only({"record_every", "frames", "checkpoint_every"});
    r.output.record_every = o.integer("record_every", r.output.record_every, 1, 1L << 40);
    r.output.frames = static_cast<int>(o.integer("frames", r.output.frames, 0, 100000));
    if (o.has("checkpoint_every")) {
      const JsonNode c = o.at("checkpoint_every");
      c.expect_object();
      if (c.json().size() != 1) c.fail("expected {\"seconds\": s} or {\"steps\": n}");
      c.allow_only({"seconds", "steps"});
      if (c.has("steps"))
        r.output.checkpoint_steps = c.integer("steps", 0, 1, 1L << 50);
      else
        r.output.checkpoint_seconds = c.number_in("seconds", r.output.checkpoint_seconds, 0, 1e9, true);
    }
  }
  return r;
}

}  // namespace granlab
