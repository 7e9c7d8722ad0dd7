// clumps/clump_template.hpp -- rigid multi-sphere particle templates.
//
// A template is the shape of a clump: a list of overlapping sub-spheres. Its mass
// properties are those of the UNION of the spheres (a point inside two spheres counts
// once), so a clump of strongly overlapping spheres is not heavier than the solid it
// describes. The template is stored in its body frame: origin at the centroid of the
// union, axes along the principal axes of inertia (seed 004 section 2.1).
#pragma once

#include <Eigen/Dense>

#include <string>
#include <vector>

namespace granlab {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

struct SubSphere {
  Vec3 center;    // m, in the frame the list is given in (body frame once built)
  double radius;  // m
  bool operator==(const SubSphere&) const = default;
};

struct ClumpTemplate {
  std::string name;
  std::vector<SubSphere> spheres;  // body frame: centroid origin, principal axes
  double volume = 0;               // m^3, volume of the union of the sub-spheres
  Vec3 inertia_per_density;        // m^5, principal moments of the union divided by density
  double bounding_radius = 0;      // m, smallest sphere about the centroid holding all sub-spheres
  double equivalent_diameter = 0;  // m, diameter of the sphere of equal volume
  // Rotation taking body-frame vectors to the frame the spheres were given in, and the
  // centroid in that frame: input point p = input_rotation * body_point + input_centroid.
  Mat3 input_rotation = Mat3::Identity();
  Vec3 input_centroid = Vec3::Zero();
  bool is_sphere() const { return spheres.size() == 1; }
  bool operator==(const ClumpTemplate&) const = default;
};

// Mass properties (per unit density) of a union of spheres about the origin of the
// frame they are given in: volume, first moment and second-moment tensor.
struct UnionMoments {
  double volume = 0;            // m^3
  Vec3 first = Vec3::Zero();    // m^4, integral of x dV
  Mat3 second = Mat3::Zero();   // m^5, integral of x x^T dV
};

// Integrates the union of the spheres. Method: a midpoint grid of `resolution` x
// `resolution` lines parallel to x across the bounding box in (y, z); along each line
// the union of the spheres' chords is formed exactly and 1, x, x^2 are integrated in
// closed form over it. One sphere, or spheres that do not overlap, are done exactly.
// Error: the 2D midpoint rule on a piecewise-smooth integrand; measured against the
// closed-form lens of two spheres it is below 1e-4 relative at resolution 400 (tests).
UnionMoments integrate_sphere_union(const std::vector<SubSphere>& spheres, int resolution = 400);

// Builds a template from sub-spheres given in any frame: computes the union moments,
// moves the origin to the centroid and rotates to the principal axes (eigenvalues in
// ascending order, right-handed frame). Throws std::invalid_argument for an empty list
// or a non-positive radius.
ClumpTemplate make_clump_template(std::string name, const std::vector<SubSphere>& spheres,
                                  int resolution = 400);

// Inertia tensor (per density) about the centroid from union moments.
Mat3 central_inertia(const UnionMoments& m);

}  // namespace granlab
