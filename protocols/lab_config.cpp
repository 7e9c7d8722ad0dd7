#include "lab_config.hpp"

#include "scene.hpp"

#include <unistd.h>

#include <cmath>
#include <sstream>

namespace granlab {

namespace {

SpecimenDef read_specimen(const JsonNode& n) {
  n.allow_only({"particles", "templates", "mix", "grading", "spacing", "aspect", "seed"});
  SpecimenDef s;
  s.particles = static_cast<int>(n.integer("particles", 0, 0, (1L << 24) - 16));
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
  } else {
    if (s.templates.size() != 1) throw ConfigError(n.child_path("mix"), "required when there is more than one template");
    s.mix.push_back({s.templates[0].first, 1.0});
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
  s.spacing = n.number_in("spacing", 1.05, 1.0, 10, true);
  s.aspect = n.vec3("aspect", Vec3::Ones());
  for (int a = 0; a < 3; ++a)
    if (!(s.aspect[a] > 0) || !(s.aspect[a] <= 100))
      throw ConfigError(n.child_path("aspect") + "/" + std::to_string(a), "each side ratio must lie in (0, 100]");
  s.seed = static_cast<uint64_t>(n.integer("seed", 1, 0, 1L << 53));
  return s;
}

void read_rate(const JsonNode& n, StageDef& s) {
  if (n.has("strain_rate") && n.has("inertial_number"))
    throw ConfigError(n.child_path("inertial_number"), "give either strain_rate or inertial_number, not both");
  if (n.has("strain_rate")) {
    s.strain_rate = n.number_in("strain_rate", 0, 0, 1e9, true);
  } else {
    s.inertial_number = n.number_in("inertial_number", 1e-3, 0, 1, true);
  }
}

StageDef read_stage(const JsonNode& n, double material_friction) {
  StageDef s;
  const std::string type = n.choice("type", "", {"prepare", "compaction", "relaxation", "consolidation", "shear"});
  s.label = type;
  if (type == "prepare") {
    n.allow_only({"type", "void_ratio", "stress", "tolerance", "friction", "trials", "strain_rate",
                  "inertial_number", "max_steps", "rolling_friction"});
    s.type = StageType::prepare;
    for (const char* k : {"void_ratio", "stress"})
      if (!n.has(k)) throw ConfigError(n.child_path(k), "required key is missing");
    s.target_void_ratio = n.number_in("void_ratio", 0, 0, 100, true);
    s.stress = n.number_in("stress", 0, 0, 1e12, true);
    s.void_ratio_tolerance = n.number_in("tolerance", 0.01, 0, 1, true);
    s.friction_range = {0, material_friction};
    if (n.has("friction")) {
      const JsonNode f = n.at("friction");
      if (f.expect_array() != 2) f.fail("expected [lowest, highest] compaction friction");
      s.friction_range = {f.at(size_t{0}).as_number(), f.at(size_t{1}).as_number()};
      if (!(s.friction_range.first >= 0 && s.friction_range.second > s.friction_range.first))
        f.fail("expected 0 <= lowest < highest");
    }
    s.trials = static_cast<int>(n.integer("trials", 8, 2, 100));
    if (n.has("rolling_friction")) s.rolling_friction = n.number_in("rolling_friction", 0, 0, 10);
    read_rate(n, s);
  } else if (type == "compaction") {
    n.allow_only({"type", "stress", "strain_rate", "inertial_number", "friction", "void_ratio", "max_steps",
                  "rolling_friction"});
    s.type = StageType::compaction;
    s.stress = n.number_in("stress", 0, 0, 1e12, true);
    if (!n.has("stress")) throw ConfigError(n.child_path("stress"), "required key is missing");
    read_rate(n, s);
    if (n.has("friction")) s.friction = n.number_in("friction", 0, 0, 10);
    if (n.has("rolling_friction")) s.rolling_friction = n.number_in("rolling_friction", 0, 0, 10);
    if (n.has("void_ratio")) {
      const JsonNode v = n.at("void_ratio");
      if (v.expect_array() != 2) v.fail("expected [lowest, highest]");
      const double lo = v.at(size_t{0}).as_number(), hi = v.at(size_t{1}).as_number();
      if (!(lo > 0 && hi >= lo)) v.fail("expected 0 < lowest <= highest");
      s.void_ratio = {lo, hi};
    }
  } else if (type == "relaxation") {
    n.allow_only({"type", "max_unbalanced", "max_steps"});
    s.type = StageType::relaxation;
    s.max_unbalanced = n.number_in("max_unbalanced", 0.01, 0, 1, true);
  } else if (type == "consolidation") {
    n.allow_only({"type", "stress", "tolerance", "max_unbalanced", "alpha", "beta", "max_steps"});
    s.type = StageType::consolidation;
    s.servo_alpha = n.number_in("alpha", 0.2, 0, 10, true);
    s.servo_beta = n.number_in("beta", 0, 0, 1);
    s.stress = n.number_in("stress", 0, 0, 1e12, true);
    if (!n.has("stress")) throw ConfigError(n.child_path("stress"), "required key is missing");
    s.tolerance = n.number_in("tolerance", 0.005, 0, 1, true);
    s.max_unbalanced = n.number_in("max_unbalanced", 0.01, 0, 1, true);
  } else {
    n.allow_only({"type", "path", "b", "plane_strain", "sigma2", "sigma3", "strain_rate",
                  "inertial_number", "axial_strain", "max_steps", "sigma3_boundary", "membrane_cell"});
    s.type = StageType::shear;
    const std::string path = n.choice("path", "true_triaxial",
                                      {"true_triaxial", "triaxial_compression", "triaxial_extension",
                                       "plane_strain", "constant_volume", "lateral_stress"});
    if (n.has("b") && path != "true_triaxial")
      throw ConfigError(n.child_path("b"), "b is set by the path \"" + path + "\"; use path true_triaxial to choose it");
    if (path == "true_triaxial") {
      s.path = ShearPath::true_triaxial;
      s.b = n.number_in("b", 0, 0, 1);
    } else if (path == "triaxial_compression") {
      s.path = ShearPath::true_triaxial;
      s.b = 0;
    } else if (path == "triaxial_extension") {
      s.path = ShearPath::true_triaxial;
      s.b = 1;
    } else if (path == "plane_strain") {
      s.path = ShearPath::plane_strain;
    } else if (path == "constant_volume") {
      s.path = ShearPath::constant_volume;
      s.plane_strain = n.boolean("plane_strain", false);
    } else {
      s.path = ShearPath::lateral_stress;
      if (!n.has("sigma2")) throw ConfigError(n.child_path("sigma2"), "required for path lateral_stress");
    }
    if (n.has("plane_strain") && path != "constant_volume")
      throw ConfigError(n.child_path("plane_strain"), "only for path constant_volume (use path plane_strain)");
    if (n.has("sigma2")) {
      if (path != "lateral_stress") throw ConfigError(n.child_path("sigma2"), "only for path lateral_stress");
      s.sigma2 = n.number_in("sigma2", 0, 0, 1e12, true);
    }
    if (n.has("sigma3")) s.sigma3 = n.number_in("sigma3", 0, 0, 1e12, true);
    s.membrane = n.choice("sigma3_boundary", "walls", {"walls", "membrane"}) == "membrane";
    if (s.membrane && path == "constant_volume")
      throw ConfigError(n.child_path("sigma3_boundary"), "a membrane holds sigma3, which a constant-volume path leaves free; use \"walls\"");
    if (n.has("membrane_cell") && !s.membrane)
      throw ConfigError(n.child_path("membrane_cell"), "only with \"sigma3_boundary\": \"membrane\"");
    s.membrane_cell = n.number_in("membrane_cell", 0.5, 0.05, 10, true);
    read_rate(n, s);
    s.axial_strain = n.number_in("axial_strain", 0.2, 0, 0.9, true);
    std::ostringstream label;
    label << "shear " << path;
    if (path == "true_triaxial") label << " b=" << s.b;
    s.label = label.str();
  }
  s.max_steps = n.integer("max_steps", s.max_steps, 1, 1L << 50);
  return s;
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
    if (r.wall_material.model != r.material.model)
      throw ConfigError("/wall_material/model", "must be the material's contact law");
  } else {
    r.wall_material = r.material;
    r.wall_material.name = "wall";
  }
  r.settings.damping = GlobalDamping::local;
  r.settings.damping_coefficient = 0.2;
  if (root.has("global_damping")) read_global_damping(root.at("global_damping"), r.settings);
  if (root.has("time_step")) {
    const JsonNode ts = root.at("time_step");
    if (ts.json().is_object()) {
      ts.allow_only({"fraction"});
      r.time_step_fraction = ts.number_in("fraction", 0.33, 0, 1, true);
    } else {
      r.time_step_seconds = ts.as_number();
      if (!(r.time_step_seconds > 0)) ts.fail("expected a positive time step in seconds, or {\"fraction\": f}");
    }
  }
  r.specimen = read_specimen(root.at("specimen"));
  const JsonNode stages = root.at("stages");
  const size_t ns = stages.expect_array();
  if (ns == 0) stages.fail("expected at least one stage");
  bool sheared = false;
  for (size_t i = 0; i < ns; ++i) {
    r.stages.push_back(read_stage(stages.at(i), r.material.friction));
    if (r.stages.back().type == StageType::shear) {
      if (sheared) throw ConfigError(stages.child_path(i), "one shear stage per run (sweep for more)");
      sheared = true;
    }
  }
  if (root.has("servo")) {
    const JsonNode sv = root.at("servo");
    sv.allow_only({"alpha", "beta", "speed_factor", "gain", "feed_forward"});
    r.servo.alpha = sv.number_in("alpha", 0.8, 0, 10, true);
    r.servo.beta = sv.number_in("beta", 0.1, 0, 1);
    r.servo.speed_factor = sv.number_in("speed_factor", 30, 0, 1e6, true);
    r.servo.feed_forward = sv.boolean("feed_forward", true);
    r.servo.dashpot_in_gain = sv.choice("gain", "springs_and_dashpots", {"springs_and_dashpots", "springs"}) == "springs_and_dashpots";
  }
  if (root.has("output")) {
    const JsonNode o = root.at("output");
    o.allow_only({"record_every", "frames"});
    r.output.record_every = o.integer("record_every", 200, 1, 1L << 40);
    r.output.frames = static_cast<int>(o.integer("frames", 20, 0, 100000));
  }
  return r;
}

}  // namespace granlab
