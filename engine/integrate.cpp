// engine/integrate.cpp -- the motion phase: each body's contact forces gathered, then
// its leapfrog step (translation; rotation by the symmetric splitting of Dullweber,
// Leimkuhler & McLachlan 1997, exact for spheres) and its sub-spheres' new poses.
#include "world.hpp"

#include "parallel.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace granlab {

namespace {


// Per-block energy increments of the integration pass.
struct IntegrationWork {
  double damping = 0, gravity = 0;      // global damping dissipation, gravity work
  double external = 0;                  // work of the external loads
  double friction = 0, contact_damping = 0;  // contact dissipation gathered this step
  double max_displacement = 0;          // largest sub-sphere displacement since the rebuild
  bool finite = true;
  IntegrationWork& operator+=(const IntegrationWork& o) {
    damping += o.damping;
    gravity += o.gravity;
    external += o.external;
    friction += o.friction;
    contact_damping += o.contact_damping;
    max_displacement = std::max(max_displacement, o.max_displacement);
    finite = finite && o.finite;
    return *this;
  }
};

// Entries ahead of the force gather whose contact loads are prefetched.
constexpr uint32_t kGatherPrefetch = 24;

// sin and cos of a (half) rotation angle: Taylor series to x^8 below 1e-2 (error below
// 1e-19, under double rounding), else libm. Rotations per step are tiny in quasi-static runs.
inline void small_sincos(double x, double& s, double& c) {
  if (std::abs(x) < 1e-2) {
    // Taylor series to x^7 and x^8 (truncation below 1e-21 here), by multiplications:
    // a division costs as much as the rest of the polynomial
    const double x2 = x * x;
    s = x * (1 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040))));
    c = 1 + x2 * (-0.5 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320))));
  } else {
    s = std::sin(x);
    c = std::cos(x);
  }
}

// Rotation of a body-frame angular momentum and the orientation about principal axis K
// by the angle the free rotor turns in time h (one factor of the symplectic splitting of
// Dullweber, Leimkuhler & McLachlan 1997). The axis is a template argument, so the
// factor's quaternion (cos, sin e_K) is multiplied in as the four two-term sums it
// reduces to, with no stores and loads through a runtime index: the same roundings as
// the full product q * (cos, sin e_K), whose other terms are exact zeros.
template <int K>
inline void rotate_about_axis(double h, const Vec3& inv_inertia, Vec3& l_body, Quat& q) {
  constexpr int I = (K + 1) % 3, J = (K + 2) % 3;
  const double half = 0.5 * h * l_body[K] * inv_inertia[K];
  double sh, ch;
  small_sincos(half, sh, ch);
  const double c = 1 - 2 * sh * sh, s = 2 * sh * ch;  // the full angle
  // the body turns by +theta about e_K, so its momentum seen from the body turns by -theta
  const double li = l_body[I], lj = l_body[J];
  l_body[I] = c * li + s * lj;
  l_body[J] = -s * li + c * lj;
  const double w = q.w(), a[3] = {q.x(), q.y(), q.z()};
  double b[3];
  b[K] = w * sh + a[K] * ch;
  b[I] = a[I] * ch + a[J] * sh;
  b[J] = a[J] * ch - a[I] * sh;
  q = Quat(w * ch - a[K] * sh, b[0], b[1], b[2]);
}

// The sign of x as -1, 0 or +1.
inline double sign_of(double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); }

}  // namespace

void World::update_sub_positions() {
  const int n = body_count();
#pragma omp parallel for schedule(static)
  for (int i = 0; i < n; ++i) {
    const uint32_t s0 = first_sub[i];
    const uint32_t s1 = i + 1 < n ? first_sub[i + 1] : static_cast<uint32_t>(sub_position.size());
    for (uint32_t s = s0; s < s1; ++s) sub_position[s] = position[i] + orientation[i] * sub_offset[s];
  }
}

