// engine/contacts.cpp -- the force phase: the contact law on every candidate record,
// sub-sphere pairs and sub-spheres on walls alike (one kernel, two geometries), and the
// walls' forces, work and contact counts.
#include "world.hpp"

#include "parallel.hpp"
#include "thread_clock.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <cmath>

namespace granlab {

namespace {

// A candidate apart: no force, no history (its spring and couple are dropped). One apart
// already has them zero (a rebuild zeroes every load), so nothing of it is written: most
// candidates are apart, and a store into each of their records (their gap, once kept and
// never read) made every record's cache line dirty on every step.
inline void separate(Contact& c, ContactLoad& load, Vec3* couple) {
  if (!c.touching) return;
  c.touching = 0;
  c.spring = Vec3::Zero();
  c.overlap = 0;
  load.force = Vec3::Zero();
  load.friction_work = load.damping_work = 0;
  if (couple) *couple = Vec3::Zero();
}

// A candidate touching, in the geometry g (load.point set), whose contact law gave
// `out` (force, spring, dissipation) and whose rolling spring (if any) dissipated
// `rolling_work`: its records.
inline void record_touch(Contact& c, ContactLoad& load, const ContactGeometry& g, const ContactOutput& out,
                         double rolling_work) {
  c.touching = 1;
  c.overlap = g.overlap;
  load.force = out.force;
  load.friction_work = static_cast<float>(out.friction_work + rolling_work);
  load.damping_work = static_cast<float>(out.damping_work);
}

// A candidate touching: the contact law, with a couple its rolling spring under the
// relative angular velocity rel_omega (of the side the force acts on, less the other's),
// then its records.
inline ContactOutput touch(Contact& c, ContactLoad& load, Vec3* couple, const ContactParams& params,
                           const ContactGeometry& g, const Vec3& rel_omega, double dt) {
  const ContactOutput out = contact_force(params, g, dt, c.spring);
  const double rolling_work = couple ? rolling_moment(params, g, out.fn, rel_omega, dt, *couple).plastic_work : 0.0;
  record_touch(c, load, g, out, rolling_work);
  return out;
}

}  // namespace

// Pairs are taken in chunks of this many records per scheduling unit; inside a chunk the
// touching ones go through the contact law two at a time (contact_force_lanes).
constexpr size_t kPairChunk = 512;

// The estimated cost of the work per item, in units of a candidate pair that does not
// touch (the distance test alone); measured on bench_cases a and b, where the two halves
// of the body index differed by 29 % in contact entries and 54 % in touching ones.
constexpr double kTouchingPairCost = 9;   // the contact law and its records
constexpr double kBodyCost = 30;          // a body's integration
constexpr double kTouchingEntryCost = 3;  // a touching contact's load in the gather

void World::set_balances() {
  const size_t np = pairs.size();
  std::vector<double> cost((np + kPairChunk - 1) / kPairChunk, 0.0);
  for (size_t k = 0; k < np; ++k) cost[k / kPairChunk] += 1 + kTouchingPairCost * pairs[k].touching;
  pair_balance_.set(cost);
  const size_t n = static_cast<size_t>(body_count());
  cost.assign((n + kReductionBlock - 1) / kReductionBlock, 0.0);
  for (size_t i = 0; i < n; ++i) {
    const double entries = (body_contact_start_[i + 1] - body_contact_start_[i]) + (body_wall_start_[i + 1] - body_wall_start_[i]);
    const double touching = i < contact_count.size() ? contact_count[i] : 0;
    cost[i / kReductionBlock] += kBodyCost + entries + kTouchingEntryCost * touching;
  }
  body_balance_.set(cost);
}

// A block's sums on one wall (wall_contact_block).
struct World::WallSum {
  Vec3 force = Vec3::Zero();  // on the wall
  double work = 0;            // J, by the wall on the particles this step
  double fn = 0;              // N, sum of the normal force magnitudes
  double fn_velocity = 0;     // N m/s, sum of normal force magnitude times body velocity
  int touching = 0;
};

std::vector<World::WallSum>& World::wall_scratch(int which) {
  thread_local std::vector<WallSum> scratch[2];
  return scratch[which];
}

// The pairs and then the wall contacts, in one parallel region: a thread done with its
// pairs goes on to its wall blocks without waiting at a barrier between the two (they
// write apart and read only the poses and velocities), and the step forks its threads
// once for both. The worst overlap ratio is a maximum, the same for any order.
void World::compute_contact_forces() {
  const double dt = settings.dt;
  const size_t np = pairs.size();
  if (pair_subs_.size() != np) index_pairs();
  uint8_t* const touched = pair_touching_.data();
  const std::array<uint32_t, 2>* const subs = pair_subs_.data();
  const size_t chunks = (np + kPairChunk - 1) / kPairChunk;
  const size_t wall_blocks = (wall_contacts.size() + kReductionBlock - 1) / kReductionBlock;
  std::vector<WallSum>& wall_sums = wall_scratch(0);  // each block's sums on each wall
  wall_sums.assign(wall_blocks * walls.size(), WallSum{});
  WallSum* const sums = wall_sums.data();
  double worst = 0;
#pragma omp parallel reduction(max : worst)
  {
    int thread = 0, threads = 1;
#ifdef _OPENMP
    thread = omp_get_thread_num();
    threads = omp_get_num_threads();
#endif
    {  // the pairs
      const thread_clock::BusySpan span(thread_clock::Loop::pairs);
      // each thread a consecutive run of chunks, shared by their cost (pair_balance_)
      size_t first = 0, last = 0;
      pair_balance_.range(chunks, thread, threads, first, last);
      for (size_t chunk = first; chunk < last; ++chunk) {
        // L touching pairs k[l], their centre-to-centre vectors and squared distances: the
        // geometry, the law and the records, each step lane by lane
        auto touch_lanes = [&]<int L>(const size_t (&k)[L], const Vec3 (&d)[L], const double (&dist2)[L]) {
          ContactGeometry g[L];
          const ContactParams* params[L];
          const ContactGeometry* geom[L];
          Vec3* springs[L];
          ContactOutput out[L];
          for (int l = 0; l < L; ++l) {
            Contact& c = pairs[k[l]];
            ContactLoad& load = pairs.loads[k[l]];
            const double ra = sub_radius[c.sub_a], rb = sub_radius[c.sub_b];
            const double sum = ra + rb;
            const double dist = std::sqrt(dist2[l]);
            g[l].normal = d[l] / dist;
            g[l].overlap = sum - dist;
            load.point = sub_position[c.sub_a] + g[l].normal * (ra - 0.5 * g[l].overlap);
            const uint32_t ba = sub_body[c.sub_a], bb = sub_body[c.sub_b];
            const Vec3 va = velocity[ba] + ang_velocity[ba].cross(load.point - position[ba]);
            const Vec3 vb = velocity[bb] + ang_velocity[bb].cross(load.point - position[bb]);
            g[l].rel_velocity = vb - va;
            g[l].eff_mass = effective_mass(mass[ba], mass[bb]);
            g[l].eff_radius = ra * rb / sum;
            params[l] = &pair_params[c.params];
            geom[l] = &g[l];
            springs[l] = &c.spring;
          }
          contact_force_lanes<L>(params, geom, dt, springs, out);
          double rolling_work[L] = {};
          if (rolling_) {
            double fn[L];
            Vec3 rel_omega[L];
            Vec3* couples[L];
            for (int l = 0; l < L; ++l) {
              const Contact& c = pairs[k[l]];
              fn[l] = out[l].fn;
              rel_omega[l] = ang_velocity[sub_body[c.sub_b]] - ang_velocity[sub_body[c.sub_a]];
              couples[l] = &pairs.couples[k[l]];
            }
            rolling_moment_lanes<L>(params, geom, fn, rel_omega, dt, couples, rolling_work);
          }
          for (int l = 0; l < L; ++l) {
            Contact& c = pairs[k[l]];
            record_touch(c, pairs.loads[k[l]], g[l], out[l], rolling_work[l]);
            worst = std::max(worst, g[l].overlap / std::min(sub_radius[c.sub_a], sub_radius[c.sub_b]));
          }
        };
        // the chunk's touching candidates listed first, in their order, without a branch
        // on whether they touch (a third of a clump packing's candidates do, in no pattern
        // a predictor learns: a mispredicted skip per candidate cost more than the list),
        // then their law two at a time
        size_t list_k[kPairChunk];
        Vec3 list_d[kPairChunk];
        double list_dist2[kPairChunk];
        size_t listed = 0;
        const size_t begin = chunk * kPairChunk, end = std::min(np, begin + kPairChunk);
        for (size_t k = begin; k < end; ++k) {
          const uint32_t a = subs[k][0], b = subs[k][1];
          const Vec3 d = sub_position[b] - sub_position[a];
          const double sum = sub_radius[a] + sub_radius[b];
          const double dist2 = d.squaredNorm();
          const bool touch = !(dist2 >= sum * sum);
          // a pair that met or parted this step (rare: the branch is mostly right); the flag
          // is stored only then, so that its cache line stays clean in the other core's
          // cache, which reads it in the gather
          if (touched[k] != touch) {
            if (!touch) separate(pairs[k], pairs.loads[k], rolling_ ? &pairs.couples[k] : nullptr);
            touched[k] = touch;
          }
          list_k[listed] = k, list_d[listed] = d, list_dist2[listed] = dist2;
          listed += touch;
        }
        size_t j = 0;
        for (; j + 2 <= listed; j += 2) {
          const size_t k2[2] = {list_k[j], list_k[j + 1]};
          const Vec3 d2[2] = {list_d[j], list_d[j + 1]};
          const double dist2_2[2] = {list_dist2[j], list_dist2[j + 1]};
          touch_lanes.template operator()<2>(k2, d2, dist2_2);
        }
        if (j < listed) {
          const size_t k1[1] = {list_k[j]};
          const Vec3 d1[1] = {list_d[j]};
          const double dist2_1[1] = {list_dist2[j]};
          touch_lanes.template operator()<1>(k1, d1, dist2_1);
        }
      }
    }
    // the wall blocks, shared by count
    const thread_clock::BusySpan span(thread_clock::Loop::walls);
    const size_t first = wall_blocks * thread / threads, last = wall_blocks * (thread + 1) / threads;
    for (size_t block = first; block < last; ++block)
      worst = std::max(worst, wall_contact_block(block, sums + block * walls.size()));
  }
  max_overlap_ratio_seen_ = worst;
  sum_wall_blocks();
}

// Wall contacts in blocks: each block also sums its forces on the walls, their work
// and their touching contacts, while the records are in its core's cache; the block
// sums are added in block order (deterministic; a serial pass over the records after
// the parallel loop read half of them from the other core's cache). The blocks' sums
// live in scratch of the thread that calls the force phase, kept between steps (no
// allocation in the step once sized), which its threads share.
double World::wall_contact_block(size_t block, WallSum* sums) {
  const double dt = settings.dt;
  const size_t nw = wall_contacts.size();
  const size_t begin = block * kReductionBlock, end = std::min(nw, begin + kReductionBlock);
  double block_worst = 0;
  for (size_t k = begin; k < end; ++k) {
    Contact& c = wall_contacts[k];
    ContactLoad& load = wall_contacts.loads[k];
    Vec3* couple = rolling_ ? &wall_contacts.couples[k] : nullptr;
    const Wall& w = walls[c.sub_b];
    const double r = sub_radius[c.sub_a];
    const Vec3& p = sub_position[c.sub_a];
    const double dist = (p[w.axis] - w.position) * w.normal_sign();
    if (dist >= r) {
      separate(c, load, couple);
      continue;
    }
    ContactGeometry g;
    g.normal = Vec3::Zero();
    g.normal[w.axis] = w.normal_sign();  // from the wall into the sub-sphere
    g.overlap = r - dist;
    load.point = p - g.normal * (r - 0.5 * g.overlap);
    const uint32_t b = sub_body[c.sub_a];
    Vec3 vw = Vec3::Zero();
    vw[w.axis] = w.velocity;
    g.rel_velocity = velocity[b] + ang_velocity[b].cross(load.point - position[b]) - vw;
    g.eff_mass = mass[b];
    g.eff_radius = r;
    // walls do not turn
    const ContactOutput out = touch(c, load, couple, pair_params[c.params], g, ang_velocity[b], dt);
    block_worst = std::max(block_worst, g.overlap / r);
    WallSum& ws = sums[c.sub_b];
    ws.force -= out.force;
    ws.work += out.force[w.axis] * w.velocity * dt;
    ws.fn += out.fn;
    ws.fn_velocity += out.fn * velocity[b][w.axis];
    ++ws.touching;
  }
  return block_worst;
}

void World::sum_wall_blocks() {
  const size_t n_walls = walls.size();
  const std::vector<WallSum>& wall_part = wall_scratch(0);
  const size_t blocks = n_walls ? wall_part.size() / n_walls : 0;
  std::fill(wall_force.begin(), wall_force.end(), Vec3::Zero());
  std::fill(wall_contact_count.begin(), wall_contact_count.end(), 0);
  std::vector<WallSum>& wall_total = wall_scratch(1);
  wall_total.assign(n_walls, WallSum{});
  for (size_t block = 0; block < blocks; ++block)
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

}  // namespace granlab
