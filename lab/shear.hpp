// lab/shear.hpp -- the shear stage: the axial walls move in at a constant rate while the
// lateral ones follow the stress path.
//
//   true_triaxial (b), triaxial_compression (b = 0), triaxial_extension (b = 1):
//       sigma3 held, sigma2 = sigma3 + b (sigma1 - sigma3) by the servo
//   plane_strain:    eps2 = 0, sigma3 held (b measured)
//   lateral_stress:  sigma2 and sigma3 held at given values
//   constant_volume: the lateral walls keep the volume (eps2 = 0 too with plane_strain)
// sigma3 is held by its two walls under the servo (lab/servo.hpp), or applied as a cell
// pressure on a flexible membrane that replaces them (lab/membrane.hpp).
#pragma once

#include "../analysis/macro.hpp"

#include <vector>

namespace granlab {

struct ShearStatistics {
  double phi_max_deg = 0, eps_a_at_peak = 0, psi_max_deg = 0, mean_b = 0;
};

// From the records of one shearing: the peak friction angle and its strain, the largest
// dilatancy angle over axial strain increments of at least `base` (sin psi = D / (2 + D),
// D = d eps_v / d eps_1), and the mean b once eps_a passes `settled`.
ShearStatistics shear_statistics(const std::vector<MacroState>& rows, double base, double settled);

}  // namespace granlab