// Sum of the contact forces and moments on body i, in the fixed order of its contact
// index (sum onto clumps, seed 004 eq. 7-11); returns the body's share of this step's
// slip and dashpot dissipation.
inline void World::gather_body(size_t i, double& friction_work, double& damping_work) {
  Vec3 f = Vec3::Zero(), t = Vec3::Zero();
  double fric = 0, damp = 0;
  int touching = 0;
  const Vec3 p = position[i];
  const uint32_t e_end = body_contact_start_[i + 1];
  const uint32_t n_entries = static_cast<uint32_t>(body_contact_entry_.size());
  for (uint32_t e = body_contact_start_[i]; e < e_end; ++e) {
    // the loads of a body's side-B contacts lie far apart: ask for them ahead
    if (e + kGatherPrefetch < n_entries) __builtin_prefetch(&pairs.loads[body_contact_entry_[e + kGatherPrefetch] >> 1]);
    // without a branch: a pair apart has zero force and work (and a finite point), so
    // it adds exact zeros; about half the candidates are apart, which a branch mispredicts
    const uint32_t entry = body_contact_entry_[e];
    const ContactLoad& c = pairs.loads[entry >> 1];
    const Vec3 fc = ((entry & 1u) ? 1.0 : -1.0) * c.force;
    f += fc;
    t += (c.point - p).cross(fc);
    fric += 0.5 * c.friction_work;
    damp += 0.5 * c.damping_work;
    touching += c.force.squaredNorm() > 0;
  }
  if (rolling_)
    for (uint32_t e = body_contact_start_[i]; e < e_end; ++e) {
      const uint32_t entry = body_contact_entry_[e];
      t += ((entry & 1u) ? 1.0 : -1.0) * pairs.couples[entry >> 1];
    }
  for (uint32_t k = body_wall_start_[i]; k < body_wall_start_[i + 1]; ++k) {
    const ContactLoad& c = wall_contacts.loads[k];
    if (c.force.x() == 0 && c.force.y() == 0 && c.force.z() == 0) continue;
    f += c.force;
    t += (c.point - position[i]).cross(c.force);
    if (rolling_) t += wall_contacts.couples[k];
    fric += c.friction_work;
    damp += c.damping_work;
    ++touching;
  }
  force[i] = f;
  torque[i] = t;
  friction_dissipated[i] += fric;
  contact_count[i] = touching;
  friction_work += fric;
  damping_work += damp;
}

void World::prepare_motion_constants() {
  const int n = body_count();
  if (motion_.dt == settings.dt && motion_.dt_over_mass.size() == static_cast<size_t>(n)) return;
  motion_.dt = settings.dt;
  motion_.dt_over_mass.resize(n);
  motion_.inv_inertia.resize(n);
  motion_.isotropic.resize(n);
  for (int i = 0; i < n; ++i) {
    motion_.dt_over_mass[i] = settings.dt / mass[i];
    motion_.inv_inertia[i] = inertia[i].cwiseInverse();
    motion_.isotropic[i] = inertia[i][0] == inertia[i][1] && inertia[i][1] == inertia[i][2];
  }
}

