// engine/integrate.cpp -- the motion phase: each body's contact forces gathered, then
// its leapfrog step (translation; rotation by the symmetric splitting of Dullweber,
// Leimkuhler & McLachlan 1997, exact for spheres) and its sub-spheres' new poses.
#include "world.hpp"

#include "parallel.hpp"
#include "thread_clock.hpp"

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
  double max_centroid_sq = 0;           // of the bodies of reach 0: the largest squared one
  // 0 times the sum of the new positions and velocities: +0 while every one is finite,
  // NaN once any is not (or a sum overflows: then the search below finds no body and the
  // run goes on), formed without a compare per component
  double finite_probe = 0;
  IntegrationWork& operator+=(const IntegrationWork& o) {
    damping += o.damping;
    gravity += o.gravity;
    external += o.external;
    friction += o.friction;
    contact_damping += o.contact_damping;
    max_displacement = std::max(max_displacement, o.max_displacement);
    max_centroid_sq = std::max(max_centroid_sq, o.max_centroid_sq);
    finite_probe += o.finite_probe;
    return *this;
  }
};

// sin(x) / x and cos x as Taylor series in x2 = x^2, to x^6 and x^8: for |x| < 1e-2 the
// truncation is below 1e-21, under double rounding. By multiplications: a division
// costs as much as the rest of the polynomial.
inline double sinc_series(double x2) { return 1 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040))); }
inline double cos_series(double x2) { return 1 + x2 * (-0.5 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320)))); }

// sin and cos of a (half) rotation angle: the series below 1e-2, else libm. Rotations
// per step are tiny in quasi-static runs.
inline void small_sincos(double x, double& s, double& c) {
  if (std::abs(x) < 1e-2) {
    const double x2 = x * x;
    s = x * sinc_series(x2);
    c = cos_series(x2);
  } else {
    s = std::sin(x);
    c = std::cos(x);
  }
}

// The sign of x as -1, 0 or +1 (0 for NaN), without a branch: the signs of velocities
// are a coin toss, and a mispredicted branch per component cost more than the damping.
inline double sign_of(double x) { return static_cast<double>(static_cast<int>(x > 0) - static_cast<int>(x < 0)); }

// A body's sub-spheres placed at p + R(q) o: R formed as Eigen's toRotationMatrix forms
// it and each product summed as Eigen's 3x3 product sums it, (r0 o0 + r1 o1) + r2 o2 in
// rows 0 and 1 and r0 o0 + (r1 o1 + r2 o2) in row 2 (the same bits), written out in
// scalars: the compiler had spilled two entries of Eigen's matrix as halves and reloaded
// them as one 16-byte column pair, a load that cannot be forwarded from two stores and
// stalled each clump's placement (perf annotate, bench_cases a).
inline void place_subs(const Quat& q, const Vec3& p, const Vec3* offset, Vec3* out, uint32_t count) {
  const double tx = 2 * q.x(), ty = 2 * q.y(), tz = 2 * q.z();
  const double twx = tx * q.w(), twy = ty * q.w(), twz = tz * q.w();
  const double txx = tx * q.x(), txy = ty * q.x(), txz = tz * q.x();
  const double tyy = ty * q.y(), tyz = tz * q.y(), tzz = tz * q.z();
  const double r00 = 1 - (tyy + tzz), r01 = txy - twz, r02 = txz + twy;
  const double r10 = txy + twz, r11 = 1 - (txx + tzz), r12 = tyz - twx;
  const double r20 = txz - twy, r21 = tyz + twx, r22 = 1 - (txx + tyy);
  const double px = p.x(), py = p.y(), pz = p.z();
  for (uint32_t s = 0; s < count; ++s) {
    const double o0 = offset[s].x(), o1 = offset[s].y(), o2 = offset[s].z();
    out[s] = Vec3(px + ((r00 * o0 + r01 * o1) + r02 * o2), py + ((r10 * o0 + r11 * o1) + r12 * o2),
                  pz + (r20 * o0 + (r21 * o1 + r22 * o2)));
  }
}

// The free rotation of L clumps side by side, lane by lane, with the same operations in
// each lane, so that the chains of the bodies' sub-rotations (each waiting on the one
// before) overlap instead of running one after the other.
template <int L>
struct RotorLanes {
  double lb[3][L];   // body-frame angular momentum
  double inv[3][L];  // 1 / principal moments
  double qw[L], qa[3][L];  // orientation (w, x, y, z)
};

