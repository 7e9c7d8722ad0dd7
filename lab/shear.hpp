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
//
// At constant volume between rigid walls the X3 walls (and the X2 walls unless eps2 = 0)
// are moved so that L1 L2 L3 = V0 after each step, exactly. On a membrane the volume is
// a result of the pressure, so the pressure is servoed on the volume, as the cell of a
// drained apparatus is when it keeps a dry specimen's volume: with err = V'/V0 - 1 for
// the volume the step is heading for (L1 after the step, L2 and L3 now),
//
//   p = K (err + beta sum_steps err) + sigma3_0,   K = volume_gain kn_max / d50,
//
// floored at 0 (a membrane cannot pull; the sum stops growing there). K is a volumetric
// modulus: with kn_max / d50 = kappa sigma3, volume_gain 1 is stiffer than the packing's
// own bulk modulus (a few tenths of kn / d50 for linear contacts), so the volume error is
// small against the dilatancy it resists, while the face's grains feel an extra
// stiffness of only volume_gain kn_max d50 / L3 each, far from the explicit limit.
// Without eps2 = 0 the X2 walls' servo follows the membrane's pressure.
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
