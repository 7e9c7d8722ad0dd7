#include "world.hpp"

#include "parallel.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <sstream>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace granlab {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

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

// Rotation of a body-frame angular momentum and the orientation about principal axis k
// by the angle the free rotor turns in time h (one factor of the symplectic splitting of
// Dullweber, Leimkuhler & McLachlan 1997).
inline void rotate_about_axis(int k, double h, const Vec3& inv_inertia, Vec3& l_body, Quat& q) {
  const double half = 0.5 * h * l_body[k] * inv_inertia[k];
  double sh, ch;
  small_sincos(half, sh, ch);
  const double c = 1 - 2 * sh * sh, s = 2 * sh * ch;  // the full angle
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  // the body turns by +theta about e_k, so its momentum seen from the body turns by -theta
  const double li = l_body[i], lj = l_body[j];
  l_body[i] = c * li + s * lj;
  l_body[j] = -s * li + c * lj;
  Quat r(ch, 0, 0, 0);
  r.vec()[k] = sh;
  q = q * r;
}

}  // namespace

std::vector<std::pair<size_t, size_t>> World::meeting_materials() const {
  std::vector<char> on_body(materials.size(), 0), on_wall(materials.size(), 0);
  for (int m : body_material) on_body[m] = 1;
  for (const Wall& w : walls) on_wall[w.material] = 1;
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t a = 0; a < materials.size(); ++a)
    for (size_t b = a; b < materials.size(); ++b)
      if ((on_body[a] && (on_body[b] || on_wall[b])) || (on_body[b] && on_wall[a])) pairs.emplace_back(a, b);
  return pairs;
}

int World::add_material(const Material& m) {
  if (finalized_) throw std::logic_error("add_material after finalize");
  materials.push_back(m);
  return static_cast<int>(materials.size()) - 1;
}

int World::add_template(const ClumpTemplate& t) {
  if (finalized_) throw std::logic_error("add_template after finalize");
  templates.push_back(t);
  return static_cast<int>(templates.size()) - 1;
}

int World::add_body(int tmpl, int material, const Vec3& x, const Quat& q, const Vec3& v,
                    const Vec3& w) {
  if (finalized_) throw std::logic_error("add_body after finalize");
  if (tmpl < 0 || tmpl >= static_cast<int>(templates.size()))
    throw std::invalid_argument("add_body: no such template");
  if (material < 0 || material >= static_cast<int>(materials.size()))
    throw std::invalid_argument("add_body: no such material");
  if (body_count() >= (1 << 24)) throw std::invalid_argument("add_body: too many bodies");
  const ClumpTemplate& t = templates[tmpl];
  const double rho = materials[material].density;
  const Quat qn = q.normalized();
  position.push_back(x);
  orientation.push_back(qn);
  velocity.push_back(v);
  ang_velocity.push_back(w);
  const Vec3 inertia_b = rho * t.inertia_per_density;
  const Eigen::Matrix3d r = qn.toRotationMatrix();
  ang_momentum.push_back(r * inertia_b.cwiseProduct(r.transpose() * w));
  force.push_back(Vec3::Zero());
  torque.push_back(Vec3::Zero());
  mass.push_back(rho * t.volume);
  inertia.push_back(inertia_b);
  body_template.push_back(tmpl);
  body_material.push_back(material);
  first_sub.push_back(static_cast<uint32_t>(sub_position.size()));
  rotation_accum.push_back(Vec3::Zero());
  friction_dissipated.push_back(0);
  contact_count.push_back(0);
  double reach = 0;
  for (const SubSphere& s : t.spheres) {
    sub_offset.push_back(s.center);
    sub_radius.push_back(s.radius);
    sub_body.push_back(static_cast<uint32_t>(position.size() - 1));
    sub_position.push_back(x + qn * s.center);
    reach = std::max(reach, s.center.norm());
  }
  body_reach_.push_back(reach);
  return body_count() - 1;
}

