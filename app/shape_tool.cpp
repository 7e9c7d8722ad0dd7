// app/shape_tool.cpp -- see shape_tool.hpp.
#include "shape_tool.hpp"

#include "config/scene.hpp"

#include "../analysis/shape.hpp"

namespace granlab {
namespace {

Json indices_json(const ShapeIndices& s) {
  Json j;
  j["sphericity"] = s.sphericity;
  j["angularity_deg"] = s.angularity_deg;
  j["angularity"] = s.angularity;
  j["a"] = s.a;
  j["b"] = s.b;
  j["c"] = s.c;
  j["views"] = Json::array();
  for (int k = 0; k < 3; ++k)
    j["views"].push_back({{"axis", {s.axes[k].x(), s.axes[k].y(), s.axes[k].z()}},
                          {"area", s.view_area[k]},
                          {"angularity", s.view_angularity[k]}});
  return j;
}

}  // namespace

Json shape_report_for_file(const std::string& template_file) {
  // only the spheres are read, so that a search's output (which also holds its
  // indices) is a template file too
  const Json j = read_json_file(template_file);
  const JsonNode root(j, "");
  root.expect_object();
  Json spheres_only;
  spheres_only["spheres"] = root.at("spheres").json();
  const ClumpTemplate t = read_template(JsonNode(spheres_only, ""), template_file);
  return indices_json(shape_indices(t.spheres));
}

Json shape_search_report(double sphericity, double angularity_deg) {
  if (!(sphericity > 0 && sphericity <= 1)) throw ConfigError("--sphericity", "expected a value in (0, 1]");
  if (!(angularity_deg >= 0 && angularity_deg < 60))
    throw ConfigError("--angularity", "expected degrees in [0, 60)");
  const ShapeSearchResult r = search_four_sphere_clump(sphericity, angularity_deg);
  Json j = indices_json(r.indices);
  j["spheres"] = Json::array();
  for (const SubSphere& s : r.spheres) j["spheres"].push_back({s.center.x(), s.center.y(), s.center.z(), s.radius});
  j["target"] = {{"sphericity", sphericity}, {"angularity_deg", angularity_deg}};
  return j;
}

}  // namespace granlab
