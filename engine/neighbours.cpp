// engine/neighbours.cpp -- the neighbour list: when to rebuild it, and the rebuild (cell
// grid, candidate pairs, history carried over, the body -> contact index).
#include "world.hpp"

#include "thread_clock.hpp"

#include <algorithm>
#include <array>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace granlab {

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
    const thread_clock::BusySpan span(thread_clock::Loop::search);
    int tid = 0;
#ifdef _OPENMP
    tid = omp_get_thread_num();
#endif
    std::vector<uint64_t>& pk = pair_keys[tid];
    std::vector<uint64_t>& wk = wall_keys[tid];
    std::vector<uint64_t> local;
    // schedule(static): thread t gets the t-th contiguous block of bodies, so joining
    // the thread buffers in thread order gives the keys sorted for any thread count
#pragma omp for schedule(static) nowait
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
  rebuild_list(pairs, pair_keys, false);  // with the pairs' dense index
  rebuild_list(wall_contacts, wall_keys, true);

  // 4. body -> contacts index, in key order for a fixed summation order
  body_contact_start_.assign(n + 1, 0);
  for (const Contact& c : pairs) {
    ++body_contact_start_[sub_body[c.sub_a] + 1];
    ++body_contact_start_[sub_body[c.sub_b] + 1];
  }
  for (int i = 0; i < n; ++i) body_contact_start_[i + 1] += body_contact_start_[i];
  body_contact_entry_.resize(body_contact_start_[n]);
  {
    std::vector<uint32_t> fill(body_contact_start_.begin(), body_contact_start_.end() - 1);
    for (uint32_t c = 0; c < pairs.size(); ++c) {
      body_contact_entry_[fill[sub_body[pairs[c].sub_a]]++] = c << 1;
      body_contact_entry_[fill[sub_body[pairs[c].sub_b]]++] = (c << 1) | 1u;
    }
  }
  body_wall_start_.assign(n + 1, 0);
  for (const Contact& c : wall_contacts) ++body_wall_start_[sub_body[c.sub_a] + 1];
  for (int i = 0; i < n; ++i) body_wall_start_[i + 1] += body_wall_start_[i];

  set_balances();
  ref_position_ = position;
  turn_since_rebuild_.assign(n, 0.0);
  max_displacement_ = 0;
  wall_ref_.resize(walls.size());
  for (size_t w = 0; w < walls.size(); ++w) wall_ref_[w] = walls[w].position;
}

void World::index_pairs() {
  const size_t np = pairs.size();
  pair_subs_.resize(np);
  pair_touching_.resize(np);
  for (size_t k = 0; k < np; ++k) {
    pair_subs_[k] = {pairs[k].sub_a, pairs[k].sub_b};
    pair_touching_[k] = pairs[k].touching != 0;
  }
}

// New records for the candidate keys (each thread's, in thread order: sorted), with the
// history (spring, couple) of the keys that were candidates before, and their loads
// zeroed; for the pairs also their dense index (pair_subs_, pair_touching_), all in one
// parallel pass. Each thread finds the old records of its consecutive run by one binary
// search and then a merge walk (both lists sorted by key): the same records as a search
// for each (which, with the serial passes this one replaced, took three quarters of the
// time of the candidates' search on bench_cases a).
void World::rebuild_list(ContactList& list, const std::vector<std::vector<uint64_t>>& keys, bool wall) {
  std::vector<size_t> key_start(keys.size() + 1, 0);
  for (size_t t = 0; t < keys.size(); ++t) key_start[t + 1] = key_start[t] + keys[t].size();
  const size_t total = key_start.back();
  std::vector<Contact> fresh(total);
  std::vector<Vec3> fresh_couple;
  if (rolling_) fresh_couple.resize(total);
  list.loads.reserve(total);  // exactly (a resize alone would grow the capacity by half again or more)
  list.loads.resize(total);
  if (!wall) pair_subs_.resize(total), pair_touching_.resize(total);
  const std::vector<Contact>& old = list.records;
  const ContactLoad zero_load{Vec3::Zero(), Vec3::Zero(), 0.0f, 0.0f};
#pragma omp parallel
  {
    const thread_clock::BusySpan span(thread_clock::Loop::records);
    int t = 0, threads = 1;
#ifdef _OPENMP
    t = omp_get_thread_num();
    threads = omp_get_num_threads();
#endif
    const size_t c0 = total * t / threads, c1 = total * (t + 1) / threads;
    // the key list holding record c0, and the old records from the first key of the run
    size_t list_of = 0;
    while (list_of + 1 < keys.size() && key_start[list_of + 1] <= c0) ++list_of;
    auto it = old.begin();
    if (c0 < c1) {
      const uint64_t first_key = keys[list_of][c0 - key_start[list_of]];
      it = std::lower_bound(old.begin(), old.end(), first_key, [](const Contact& x, uint64_t key) { return x.key < key; });
    }
    for (size_t c = c0; c < c1; ++c) {
      while (c >= key_start[list_of + 1]) ++list_of;
      const uint64_t key = keys[list_of][c - key_start[list_of]];
      Contact& r = fresh[c];
      while (it != old.end() && it->key < key) ++it;
      if (it != old.end() && it->key == key) {
        r = *it;
        if (rolling_) fresh_couple[c] = list.couples[it - old.begin()];
      } else {
        r.key = key;
        r.sub_a = wall ? static_cast<uint32_t>(key >> 8) : static_cast<uint32_t>(key >> 32);
        r.sub_b = wall ? static_cast<uint32_t>(key & 0xff) : static_cast<uint32_t>(key & 0xffffffffu);
        const int ma = body_material[sub_body[r.sub_a]];
        const int mb = wall ? walls[r.sub_b].material : body_material[sub_body[r.sub_b]];
        r.params = static_cast<uint32_t>(ma * materials.size() + mb);
        r.touching = 0;
        r.spring = Vec3::Zero();
        r.overlap = 0;
        if (rolling_) fresh_couple[c] = Vec3::Zero();
      }
      list.loads[c] = zero_load;
      if (!wall) pair_subs_[c] = {r.sub_a, r.sub_b}, pair_touching_[c] = r.touching != 0;
    }
  }
  list.records.swap(fresh);
  list.couples.swap(fresh_couple);
}

}  // namespace granlab