int World::add_wall(const Wall& w) {
  if (finalized_) throw std::logic_error("add_wall after finalize");
  if (w.axis < 0 || w.axis > 2 || (w.side != 0 && w.side != 1))
    throw std::invalid_argument("add_wall: axis must be 0..2 and side 0 or 1");
  if (w.material < 0 || w.material >= static_cast<int>(materials.size()))
    throw std::invalid_argument("add_wall: no such material");
  if (walls.size() >= 255) throw std::invalid_argument("add_wall: too many walls");
  walls.push_back(w);
  return static_cast<int>(walls.size()) - 1;
}

void World::set_wall_active(int wall, bool active) {
  if (wall < 0 || wall >= static_cast<int>(walls.size())) throw std::invalid_argument("set_wall_active: no such wall");
  if (walls[wall].active == active) return;
  walls[wall].active = active;
  wall_force[wall] = Vec3::Zero();
  wall_contact_count[wall] = 0;
  wall_contact_velocity[wall] = 0;
  // the last step's record of its contacts no longer acts: take it out of the bodies'
  // sums, so that what analysis reads of that step (Iuf, Love-Weber) is what holds now
  for (size_t k = 0; k < wall_contacts.size(); ++k) {
    Contact& c = wall_contacts[k];
    if (static_cast<int>(c.sub_b) != wall || !c.touching) continue;
    ContactLoad& load = wall_loads[k];
    const uint32_t body = sub_body[c.sub_a];
    force[body] -= load.force;
    torque[body] -= (load.point - position[body]).cross(load.force);
    --contact_count[body];
    load.force = Vec3::Zero();
    c.touching = 0;
    c.spring = Vec3::Zero();
    if (rolling_) {
      torque[body] -= wall_couples[k];
      wall_couples[k] = Vec3::Zero();
    }
  }
  rebuild_pending_ = true;
}

void World::finalize() {
  if (materials.empty()) throw std::invalid_argument("the world has no material");
  const size_t nm = materials.size();
  pair_params.assign(nm * nm, ContactParams{});
  for (const auto& [a, b] : meeting_materials()) {
    pair_params[a * nm + b] = granlab::pair_params(materials[a], materials[b]);
    pair_params[b * nm + a] = pair_params[a * nm + b];
  }
  if (settings.skin <= 0) {
    double rmin = 1e300;
    for (double r : sub_radius) rmin = std::min(rmin, r);
    settings.skin = sub_radius.empty() ? 1e-3 : 0.1 * rmin;
  }
  if (!(settings.dt > 0)) throw std::invalid_argument("the time step must be positive");
  wall_force.assign(walls.size(), Vec3::Zero());
  wall_contact_count.assign(walls.size(), 0);
  wall_contact_velocity.assign(walls.size(), 0.0);
  max_stiffness_ = max_contact_stiffness();
  rolling_ = false;
  for (const ContactParams& p : pair_params) rolling_ = rolling_ || p.rolling_friction > 0;
  finalized_ = true;
  update_sub_positions();
  rebuild_neighbours();
}

double World::max_contact_stiffness() const {
  if (finalized_) return max_stiffness_;  // fixed by finalize; read by the servo every step
  double kmax = 0, rmin = 1e300;
  for (double r : sub_radius) rmin = std::min(rmin, r);
  for (const auto& [a, b] : meeting_materials()) {
    const ContactParams p = granlab::pair_params(materials[a], materials[b]);
    if (p.model == ContactModel::linear) {
      kmax = std::max({kmax, p.kn, p.ks});
    } else {
      const double a_c = std::sqrt(0.5 * rmin * 0.01 * rmin);
      kmax = std::max({kmax, 2 * p.e_star * a_c, 8 * p.g_star * a_c});
    }
  }
  return kmax;
}

double World::critical_time_step(double fraction) const {
  const double kmax = max_contact_stiffness();
  if (!(kmax > 0) || mass.empty()) throw std::invalid_argument("critical_time_step: empty world");
  double dt = 1e300;
  for (int i = 0; i < body_count(); ++i) {
    dt = std::min(dt, std::sqrt(mass[i] / kmax));
    const ClumpTemplate& t = templates[body_template[i]];
    if (!t.is_sphere()) {
      double lever = 0;
      for (const SubSphere& s : t.spheres) lever = std::max(lever, s.center.norm() + s.radius);
      dt = std::min(dt, std::sqrt(inertia[i].minCoeff() / (kmax * lever * lever)));
    }
  }
  return fraction * dt;
}

