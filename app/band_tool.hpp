// app/band_tool.hpp -- `granlab band SOURCE -o DIR`: the shear band of one
// particle field (analysis/band.hpp), its inside/outside statistics and its pictures.
//
// SOURCE: a run folder (its results.h5, and summary.json for the theory angles), a
// results.h5, or a CSV (analysis/band_source.hpp). DIR receives
//   band.json            per view (X1-X2, X1-X3, X2-X3): detected, inclination_deg,
//                        direction_deg, thickness_d50, confidence, z, eta2, the second
//                        band and conjugate; pattern; the 3D plane (normal, inclination
//                        to the X2-X3 plane, thickness); "band": the chosen band (X1-X3's,
//                        else the plane); theory angles from phi_max and psi_max;
//                        inside_outside: mean rotation, friction dissipation, contacts
//                        per particle and Zm, local void ratio, D2min and the particle
//                        stress's antisymmetric part inside and outside, with ratios
//   particles.csv        per particle: initial centroid, rotation, d, inside, d2min, ...
//   rotation_VIEW.png    the rotation maps (seed 004 figs. 7a, 12): circles at the initial
//                        centroids, radius by the rotation about the view's normal, the
//                        top 10 % highlighted, the fitted band drawn with its angle
//   displacement_X1-X3.png  the displacement plot of seed 004 fig. 7b (when known)
//   *.gp, *.dat          the gnuplot scripts and data behind the pictures
// Written into DIR.partial and renamed when complete.
#pragma once

#include "config/json_reader.hpp"

#include <cmath>
#include <string>

namespace granlab {

struct BandToolOptions {
  int frame = -1;          // results.h5 frame; -1 the last
  int since = -1;          // >= 0: the increment from this earlier frame
  double phi_deg = NAN;    // peak friction angle for the theory angles (else summary.json)
  double psi_deg = NAN;    // peak dilatancy angle
  bool plots = true;       // run gnuplot
  bool height_profile_removed = true;  // analysis/band.hpp step 1 (false: the plain slab search)
};

// The version of the detection that band.json's "detector" names: 2 since the height
// profile is removed (analysis/band.hpp, step 1); band.json without it came from 1.
// `granlab report` redoes a run's band analysis whose band.json names another.
constexpr int kBandDetectorVersion = 2;

// Returns band.json's content.
Json run_band_analysis(const std::string& source, const std::string& out_dir, const BandToolOptions& opt);

}  // namespace granlab