template <int L>
inline void sincos_lanes(const double (&x)[L], double (&s)[L], double (&c)[L]) {
  bool small = true;
  for (int l = 0; l < L; ++l) small = small && std::abs(x[l]) < 1e-2;
  if (!small) {
    for (int l = 0; l < L; ++l) small_sincos(x[l], s[l], c[l]);
    return;
  }
  for (int l = 0; l < L; ++l) {  // small_sincos's series, lane by lane
    const double x2 = x[l] * x[l];
    s[l] = x[l] * sinc_series(x2);
    c[l] = cos_series(x2);
  }
}

// One factor of the symplectic splitting (Dullweber, Leimkuhler & McLachlan 1997): the
// body-frame angular momentum and the orientation turned about principal axis K by the
// angle the free rotor turns in time h. The axis is a template argument, and the
// factor's quaternion (cos, sin e_K) is multiplied in as the four two-term sums it
// reduces to: the same roundings as the full product q * (cos, sin e_K), whose other
// terms are exact zeros, without stores and loads through a runtime index.
template <int K, int L>
inline void rotate_lanes(double h, RotorLanes<L>& r) {
  constexpr int I = (K + 1) % 3, J = (K + 2) % 3;
  double half[L], sh[L], ch[L];
  for (int l = 0; l < L; ++l) half[l] = 0.5 * h * r.lb[K][l] * r.inv[K][l];
  sincos_lanes<L>(half, sh, ch);
  for (int l = 0; l < L; ++l) {
    const double c = 1 - 2 * sh[l] * sh[l], s = 2 * sh[l] * ch[l];  // the full angle
    // the body turns by +theta about e_K, so its momentum seen from the body turns by -theta
    const double li = r.lb[I][l], lj = r.lb[J][l];
    r.lb[I][l] = c * li + s * lj;
    r.lb[J][l] = -s * li + c * lj;
    const double w = r.qw[l], ak = r.qa[K][l], ai = r.qa[I][l], aj = r.qa[J][l];
    r.qw[l] = w * ch[l] - ak * sh[l];
    r.qa[K][l] = w * sh[l] + ak * ch[l];
    r.qa[I][l] = ai * ch[l] + aj * sh[l];
    r.qa[J][l] = aj * ch[l] - ai * sh[l];
  }
}

// The splitting 1(h/2) 2(h/2) 3(h) 2(h/2) 1(h/2) for L clumps: q[l] and l_new[l] in, the
// new orientation in q[l] and angular velocity in w_new[l] out.
template <int L>
inline void free_rotation(double dt, const Vec3* const (&inv_i)[L], const Vec3 (&l_new)[L], Quat (&q)[L], Vec3 (&w_new)[L]) {
  RotorLanes<L> r;
  for (int l = 0; l < L; ++l) {
    const Vec3 lb = q[l].conjugate() * l_new[l];
    for (int k = 0; k < 3; ++k) r.lb[k][l] = lb[k], r.inv[k][l] = (*inv_i[l])[k], r.qa[k][l] = q[l].vec()[k];
    r.qw[l] = q[l].w();
  }
  rotate_lanes<0>(0.5 * dt, r);
  rotate_lanes<1>(0.5 * dt, r);
  rotate_lanes<2>(dt, r);
  rotate_lanes<1>(0.5 * dt, r);
  rotate_lanes<0>(0.5 * dt, r);
  for (int l = 0; l < L; ++l) {
    q[l] = Quat(r.qw[l], r.qa[0][l], r.qa[1][l], r.qa[2][l]);
    w_new[l] = q[l] * Vec3(r.lb[0][l], r.lb[1][l], r.lb[2][l]).cwiseProduct(*inv_i[l]);
  }
}

}  // namespace

void World::update_sub_positions() {
  const int n = body_count();
#pragma omp parallel
  {
    const thread_clock::BusySpan span(thread_clock::Loop::sub_positions);
#pragma omp for schedule(static) nowait
    for (int i = 0; i < n; ++i) {
      const uint32_t s0 = first_sub[i];
      const uint32_t s1 = i + 1 < n ? first_sub[i + 1] : static_cast<uint32_t>(sub_position.size());
      for (uint32_t s = s0; s < s1; ++s) sub_position[s] = position[i] + orientation[i] * sub_offset[s];
    }
  }
}

