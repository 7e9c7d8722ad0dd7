#include "scale.hpp"

#include <stdexcept>

namespace granlab {

ClumpTemplate scale_template(const ClumpTemplate& t, double s, std::string name) {
  if (!(s > 0)) throw std::invalid_argument("a template scale must be positive");
  ClumpTemplate out = t;
  out.name = std::move(name);
  for (SubSphere& x : out.spheres) {
    x.center *= s;
    x.radius *= s;
  }
  out.volume *= s * s * s;
  out.inertia_per_density *= s * s * s * s * s;
  out.bounding_radius *= s;
  out.equivalent_diameter *= s;
  out.input_centroid *= s;
  return out;
}

}  // namespace granlab
