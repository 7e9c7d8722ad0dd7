// app/shape_tool.hpp -- `granlab shape`: the shape indices of a clump template
// file, and the search of a four-sphere template for given indices (analysis/shape.hpp).
//
// A template file is {"spheres": [[x, y, z, r], ...]} in any frame and unit, the form a
// campaign's "templates" entries take. The report is JSON:
//   {"sphericity": psi, "angularity_deg": AI_deg, "angularity": AI, "a": .., "b": ..,
//    "c": .., "views": [{"axis": [..], "area": .., "angularity": ..} x 3]}
// and a search adds "spheres" (radius-1 units) so that its output is a template file.
#pragma once

#include "config/json_reader.hpp"

#include <string>

namespace granlab {

Json shape_report_for_file(const std::string& template_file);
Json shape_search_report(double sphericity, double angularity_deg);

}  // namespace granlab