// Sum of the contact forces and moments on body i, in the fixed order of its contact
// index (sum onto clumps, seed 004 eq. 7-11); adds the body's share of this step's slip
// and dashpot dissipation. A pair apart has zero force, couple and work: it adds exact
// zeros to sums that start at +0, so it is left out (the same bits). Which entries touch
// is read first, without a branch, into a mask of up to 64 entries, whose set bits are
// then summed in order: whether a candidate touches follows no pattern the branch
// predictor learns (a third of a clump's sub-sphere candidates touch, half of a
// sphere's), and a mispredicted skip per entry, or a zero load chosen in its place, cost
// more than reading the entries twice (bench_cases a and b).
inline void World::gather_body(size_t i, double& friction_work, double& damping_work) {
  Vec3 f = Vec3::Zero(), t = Vec3::Zero();
  double fric = 0, damp = 0;
  int touching = 0;
  const Vec3 p = position[i];
  const uint32_t* const entries = body_contact_entry_.data();
  const uint8_t* const touched = pair_touching_.data();
  const uint32_t e_begin = body_contact_start_[i], e_end = body_contact_start_[i + 1];
  // the touching ones of the entries [e, e + 64) as a mask's bits; with `prefetch`, their
  // loads asked for on the way (a body's side-B contacts lie far apart)
  auto touching_mask = [&](uint32_t e, bool prefetch) {
    const uint32_t stop = std::min(e_end, e + 64);
    uint64_t mask = 0;
    for (uint32_t k = e; k < stop; ++k) {
      const uint32_t pair = entries[k] >> 1;
      if (prefetch) __builtin_prefetch(&pairs.loads[pair]);
      mask |= static_cast<uint64_t>(touched[pair]) << (k - e);
    }
    return mask;
  };
  for (uint32_t e = e_begin; e < e_end; e += 64)
    for (uint64_t m = touching_mask(e, true); m; m &= m - 1) {
      const uint32_t entry = entries[e + __builtin_ctzll(m)];
      const ContactLoad& c = pairs.loads[entry >> 1];
      const Vec3 fc = ((entry & 1u) ? 1.0 : -1.0) * c.force;
      f += fc;
      t += (c.point - p).cross(fc);
      fric += 0.5 * c.friction_work;
      damp += 0.5 * c.damping_work;
      touching += c.force.squaredNorm() > 0;  // a touching pair may carry no force (tension cut-off)
    }
  if (rolling_)  // the couples after the forces, in the same order
    for (uint32_t e = e_begin; e < e_end; e += 64)
      for (uint64_t m = touching_mask(e, false); m; m &= m - 1) {
        const uint32_t entry = entries[e + __builtin_ctzll(m)];
        t += ((entry & 1u) ? 1.0 : -1.0) * pairs.couples[entry >> 1];
      }
  for (uint32_t k = body_wall_start_[i]; k < body_wall_start_[i + 1]; ++k) {
    const ContactLoad& c = wall_contacts.loads[k];
    if (c.force.x() == 0 && c.force.y() == 0 && c.force.z() == 0) continue;
    f += c.force;
    t += (c.point - p).cross(c.force);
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
  if (pair_touching_.size() != pairs.size()) index_pairs();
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
  for_blocks(static_cast<size_t>(n), thread_clock::Loop::bodies, &body_balance_, [&](size_t begin, size_t end, size_t block) {
    IntegrationWork work;
    // L bodies of one kind from i, lane by lane, so that their chains of dependent
    // operations overlap (the lane count a template argument: the loops unroll)
    auto advance = [&]<int L, bool Sphere>(size_t i) {
      Vec3 v_old[L], w_old[L], v_new[L], f_damp[L], t_damp[L], l_new[L], w_new[L];
      Quat q[L];
      for (int l = 0; l < L; ++l) {
        const size_t b = i + l;
        gather_body(b, work.friction, work.contact_damping);
        const double m = mass[b];
        v_old[l] = velocity[b];
        w_old[l] = ang_velocity[b];
        Vec3 f = force[b] + m * g;
        Vec3 t = torque[b];
        if (external) f += load_force_[b], t += load_torque_[b];
        f_damp[l] = Vec3::Zero(), t_damp[l] = Vec3::Zero();
        if (model == GlobalDamping::local) {
          for (int k = 0; k < 3; ++k) {
            f_damp[l][k] = -alpha * std::abs(f[k]) * sign_of(v_old[l][k]);
            t_damp[l][k] = -alpha * std::abs(t[k]) * sign_of(w_old[l][k]);
          }
        } else if (model == GlobalDamping::viscous) {
          f_damp[l] = -alpha * m * v_old[l];
          t_damp[l] = -alpha * ang_momentum[b];
        }
        v_new[l] = v_old[l] + motion_.dt_over_mass[b] * (f + f_damp[l]);
        velocity[b] = v_new[l];
        position[b] += dt * v_new[l];
        if (gravity) work.gravity += m * g.dot(0.5 * (v_old[l] + v_new[l])) * dt;
        l_new[l] = ang_momentum[b] + dt * (t + t_damp[l]);
        ang_momentum[b] = l_new[l];
        q[l] = orientation[b];
      }
      if constexpr (Sphere) {
        // isotropic inertia: omega is parallel to L, one exact rotation by the angle
        // x = |omega| dt / 2 (half of it in the quaternion). Below x = 1e-2 (every step of
        // a quasi-static run) cos x and sin(x) / x are series in x^2 = |omega|^2 dt^2 / 4,
        // so that neither |omega| nor a division is needed; the renormalisation is one
        // Newton step of 1 / sqrt(|q|^2) from 1, exact to rounding for a quaternion that
        // left unit length by a few ulp. A sphere's orientation moves no force: only
        // this field's last bits depend on the way it is computed.
        for (int l = 0; l < L; ++l) {
          w_new[l] = l_new[l] * motion_.inv_inertia[i + l][0];
          const double x2 = 0.25 * dt * dt * w_new[l].squaredNorm();
          double ch, sinc;  // cos x, sin(x) / x
          if (x2 < 1e-4) {
            ch = cos_series(x2);
            sinc = sinc_series(x2);
          } else {
            const double x = std::sqrt(x2);
            ch = std::cos(x);
            sinc = std::sin(x) / x;
          }
          const Vec3 v = w_new[l] * (0.5 * dt * sinc);
          q[l] = Quat(ch, v.x(), v.y(), v.z()) * q[l];
          q[l].coeffs() *= 1.5 - 0.5 * q[l].squaredNorm();
        }
      } else {
        const Vec3* inv[L];
        for (int l = 0; l < L; ++l) inv[l] = &motion_.inv_inertia[i + l];
        free_rotation<L>(dt, inv, l_new, q, w_new);
        for (int l = 0; l < L; ++l) q[l].normalize();
      }
      for (int l = 0; l < L; ++l) {
        const size_t b = i + l;
        orientation[b] = q[l];
        ang_velocity[b] = w_new[l];
        work.damping -= (f_damp[l].dot(0.5 * (v_old[l] + v_new[l])) + t_damp[l].dot(0.5 * (w_old[l] + w_new[l]))) * dt;
        if (external)
          work.external += (load_force_[b].dot(0.5 * (v_old[l] + v_new[l])) + load_torque_[b].dot(0.5 * (w_old[l] + w_new[l]))) * dt;
        rotation_accum[b] += w_new[l] * dt;
        if (body_reach_[b] == 0) {
          // every sub-sphere at the centroid: its travel is the centroid's, and the largest
          // travel the square root of the largest square (the root is monotone and
          // correctly rounded: the same bits as the largest root); turning moves nothing
          work.max_centroid_sq = std::max(work.max_centroid_sq, (position[b] - ref_position_[b]).squaredNorm());
        } else {
          turn_since_rebuild_[b] += w_new[l].norm() * dt;
          work.max_displacement = std::max(work.max_displacement, (position[b] - ref_position_[b]).norm() +
                                                                      body_reach_[b] * turn_since_rebuild_[b]);
        }
        work.finite_probe += 0 * (position[b].sum() + v_new[l].sum() + w_new[l].sum());

        const uint32_t s0 = first_sub[b];
        const uint32_t s1 = static_cast<int>(b) + 1 < n ? first_sub[b + 1] : static_cast<uint32_t>(sub_position.size());
        if (s1 == s0 + 1 && body_reach_[b] == 0) {
          sub_position[s0] = position[b];  // a sphere: its one sub-sphere sits at the centroid
        } else {
          place_subs(q[l], position[b], &sub_offset[s0], &sub_position[s0], s1 - s0);
        }
      }
    };
    // the bodies from i in lanes of four, two or one of a kind (four chains overlap
    // better than two: the clumps' rotation is a chain of dependent sub-rotations)
    for (size_t i = begin; i < end;) {
      const bool sphere = motion_.isotropic[i];
      size_t run = 1;
      while (run < 4 && i + run < end && static_cast<bool>(motion_.isotropic[i + run]) == sphere) ++run;
      const size_t lanes = run == 4 ? 4 : run >= 2 ? 2 : 1;
      auto take = [&]<bool Sphere>() {
        if (lanes == 4) advance.template operator()<4, Sphere>(i);
        else if (lanes == 2) advance.template operator()<2, Sphere>(i);
        else advance.template operator()<1, Sphere>(i);
      };
      if (sphere) take.template operator()<true>();
      else take.template operator()<false>();
      i += lanes;
    }
    part[block] = work;
  });
  const IntegrationWork total = ordered_sum(part, IntegrationWork{});
  energy.global_damping += total.damping;
  energy.gravity_work += total.gravity;
  energy.external_work += total.external;
  energy.friction += total.friction;
  energy.contact_damping += total.contact_damping;
  max_displacement_ = std::max(total.max_displacement, std::sqrt(total.max_centroid_sq));
  for (Wall& w : walls) w.position += w.velocity * dt;
  if (!(total.finite_probe == 0)) {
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
