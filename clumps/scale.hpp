// clumps/scale.hpp -- a template scaled about its centroid (a grain of another size).
#pragma once

#include "clump_template.hpp"

namespace granlab {

// Lengths times s: volume times s^3, inertia per density times s^5 (exact, no new
// integration). The body frame is unchanged.
ClumpTemplate scale_template(const ClumpTemplate& t, double s, std::string name);

}  // namespace granlab