void World::update_sub_positions() {
  const int n = body_count();
#pragma omp parallel for schedule(static)
  for (int i = 0; i < n; ++i) {
    const uint32_t s0 = first_sub[i];
    const uint32_t s1 = i + 1 < n ? first_sub[i + 1] : static_cast<uint32_t>(sub_position.size());
    for (uint32_t s = s0; s < s1; ++s) sub_position[s] = position[i] + orientation[i] * sub_offset[s];
  }
}

bool World::needs_rebuild() const {
  if (settings.rebuild_every_step || rebuild_pending_) return true;
  // max_displacement_ (found while moving the bodies) bounds every sub-sphere's travel
  // since the last rebuild: centroid travel plus reach times the angle turned
  double wmax = 0;
  for (size_t w = 0; w < walls.size(); ++w)
    if (walls[w].active) wmax = std::max(wmax, std::abs(walls[w].position - wall_ref_[w]));
  return 2 * max_displacement_ > settings.skin || max_displacement_ + wmax > settings.skin;
}

void World::rebuild_neighbours() {
  const int n = body_count();
  const double skin = settings.skin;
  ++rebuild_count;
  rebuild_pending_ = false;

  // 1. cell grid over the bounding spheres of the bodies
  double rmax = 0;
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (int i = 0; i < n; ++i) {
    rmax = std::max(rmax, templates[body_template[i]].bounding_radius);
    lo = lo.cwiseMin(position[i]);
    hi = hi.cwiseMax(position[i]);
  }
  if (n == 0) lo = hi = Vec3::Zero();
  double cell = 2 * rmax + skin;
  std::array<long, 3> dims{};
  for (;;) {
    long total = 1;
    for (int k = 0; k < 3; ++k) {
      dims[k] = std::max(1L, static_cast<long>((hi[k] - lo[k]) / cell) + 1);
      total *= dims[k];
    }
    if (total <= 8L * n + 64) break;
    cell *= 1.5;
  }
  auto cell_of = [&](const Vec3& x) {
    std::array<long, 3> c{};
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(static_cast<long>((x[k] - lo[k]) / cell), 0L, dims[k] - 1);
    return c;
  };
  const long ncells = dims[0] * dims[1] * dims[2];
  std::vector<uint32_t> cell_start(ncells + 1, 0), cell_bodies(n);
  std::vector<long> body_cell(n);
  for (int i = 0; i < n; ++i) {
    const auto c = cell_of(position[i]);
    body_cell[i] = c[0] + dims[0] * (c[1] + dims[1] * c[2]);
    ++cell_start[body_cell[i] + 1];
  }
  for (long c = 0; c < ncells; ++c) cell_start[c + 1] += cell_start[c];
  {
    std::vector<uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (int i = 0; i < n; ++i) cell_bodies[fill[body_cell[i]]++] = i;
  }

  // 2. candidate sub-sphere pairs and sub-sphere/wall pairs, in key order
  int nthreads = 1;
#ifdef _OPENMP
  nthreads = omp_get_max_threads();
#endif
  std::vector<std::vector<uint64_t>> pair_keys(nthreads), wall_keys(nthreads);
  const uint32_t nsub = static_cast<uint32_t>(sub_position.size());
#pragma omp parallel num_threads(nthreads)
  {
    int tid = 0;
#ifdef _OPENMP
    tid = omp_get_thread_num();
#endif
    std::vector<uint64_t>& pk = pair_keys[tid];
    std::vector<uint64_t>& wk = wall_keys[tid];
    std::vector<uint64_t> local;
    // schedule(static): thread t gets the t-th contiguous block of bodies, so joining
    // the thread buffers in thread order gives the keys sorted for any thread count
#pragma omp for schedule(static)
    for (int i = 0; i < n; ++i) {
      local.clear();
      const double ri = templates[body_template[i]].bounding_radius;
      const auto c = cell_of(position[i]);
      const uint32_t si0 = first_sub[i];
      const uint32_t si1 = i + 1 < n ? first_sub[i + 1] : nsub;
      for (long dz = -1; dz <= 1; ++dz)
        for (long dy = -1; dy <= 1; ++dy)
          for (long dx = -1; dx <= 1; ++dx) {
            const long cx = c[0] + dx, cy = c[1] + dy, cz = c[2] + dz;
            if (cx < 0 || cy < 0 || cz < 0 || cx >= dims[0] || cy >= dims[1] || cz >= dims[2]) continue;
            const long cc = cx + dims[0] * (cy + dims[1] * cz);
            for (uint32_t k = cell_start[cc]; k < cell_start[cc + 1]; ++k) {
              const uint32_t j = cell_bodies[k];
              if (static_cast<int>(j) <= i) continue;
              const double rj = templates[body_template[j]].bounding_radius;
              const double reach = ri + rj + skin;
              if ((position[j] - position[i]).squaredNorm() >= reach * reach) continue;
              const uint32_t sj0 = first_sub[j];
              const uint32_t sj1 = static_cast<int>(j) + 1 < n ? first_sub[j + 1] : nsub;
              for (uint32_t a = si0; a < si1; ++a)
                for (uint32_t b = sj0; b < sj1; ++b) {
                  const double r = sub_radius[a] + sub_radius[b] + skin;
                  if ((sub_position[b] - sub_position[a]).squaredNorm() < r * r)
                    local.push_back((static_cast<uint64_t>(a) << 32) | b);
                }
            }
          }
      std::sort(local.begin(), local.end());
      pk.insert(pk.end(), local.begin(), local.end());
      for (uint32_t a = si0; a < si1; ++a)
        for (size_t w = 0; w < walls.size(); ++w) {
          const Wall& wl = walls[w];
          if (!wl.active) continue;
          const double d = (sub_position[a][wl.axis] - wl.position) * wl.normal_sign();
          if (d < sub_radius[a] + skin) wk.push_back((static_cast<uint64_t>(a) << 8) | w);
        }
    }
  }

  // 3. new records, with the history of the pairs that were candidates before
  auto rebuild_list = [&](std::vector<Contact>& list, std::vector<ContactLoad>& load, std::vector<Vec3>& couple,
                          const std::vector<std::vector<uint64_t>>& keys, bool wall) {
    size_t total = 0;
    for (const auto& k : keys) total += k.size();
    std::vector<Contact> fresh(total);
    std::vector<Vec3> fresh_couple(rolling_ ? total : 0, Vec3::Zero());
    size_t at = 0;
    for (const auto& k : keys)
      for (uint64_t key : k) fresh[at++].key = key;
    const std::vector<Contact>& old = list;
#pragma omp parallel for schedule(static)
    for (size_t c = 0; c < total; ++c) {
      Contact& r = fresh[c];
      r.sub_a = wall ? static_cast<uint32_t>(r.key >> 8) : static_cast<uint32_t>(r.key >> 32);
      r.sub_b = wall ? static_cast<uint32_t>(r.key & 0xff) : static_cast<uint32_t>(r.key & 0xffffffffu);
      const int ma = body_material[sub_body[r.sub_a]];
      const int mb = wall ? walls[r.sub_b].material : body_material[sub_body[r.sub_b]];
      r.params = static_cast<uint32_t>(ma * materials.size() + mb);
      r.touching = 0;
      r.spring = Vec3::Zero();
      r.overlap = 0;
      auto it = std::lower_bound(old.begin(), old.end(), r.key,
                                 [](const Contact& x, uint64_t key) { return x.key < key; });
      if (it != old.end() && it->key == r.key) {
        r = *it;
        if (rolling_) fresh_couple[c] = couple[it - old.begin()];
      }
    }
    list.swap(fresh);
    couple.swap(fresh_couple);
    load.assign(total, ContactLoad{Vec3::Zero(), Vec3::Zero(), 0.0f, 0.0f});
  };
  rebuild_list(contacts, loads, couples, pair_keys, false);
  rebuild_list(wall_contacts, wall_loads, wall_couples, wall_keys, true);

  // 4. body -> contacts index, in key order for a fixed summation order
  body_contact_start_.assign(n + 1, 0);
  for (const Contact& c : contacts) {
    ++body_contact_start_[sub_body[c.sub_a] + 1];
    ++body_contact_start_[sub_body[c.sub_b] + 1];
  }
  for (int i = 0; i < n; ++i) body_contact_start_[i + 1] += body_contact_start_[i];
  body_contact_entry_.resize(body_contact_start_[n]);
  {
    std::vector<uint32_t> fill(body_contact_start_.begin(), body_contact_start_.end() - 1);
    for (uint32_t c = 0; c < contacts.size(); ++c) {
      body_contact_entry_[fill[sub_body[contacts[c].sub_a]]++] = c << 1;
      body_contact_entry_[fill[sub_body[contacts[c].sub_b]]++] = (c << 1) | 1u;
    }
  }
  body_wall_start_.assign(n + 1, 0);
  for (const Contact& c : wall_contacts) ++body_wall_start_[sub_body[c.sub_a] + 1];
  for (int i = 0; i < n; ++i) body_wall_start_[i + 1] += body_wall_start_[i];

  ref_position_ = position;
  turn_since_rebuild_.assign(n, 0.0);
  max_displacement_ = 0;
  wall_ref_.resize(walls.size());
  for (size_t w = 0; w < walls.size(); ++w) wall_ref_[w] = walls[w].position;
}

