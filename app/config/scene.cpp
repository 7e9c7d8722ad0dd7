#include "scene.hpp"

#include <map>
#include <sstream>

namespace granlab {

Material read_material(const JsonNode& node, const std::string& name) {
  node.allow_only({"model", "density", "friction", "kn", "ks", "damping_ratio",
                   "tangential_damping_ratio", "young", "poisson", "restitution", "rigid",
                   "tension_cutoff", "tangential_damping", "rolling_friction", "rolling_stiffness"});
  Material m;
  m.name = name;
  const std::string model = node.choice("model", "linear", {"linear", "hertz_mindlin"});
  m.model = model == "linear" ? ContactModel::linear : ContactModel::hertz_mindlin;
  m.density = node.number_in("density", m.density, 0, 1e6, true);
  m.friction = node.number_in("friction", m.friction, 0, 1e3);
  m.rigid = node.boolean("rigid", false);
  m.tension_cutoff = node.boolean("tension_cutoff", true);
  // rolling resistance (engine/material.hpp); the stiffness factor is bounded by 1 so
  // that the rolling spring turns a clump no stiffer than its tangential springs do,
  // which the time step is set from
  m.rolling_friction = node.number_in("rolling_friction", 0, 0, 10);
  if (node.has("rolling_stiffness") && !(m.rolling_friction > 0))
    throw ConfigError(node.child_path("rolling_stiffness"), "needs a positive rolling_friction beside it");
  m.rolling_stiffness = node.number_in("rolling_stiffness", 1, 0, 1, true);
  if (m.model == ContactModel::linear) {
    for (const char* k : {"young", "poisson", "restitution", "tangential_damping"})
      if (node.has(k)) throw ConfigError(node.child_path(k), "is a hertz_mindlin parameter; this material is linear");
    m.kn = node.number_in("kn", m.kn, 0, 1e300, true);
    m.ks = node.number_in("ks", m.ks, 0, 1e300);
    m.damping_ratio = node.number_in("damping_ratio", m.damping_ratio, 0, 1, false, true);
    m.tangential_damping_ratio = node.number_in("tangential_damping_ratio", 0, 0, 1, false, true);
  } else {
    for (const char* k : {"kn", "ks", "damping_ratio", "tangential_damping_ratio"})
      if (node.has(k)) throw ConfigError(node.child_path(k), "is a linear-law parameter; this material is hertz_mindlin");
    m.young = node.number_in("young", m.young, 0, 1e300, true);
    m.poisson = node.number_in("poisson", m.poisson, -1, 0.5, true, true);
    m.restitution = node.number_in("restitution", 1.0, 0, 1, true);
    m.tangential_damping = node.boolean("tangential_damping", true);
    m.damping_ratio = 0;
  }
  return m;
}

ClumpTemplate read_template(const JsonNode& node, const std::string& name) {
  node.allow_only({"spheres"});
  const JsonNode list = node.at("spheres");
  const size_t n = list.expect_array();
  if (n == 0) list.fail("expected at least one sphere [x, y, z, r]");
  if (n > 255) list.fail("at most 255 sub-spheres per clump");
  std::vector<SubSphere> spheres;
  for (size_t i = 0; i < n; ++i) {
    const JsonNode s = list.at(i);
    if (s.expect_array() != 4) s.fail("expected [x, y, z, r] in metres");
    const double r = s.at(size_t{3}).as_number();
    if (!(r > 0)) throw ConfigError(s.child_path(3), "the radius must be positive");
    const Vec3 c(s.at(size_t{0}).as_number(), s.at(size_t{1}).as_number(), s.at(size_t{2}).as_number());
    // a grain of a laboratory specimen, or a boulder: beyond this no contact law or
    // neighbour grid of the engine is meant to work (and 1e300 overflows the volume)
    if (r > 1e3 || c.cwiseAbs().maxCoeff() > 1e3) s.fail("expected a sphere within 1 km of the template's origin, radius at most 1 km");
    spheres.push_back({c, r});
  }
  // one rigid body: every sphere touches or overlaps another of its group (a clump whose
  // spheres stand apart would be two grains held by an invisible rod)
  std::vector<int> group(n, -1);
  std::vector<size_t> todo = {0};
  group[0] = 0;
  while (!todo.empty()) {
    const size_t i = todo.back();
    todo.pop_back();
    for (size_t j = 0; j < n; ++j)
      if (group[j] < 0 && (spheres[i].center - spheres[j].center).norm() <= spheres[i].radius + spheres[j].radius)
        group[j] = 0, todo.push_back(j);
  }
  for (size_t j = 0; j < n; ++j)
    if (group[j] < 0)
      list.at(j).fail("this sphere touches no other sphere of the clump: a clump is one connected body");
  return make_clump_template(name, spheres);
}

DampingDef read_global_damping(const JsonNode& node, const DampingDef& fallback) {
  node.allow_only({"model", "coefficient"});
  static const char* names[] = {"none", "local", "viscous"};
  const std::string model = node.choice("model", names[static_cast<int>(fallback.model)], {"none", "local", "viscous"});
  DampingDef d;
  if (model == "none") {
    d.model = GlobalDamping::none;
    d.coefficient = 0;
    if (node.has("coefficient")) throw ConfigError(node.child_path("coefficient"), "no coefficient without a damping model");
  } else if (model == "local") {
    d.model = GlobalDamping::local;
    const double fall = fallback.model == GlobalDamping::local ? fallback.coefficient : DampingDef{}.coefficient;
    d.coefficient = node.number_in("coefficient", fall, 0, 1, false, true);
  } else {
    d.model = GlobalDamping::viscous;
    if (!node.has("coefficient")) throw ConfigError(node.child_path("coefficient"), "required for viscous damping (1/s)");
    d.coefficient = node.number_in("coefficient", 0, 0, 1e300);
  }
  return d;
}

TimeStepDef read_time_step(const JsonNode& ts) {
  TimeStepDef t;
  if (ts.json().is_object() && !ts.has("seconds")) {
    ts.allow_only({"fraction"});
    t.fraction = ts.number_in("fraction", t.fraction, 0, 1, true);
    return t;
  }
  // seconds: a number, or {"seconds": dt, "above_critical": true} to run a step above
  // the critical one on purpose (a stability study; a scene's bodies may then move more
  // than a tenth of their radius per step too)
  if (ts.json().is_object()) {
    ts.allow_only({"seconds", "above_critical"});
    t.seconds = ts.number("seconds");
    t.above_critical = ts.boolean("above_critical", t.above_critical);
  } else {
    t.seconds = ts.as_number();
  }
  if (!(t.seconds > 0)) ts.fail("expected a positive time step in seconds, or {\"fraction\": f}");
  return t;
}

namespace {

int axis_index(const JsonNode& w) {
  const std::string a = w.choice("axis", "", {"x", "y", "z"});
  return a[0] - 'x';
}

int lookup(const std::map<std::string, int>& names, const JsonNode& node, const char* key,
           const char* what) {
  const std::string name = node.string(key);
  auto it = names.find(name);
  if (it == names.end()) throw ConfigError(node.child_path(key), std::string("no ") + what + " named \"" + name + "\"");
  return it->second;
}

// The start a scene asks for must be one the engine can integrate: no body that moves
// more than a tenth of its smallest radius in one step (its contacts would be missed or
// met deep; unless `fast_ok`: a stability study asked for it), and no overlap beyond 5 %
// of the smaller radius (its spring would fire the bodies apart with energy nobody gave
// them).
void check_start(const World& w, const JsonNode& root, bool fast_ok) {
  const JsonNode bodies = root.at("bodies");
  std::vector<double> rmin(static_cast<size_t>(w.body_count()), 1e300), reach(rmin.size(), 0);
  for (int s = 0; s < w.sub_count(); ++s) {
    const uint32_t b = w.sub_body[s];
    rmin[b] = std::min(rmin[b], w.sub_radius[s]);
    reach[b] = std::max(reach[b], (w.sub_position[s] - w.position[b]).norm() + w.sub_radius[s]);
  }
  const double dt = w.settings.dt;
  for (int b = 0; b < w.body_count(); ++b) {
    const double travel = (w.velocity[b].norm() + w.ang_velocity[b].norm() * reach[b]) * dt;
    if (travel > 0.1 * rmin[b] && !fast_ok) {
      std::ostringstream msg;
      msg.precision(3);
      msg << "the body moves " << travel / rmin[b] << " of its smallest radius in one time step (at most 0.1)";
      throw ConfigError(bodies.child_path(static_cast<size_t>(b)), msg.str());
    }
  }
  auto overlap_error = [&](uint32_t sub, const std::string& other, double ratio) {
    std::ostringstream msg;
    msg.precision(3);
    msg << "overlaps " << other << " by " << ratio << " of the smaller radius at the start (at most 0.05)";
    throw ConfigError(bodies.child_path(static_cast<size_t>(w.sub_body[sub])), msg.str());
  };
  for (const Contact& c : w.pairs) {
    const double ra = w.sub_radius[c.sub_a], rb = w.sub_radius[c.sub_b];
    const double ov = ra + rb - (w.sub_position[c.sub_a] - w.sub_position[c.sub_b]).norm();
    if (ov > 0.05 * std::min(ra, rb)) overlap_error(c.sub_a, "body " + std::to_string(w.sub_body[c.sub_b]), ov / std::min(ra, rb));
  }
  for (const Contact& c : w.wall_contacts) {
    const Wall& wall = w.walls[c.sub_b];
    const double x = w.sub_position[c.sub_a][wall.axis], r = w.sub_radius[c.sub_a];
    const double ov = wall.side == 0 ? wall.position - (x - r) : (x + r) - wall.position;
    if (ov > 0.05 * r) overlap_error(c.sub_a, "wall " + std::to_string(c.sub_b), ov / r);
  }
}

}  // namespace

std::unique_ptr<World> build_scene(const Json& json, SceneRun& run) {
  const JsonNode root(json, "");
  root.allow_only({"materials", "templates", "bodies", "walls", "time_step", "steps",
                   "output_every", "gravity", "skin", "global_damping"});
  auto world = std::make_unique<World>();

  std::map<std::string, int> material_ids, template_ids;
  const JsonNode mats = root.at("materials");
  mats.expect_object();
  if (mats.json().empty()) mats.fail("expected at least one material");
  for (auto it = mats.json().begin(); it != mats.json().end(); ++it) {
    const JsonNode m(it.value(), mats.child_path(it.key()));
    material_ids[it.key()] = world->add_material(read_material(m, it.key()));
  }
  const JsonNode tmpls = root.at("templates");
  tmpls.expect_object();
  for (auto it = tmpls.json().begin(); it != tmpls.json().end(); ++it) {
    const JsonNode t(it.value(), tmpls.child_path(it.key()));
    template_ids[it.key()] = world->add_template(read_template(t, it.key()));
  }
  const JsonNode bodies = root.at("bodies");
  const size_t nb = bodies.expect_array();
  if (nb == 0) bodies.fail("expected at least one body");
  for (size_t i = 0; i < nb; ++i) {
    const JsonNode b = bodies.at(i);
    b.allow_only({"template", "material", "position", "orientation", "velocity", "angular_velocity"});
    const int t = lookup(template_ids, b, "template", "template");
    const int m = lookup(material_ids, b, "material", "material");
    if (world->materials[m].rigid)
      throw ConfigError(b.child_path("material"), "a rigid material is for walls: a grain needs a stiffness");
    if (!b.has("position")) throw ConfigError(b.child_path("position"), "required key is missing");
    const Vec3 x = b.vec3("position", Vec3::Zero());
    if (x.cwiseAbs().maxCoeff() > 1e6) b.at("position").fail("expected a position within 1000 km of the origin");
    const Eigen::Vector4d q = b.vec4("orientation", Eigen::Vector4d(1, 0, 0, 0));
    if (!(q.norm() > 1e-12)) throw ConfigError(b.child_path("orientation"), "expected a non-zero quaternion [w, x, y, z]");
    // the template's spheres were given in their own frame: place the union centroid at x
    // and compose the body's principal frame with the requested orientation
    const ClumpTemplate& tp = world->templates[t];
    const Quat q_user(q[0], q[1], q[2], q[3]);
    const Quat q_body = q_user.normalized() * Quat(tp.input_rotation);
    world->add_body(t, m, x, q_body, b.vec3("velocity", Vec3::Zero()),
                    b.vec3("angular_velocity", Vec3::Zero()));
  }
  if (root.has("walls")) {
    const JsonNode walls = root.at("walls");
    const size_t nw = walls.expect_array();
    for (size_t i = 0; i < nw; ++i) {
      const JsonNode w = walls.at(i);
      w.allow_only({"axis", "side", "position", "velocity", "material"});
      Wall wall;
      wall.axis = axis_index(w);
      wall.side = w.choice("side", "", {"min", "max"}) == "min" ? 0 : 1;
      wall.position = w.number("position");
      wall.velocity = w.number("velocity", 0);
      wall.material = lookup(material_ids, w, "material", "material");
      world->add_wall(wall);
    }
  }
  world->settings.gravity = root.vec3("gravity", Vec3::Zero());
  world->settings.skin = root.number_in("skin", 0, 0, 1e300);
  // a scene is undamped unless it asks
  const DampingDef damping = root.has("global_damping") ? read_global_damping(root.at("global_damping"), {GlobalDamping::none, 0})
                                                         : DampingDef{GlobalDamping::none, 0};
  world->settings.damping = damping.model;
  world->settings.damping_coefficient = damping.coefficient;

  const JsonNode ts = root.at("time_step");
  const TimeStepDef step = read_time_step(ts);
  double critical = 0;
  try {
    critical = world->critical_time_step(1.0);
  } catch (const std::invalid_argument&) {
    throw ConfigError("/materials", "the contact stiffnesses give no time step (a stiffness too small to be represented?)");
  }
  try {
    world->settings.dt = step.resolve(critical);
  } catch (const std::invalid_argument& e) {
    ts.fail(e.what());
  }
  const bool above_critical = step.above_critical;  // asked for: a time step, or a start, beyond the stable ones
  run.steps = root.integer("steps", 0, 0, 1L << 50);
  if (!root.has("steps")) throw ConfigError("/steps", "required key is missing");
  run.output_every = root.integer("output_every", std::max(1L, run.steps / 100), 1, 1L << 50);
  try {
    world->finalize();
  } catch (const std::invalid_argument& e) {
    throw ConfigError("/materials", e.what());
  }
  check_start(*world, root, above_critical);
  return world;
}

}  // namespace granlab