// Gathers each body's contact forces and advances it (one pass over the bodies: the
// forces are summed and used while the body's data is in cache).
void World::move_bodies() {
  const int n = body_count();
  const double dt = settings.dt;
  const Vec3 g = settings.gravity;
  const GlobalDamping model = settings.damping;
  const double alpha = settings.damping_coefficient;
  const bool gravity = !g.isZero(0.0);  // without it the gravity work adds exact zeros
  prepare_motion_constants();
  // the point loads, summed per body in their order (deterministic)
  const bool external = !point_loads.empty();
  if (external) {
    load_force_.assign(n, Vec3::Zero());
    load_torque_.assign(n, Vec3::Zero());
    for (const PointLoad& l : point_loads) {
      if (l.body >= static_cast<uint32_t>(n)) throw std::logic_error("a point load names no body");
      load_force_[l.body] += l.force;
      load_torque_[l.body] += (l.point - position[l.body]).cross(l.force);
    }
  }
  thread_local std::vector<IntegrationWork> part_scratch;  // as in compute_contact_forces
  std::vector<IntegrationWork>& part = part_scratch;
  part.assign((n + kReductionBlock - 1) / kReductionBlock, IntegrationWork{});
  for_blocks(static_cast<size_t>(n), [&](size_t begin, size_t end, size_t block) {
    IntegrationWork work;
    for (size_t i = begin; i < end; ++i) {
      gather_body(i, work.friction, work.contact_damping);
      const double m = mass[i];
      const Vec3 v_old = velocity[i];
      const Vec3 w_old = ang_velocity[i];
      Vec3 f = force[i] + m * g;
      Vec3 t = torque[i];
      if (external) f += load_force_[i], t += load_torque_[i];
      Vec3 f_damp = Vec3::Zero(), t_damp = Vec3::Zero();
      if (model == GlobalDamping::local) {
        for (int k = 0; k < 3; ++k) {
          f_damp[k] = -alpha * std::abs(f[k]) * sign_of(v_old[k]);
          t_damp[k] = -alpha * std::abs(t[k]) * sign_of(w_old[k]);
        }
      } else if (model == GlobalDamping::viscous) {
        f_damp = -alpha * m * v_old;
        t_damp = -alpha * ang_momentum[i];
      }
      const Vec3 v_new = v_old + motion_.dt_over_mass[i] * (f + f_damp);
      velocity[i] = v_new;
      position[i] += dt * v_new;
      if (gravity) work.gravity += m * g.dot(0.5 * (v_old + v_new)) * dt;

      const Vec3 l_new = ang_momentum[i] + dt * (t + t_damp);
      ang_momentum[i] = l_new;
      const Vec3& inv_i = motion_.inv_inertia[i];
      Quat q = orientation[i];
      Vec3 w_new;
      if (motion_.isotropic[i]) {
        // sphere (isotropic inertia): omega is parallel to L, one exact rotation
        w_new = l_new * inv_i[0];
        const double rate = w_new.norm();
        if (rate > 0) {
          double sh, ch;
          small_sincos(0.5 * rate * dt, sh, ch);
          const Vec3 v = w_new * (sh / rate);
          q = Quat(ch, v.x(), v.y(), v.z()) * q;
        }
      } else {
        // free rigid-body rotation by the symmetric splitting 1(h/2) 2(h/2) 3(h) 2(h/2) 1(h/2)
        Vec3 lb = q.conjugate() * l_new;
        rotate_about_axis<0>(0.5 * dt, inv_i, lb, q);
        rotate_about_axis<1>(0.5 * dt, inv_i, lb, q);
        rotate_about_axis<2>(dt, inv_i, lb, q);
        rotate_about_axis<1>(0.5 * dt, inv_i, lb, q);
        rotate_about_axis<0>(0.5 * dt, inv_i, lb, q);
        w_new = q * lb.cwiseProduct(inv_i);
      }
      q.normalize();
      orientation[i] = q;
      ang_velocity[i] = w_new;
      work.damping -= (f_damp.dot(0.5 * (v_old + v_new)) + t_damp.dot(0.5 * (w_old + w_new))) * dt;
      if (external)
        work.external += (load_force_[i].dot(0.5 * (v_old + v_new)) + load_torque_[i].dot(0.5 * (w_old + w_new))) * dt;
      rotation_accum[i] += w_new * dt;
      turn_since_rebuild_[i] += w_new.norm() * dt;
      work.max_displacement = std::max(work.max_displacement, (position[i] - ref_position_[i]).norm() +
                                                                  body_reach_[i] * turn_since_rebuild_[i]);
      work.finite = work.finite && position[i].allFinite() && v_new.allFinite() && w_new.allFinite();

      const uint32_t s0 = first_sub[i];
      const uint32_t s1 = static_cast<int>(i) + 1 < n ? first_sub[i + 1] : static_cast<uint32_t>(sub_position.size());
      if (s1 == s0 + 1 && body_reach_[i] == 0) {
        sub_position[s0] = position[i];  // a sphere: its one sub-sphere sits at the centroid
      } else {
        const Eigen::Matrix3d r = q.toRotationMatrix();
        for (uint32_t s = s0; s < s1; ++s) sub_position[s] = position[i] + r * sub_offset[s];
      }
    }
    part[block] = work;
  });
  const IntegrationWork total = ordered_sum(part, IntegrationWork{});
  energy.global_damping += total.damping;
  energy.gravity_work += total.gravity;
  energy.external_work += total.external;
  energy.friction += total.friction;
  energy.contact_damping += total.contact_damping;
  max_displacement_ = total.max_displacement;
  for (Wall& w : walls) w.position += w.velocity * dt;
  if (!total.finite) {
    for (int i = 0; i < n; ++i)
      if (!position[i].allFinite() || !velocity[i].allFinite() || !ang_velocity[i].allFinite()) {
        std::ostringstream msg;
        msg << "body " << i << " has a non-finite state at step " << step_count
            << " (t = " << time << " s): the time step is too large for the stiffness, or a"
            << " parameter is NaN";
        throw InstabilityError(msg.str());
      }
  }
}

}  // namespace granlab