void World::compute_contact_forces() {
  const double dt = settings.dt;
  const size_t np = contacts.size();
  double worst = 0;
#pragma omp parallel for schedule(static) reduction(max : worst)
  for (size_t k = 0; k < np; ++k) {
    Contact& c = contacts[k];
    ContactLoad& load = loads[k];
    const Vec3 d = sub_position[c.sub_b] - sub_position[c.sub_a];
    const double ra = sub_radius[c.sub_a], rb = sub_radius[c.sub_b];
    const double dist2 = d.squaredNorm();
    const double sum = ra + rb;
    if (dist2 >= sum * sum) {
      c.touching = 0;
      c.spring = Vec3::Zero();
      c.overlap = sum - std::sqrt(dist2);
      load.force = Vec3::Zero();
      load.friction_work = load.damping_work = 0;
      if (rolling_) couples[k] = Vec3::Zero();
      continue;
    }
    const double dist = std::sqrt(dist2);
    ContactGeometry g;
    g.normal = d / dist;
    g.overlap = sum - dist;
    load.point = sub_position[c.sub_a] + g.normal * (ra - 0.5 * g.overlap);
    const uint32_t ba = sub_body[c.sub_a], bb = sub_body[c.sub_b];
    const Vec3 va = velocity[ba] + ang_velocity[ba].cross(load.point - position[ba]);
    const Vec3 vb = velocity[bb] + ang_velocity[bb].cross(load.point - position[bb]);
    g.rel_velocity = vb - va;
    g.eff_mass = effective_mass(mass[ba], mass[bb]);
    g.eff_radius = ra * rb / sum;
    const ContactParams& params = pair_params[c.params];
    const ContactOutput out = contact_force(params, g, dt, c.spring);
    c.touching = 1;
    c.overlap = g.overlap;
    load.force = out.force;
    double plastic = out.friction_work;
    if (rolling_)
      plastic += rolling_moment(params, g, out.fn, ang_velocity[bb] - ang_velocity[ba], dt, couples[k]).plastic_work;
    load.friction_work = static_cast<float>(plastic);
    load.damping_work = static_cast<float>(out.damping_work);
    worst = std::max(worst, g.overlap / std::min(ra, rb));
  }

  // Wall contacts in blocks: each block also sums its forces on the walls, their work
  // and their touching contacts, while the records are in its core's cache; the block
  // sums are added in block order (deterministic; a serial pass over the records after
  // the parallel loop read half of them from the other core's cache).
  const size_t nw = wall_contacts.size();
  const size_t n_walls = walls.size();
  struct WallSum {
    Vec3 force = Vec3::Zero();  // on the wall
    double work = 0;            // J, by the wall on the particles this step
    double fn = 0;              // N, sum of the normal force magnitudes
    double fn_velocity = 0;     // N m/s, sum of normal force magnitude times body velocity
    int touching = 0;
  };
  // scratch of the calling thread, kept between steps: no allocation in the step once
  // sized (bound to references, which the parallel blocks share; a thread_local named
  // inside them would be each worker's own)
  thread_local std::vector<WallSum> wall_part_scratch;
  thread_local std::vector<double> wall_worst_scratch;
  std::vector<WallSum>& wall_part = wall_part_scratch;
  std::vector<double>& wall_worst = wall_worst_scratch;
  const size_t wall_blocks = (nw + kReductionBlock - 1) / kReductionBlock;
  wall_part.assign(wall_blocks * n_walls, WallSum{});
  wall_worst.assign(wall_blocks, 0.0);
  for_blocks(nw, [&](size_t begin, size_t end, size_t block) {
    WallSum* sums = &wall_part[block * n_walls];
    double block_worst = 0;
    for (size_t k = begin; k < end; ++k) {
      Contact& c = wall_contacts[k];
      ContactLoad& load = wall_loads[k];
      const Wall& w = walls[c.sub_b];
      const double r = sub_radius[c.sub_a];
      const Vec3& p = sub_position[c.sub_a];
      const double dist = (p[w.axis] - w.position) * w.normal_sign();
      if (dist >= r) {
        c.touching = 0;
        c.spring = Vec3::Zero();
        c.overlap = r - dist;
        load.force = Vec3::Zero();
        load.friction_work = load.damping_work = 0;
        if (rolling_) wall_couples[k] = Vec3::Zero();
        continue;
      }
      ContactGeometry g;
      g.normal = Vec3::Zero();
      g.normal[w.axis] = w.normal_sign();  // from the wall (A) into the particle (B)
      g.overlap = r - dist;
      load.point = p - g.normal * (r - 0.5 * g.overlap);
      const uint32_t b = sub_body[c.sub_a];
      Vec3 vw = Vec3::Zero();
      vw[w.axis] = w.velocity;
      g.rel_velocity = velocity[b] + ang_velocity[b].cross(load.point - position[b]) - vw;
      g.eff_mass = mass[b];
      g.eff_radius = r;
      const ContactParams& params = pair_params[c.params];
      const ContactOutput out = contact_force(params, g, dt, c.spring);
      c.touching = 1;
      c.overlap = g.overlap;
      load.force = out.force;  // on the particle
      double plastic = out.friction_work;
      if (rolling_)  // walls do not turn
        plastic += rolling_moment(params, g, out.fn, ang_velocity[b], dt, wall_couples[k]).plastic_work;
      load.friction_work = static_cast<float>(plastic);
      load.damping_work = static_cast<float>(out.damping_work);
      block_worst = std::max(block_worst, g.overlap / r);
      WallSum& ws = sums[c.sub_b];
      ws.force -= out.force;
      ws.work += out.force[w.axis] * w.velocity * dt;
      ws.fn += out.fn;
      ws.fn_velocity += out.fn * velocity[b][w.axis];
      ++ws.touching;
    }
    wall_worst[block] = block_worst;
  });
  for (double x : wall_worst) worst = std::max(worst, x);
  max_overlap_ratio_seen_ = worst;

  for (size_t i = 0; i < n_walls; ++i)
    if (walls[i].active) wall_force[i] = Vec3::Zero();  // an inactive wall's is its owner's
  std::fill(wall_contact_count.begin(), wall_contact_count.end(), 0);
  thread_local std::vector<WallSum> wall_total_scratch;
  std::vector<WallSum>& wall_total = wall_total_scratch;
  wall_total.assign(n_walls, WallSum{});
  for (size_t block = 0; block < wall_worst.size(); ++block)
    for (size_t i = 0; i < n_walls; ++i) {
      const WallSum& ws = wall_part[block * n_walls + i];
      wall_force[i] += ws.force;
      energy.wall_work += ws.work;
      wall_contact_count[i] += ws.touching;
      wall_total[i].fn += ws.fn;
      wall_total[i].fn_velocity += ws.fn_velocity;
    }
  for (size_t i = 0; i < n_walls; ++i)
    wall_contact_velocity[i] = wall_total[i].fn > 0 ? wall_total[i].fn_velocity / wall_total[i].fn : 0.0;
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
    if (e + kGatherPrefetch < n_entries) __builtin_prefetch(&loads[body_contact_entry_[e + kGatherPrefetch] >> 1]);
    // without a branch: a pair apart has zero force and work (and a finite point), so
    // it adds exact zeros; about half the candidates are apart, which a branch mispredicts
    const uint32_t entry = body_contact_entry_[e];
    const ContactLoad& c = loads[entry >> 1];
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
      t += ((entry & 1u) ? 1.0 : -1.0) * couples[entry >> 1];
    }
  for (uint32_t k = body_wall_start_[i]; k < body_wall_start_[i + 1]; ++k) {
    const ContactLoad& c = wall_loads[k];
    if (c.force.x() == 0 && c.force.y() == 0 && c.force.z() == 0) continue;
    f += c.force;
    t += (c.point - position[i]).cross(c.force);
    if (rolling_) t += wall_couples[k];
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

// Gathers each body's contact forces and advances it (one pass over the bodies: the
// forces are summed and used while the body's data is in cache).
void World::move_bodies() {
  const int n = body_count();
  const double dt = settings.dt;
  const Vec3 g = settings.gravity;
  const GlobalDamping model = settings.damping;
  const double alpha = settings.damping_coefficient;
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
          f_damp[k] = -alpha * std::abs(f[k]) * (v_old[k] > 0 ? 1.0 : (v_old[k] < 0 ? -1.0 : 0.0));
          t_damp[k] = -alpha * std::abs(t[k]) * (w_old[k] > 0 ? 1.0 : (w_old[k] < 0 ? -1.0 : 0.0));
        }
      } else if (model == GlobalDamping::viscous) {
        f_damp = -alpha * m * v_old;
        t_damp = -alpha * ang_momentum[i];
      }
      const Vec3 v_new = v_old + (dt / m) * (f + f_damp);
      velocity[i] = v_new;
      position[i] += dt * v_new;
      work.gravity += m * g.dot(0.5 * (v_old + v_new)) * dt;

      const Vec3 l_new = ang_momentum[i] + dt * (t + t_damp);
      ang_momentum[i] = l_new;
      const Vec3 inv_i = inertia[i].cwiseInverse();
      Quat q = orientation[i];
      Vec3 w_new;
      const bool isotropic = inertia[i][0] == inertia[i][1] && inertia[i][1] == inertia[i][2];
      if (isotropic) {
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
        rotate_about_axis(0, 0.5 * dt, inv_i, lb, q);
        rotate_about_axis(1, 0.5 * dt, inv_i, lb, q);
        rotate_about_axis(2, dt, inv_i, lb, q);
        rotate_about_axis(1, 0.5 * dt, inv_i, lb, q);
        rotate_about_axis(0, 0.5 * dt, inv_i, lb, q);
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

void World::check_health() const {
  if (max_overlap_ratio_seen_ <= settings.max_overlap_ratio) return;
  std::ostringstream msg;
  msg.precision(3);
  auto report = [&](const std::vector<Contact>& list, bool wall) -> bool {
    for (const Contact& c : list) {
      const double r = wall ? sub_radius[c.sub_a] : std::min(sub_radius[c.sub_a], sub_radius[c.sub_b]);
      if (c.touching && c.overlap / r > settings.max_overlap_ratio) {
        msg << "overlap of " << c.overlap / r << " radii between body " << sub_body[c.sub_a]
            << (wall ? " and wall " : " and body ")
            << (wall ? c.sub_b : sub_body[c.sub_b]) << " at step " << step_count
            << " (limit " << settings.max_overlap_ratio
            << "): the contacts are too soft for the load (raise the stiffness or lower the"
            << " loading rate) or the time step too large";
        return true;
      }
    }
    return false;
  };
  if (!report(contacts, false)) report(wall_contacts, true);
  throw InstabilityError(msg.str());
}

void World::check_energy_books(double factor) const {
  const Energy& e = energy;
  const double stored = e.kinetic_translation + e.kinetic_rotation + e.elastic;
  const double given = e.initial_kinetic + std::max(0.0, e.wall_work) + std::max(0.0, e.gravity_work) +
                       std::max(0.0, e.external_work);
  if (std::isfinite(stored) && stored <= factor * given + 1e-12) return;
  std::ostringstream msg;
  msg.precision(3);
  msg << "the stored energy grew to " << stored << " J at step " << step_count << " with " << given
      << " J given and worked in: ";
  const double critical = mass.empty() ? 0 : critical_time_step(1.0);
  if (critical > 0 && settings.dt > critical)
    msg << "the time step " << settings.dt << " s is " << settings.dt / critical
        << " times the critical step sqrt(m_min / K_max) = " << critical << " s";
  else
    msg << "the time step " << settings.dt << " s is below the critical " << critical
        << " s; look for overlaps at the start or a stiffness met too suddenly";
  throw InstabilityError(msg.str());
}

void World::step() {
  if (!finalized_) throw std::logic_error("World::step before finalize");
  if (step_count == 0) update_energy_state();  // the books open with the energy the bodies were given
  auto t0 = Clock::now();
  if (needs_rebuild()) rebuild_neighbours();
  timers.neighbours += seconds_since(t0);

  t0 = Clock::now();
  compute_contact_forces();
  timers.forces += seconds_since(t0);
  check_health();

  t0 = Clock::now();
  move_bodies();
  timers.bodies += seconds_since(t0);
  time += settings.dt;
  ++step_count;
}

size_t World::memory_bytes() const {
  size_t bytes = 0;
  auto add = [&](const auto& v) { bytes += v.capacity() * sizeof(v[0]); };
  add(position), add(orientation), add(velocity), add(ang_momentum), add(ang_velocity);
  add(force), add(torque), add(mass), add(inertia), add(body_template), add(body_material);
  add(first_sub), add(rotation_accum), add(friction_dissipated), add(contact_count);
  add(sub_position), add(sub_offset), add(sub_radius), add(sub_body);
  add(contacts), add(wall_contacts), add(loads), add(wall_loads), add(couples), add(wall_couples);
  add(ref_position_), add(turn_since_rebuild_);
  add(body_reach_), add(body_contact_start_), add(body_contact_entry_), add(body_wall_start_);
  return bytes;
}

void World::update_energy_state() {
  double kt = 0, kr = 0, el = 0;
  for (int i = 0; i < body_count(); ++i) {
    kt += 0.5 * mass[i] * velocity[i].squaredNorm();
    kr += 0.5 * ang_velocity[i].dot(ang_momentum[i]);
  }
  auto elastic = [&](const Contact& c, double eff_radius) {
    if (!c.touching) return 0.0;
    const ContactParams& p = pair_params[c.params];
    if (p.model == ContactModel::linear)
      return 0.5 * p.kn * c.overlap * c.overlap + (p.ks > 0 ? 0.5 * c.spring.squaredNorm() / p.ks : 0.0);
    const double a = std::sqrt(eff_radius * c.overlap);
    return 8.0 / 15.0 * p.e_star * a * c.overlap * c.overlap +
           0.5 * c.spring.squaredNorm() / (8 * p.g_star * a);
  };
  // the rolling springs: M^2 / (2 Kr)
  auto rolling = [&](const Contact& c, const Vec3& m, double eff_radius) {
    if (!c.touching) return 0.0;
    const double kr = rolling_stiffness(pair_params[c.params], eff_radius, c.overlap);
    return kr > 0 ? 0.5 * m.squaredNorm() / kr : 0.0;
  };
  for (size_t k = 0; k < contacts.size(); ++k) {
    const Contact& c = contacts[k];
    const double ra = sub_radius[c.sub_a], rb = sub_radius[c.sub_b];
    el += elastic(c, ra * rb / (ra + rb));
    if (rolling_) el += rolling(c, couples[k], ra * rb / (ra + rb));
  }
  for (size_t k = 0; k < wall_contacts.size(); ++k) {
    const Contact& c = wall_contacts[k];
    el += elastic(c, sub_radius[c.sub_a]);
    if (rolling_) el += rolling(c, wall_couples[k], sub_radius[c.sub_a]);
  }
  energy.kinetic_translation = kt;
  energy.kinetic_rotation = kr;
  energy.elastic = el;
  if (step_count == 0) energy.initial_kinetic = kt + kr;
}

}  // namespace granlab
