#include "defs.hpp"

#include <sstream>
#include <stdexcept>

namespace granlab {

const char* shear_path_name(ShearPath p) {
  switch (p) {
    case ShearPath::true_triaxial: return "true_triaxial";
    case ShearPath::triaxial_compression: return "triaxial_compression";
    case ShearPath::triaxial_extension: return "triaxial_extension";
    case ShearPath::plane_strain: return "plane_strain";
    case ShearPath::constant_volume: return "constant_volume";
    case ShearPath::lateral_stress: return "lateral_stress";
  }
  return "?";
}

std::string stage_label(const StageDef& stage) {
  struct Label {
    std::string operator()(const PrepareDef&) const { return "prepare"; }
    std::string operator()(const CompactionDef&) const { return "compaction"; }
    std::string operator()(const RelaxationDef&) const { return "relaxation"; }
    std::string operator()(const ConsolidationDef&) const { return "consolidation"; }
    std::string operator()(const ShearDef& s) const {
      std::ostringstream label;
      label << "shear " << shear_path_name(s.path);
      if (s.path == ShearPath::true_triaxial) label << " b=" << s.b;
      return label.str();
    }
  };
  return std::visit(Label{}, stage);
}

double TimeStepDef::resolve(double critical) const {
  if (!(seconds > 0)) return fraction * critical;
  if (seconds > critical && !above_critical) {
    std::ostringstream msg;
    msg.precision(3);
    msg << "the time step " << seconds << " s is " << seconds / critical
        << " times the critical step sqrt(m_min / K_max) = " << critical
        << " s: give {\"fraction\": 0.33}, or {\"seconds\": " << seconds
        << ", \"above_critical\": true} to run it anyway";
    throw std::invalid_argument(msg.str());
  }
  return seconds;
}

Material RunDef::walls() const {
  if (wall_material) return *wall_material;
  Material m = material;
  m.name = "wall";
  return m;
}

}  // namespace granlab
