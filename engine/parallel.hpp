// engine/parallel.hpp -- OpenMP helpers whose results do not depend on the thread count.
#pragma once

#include "thread_clock.hpp"

#include <cstddef>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace granlab {

// Fixed block length of the deterministic reductions: block sums are formed in
// parallel and added in block order, so the result is the same for any thread count.
inline constexpr std::size_t kReductionBlock = 64;

// The work of a parallel loop over blocks shared by cost rather than by count: the
// prefix sums of an estimate of each block's cost, from which each thread takes the
// consecutive blocks whose cost sum is its share (blocks whole). The results of a loop
// whose blocks are independent (and whose block sums are added in block order) do not
// depend on who ran which block, so a balance changes the time, never a bit.
class BlockBalance {
 public:
  // From one cost per block (>= 0); an empty vector is the even split by count.
  void set(const std::vector<double>& block_cost) {
    prefix_.assign(block_cost.size() + 1, 0.0);
    for (std::size_t b = 0; b < block_cost.size(); ++b) prefix_[b + 1] = prefix_[b] + block_cost[b];
  }
  // The blocks [first, last) of thread t of T, for a loop of `blocks` blocks: by cost
  // when the balance was made for that many blocks and has a cost, else by count.
  void range(std::size_t blocks, int t, int T, std::size_t& first, std::size_t& last) const {
    if (prefix_.size() != blocks + 1 || !(prefix_.back() > 0)) {
      first = blocks * t / T;
      last = blocks * (t + 1) / T;
      return;
    }
    first = boundary(t, T);
    last = boundary(t + 1, T);
  }

 private:
  // the first block whose cost starts at or past the share t / T of the total
  std::size_t boundary(int t, int T) const {
    const std::size_t blocks = prefix_.size() - 1;
    if (t >= T) return blocks;
    const double target = prefix_.back() * t / T;
    std::size_t lo = 0, hi = blocks;
    while (lo < hi) {
      const std::size_t mid = (lo + hi) / 2;
      if (prefix_[mid] < target) lo = mid + 1;
      else hi = mid;
    }
    return lo;
  }
  std::vector<double> prefix_;
};

// Calls fn(begin, end, block) for consecutive blocks of [0, n) of kReductionBlock items
// in parallel, each thread a consecutive run of blocks (shared by `balance` when given,
// else by count), and returns the number of blocks; `loop` names it to the thread clock.
template <class Fn>
std::size_t for_blocks(std::size_t n, thread_clock::Loop loop, const BlockBalance* balance, Fn&& fn) {
  const std::size_t blocks = (n + kReductionBlock - 1) / kReductionBlock;
  static const BlockBalance by_count;
  const BlockBalance& share = balance ? *balance : by_count;
#pragma omp parallel
  {
    const thread_clock::BusySpan span(loop);
    int t = 0, threads = 1;
#ifdef _OPENMP
    t = omp_get_thread_num();
    threads = omp_get_num_threads();
#endif
    std::size_t first = 0, last = 0;
    share.range(blocks, t, threads, first, last);
    for (std::size_t b = first; b < last; ++b) {
      const std::size_t begin = b * kReductionBlock;
      const std::size_t end = begin + kReductionBlock < n ? begin + kReductionBlock : n;
      fn(begin, end, b);
    }
  }
  return blocks;
}

// Sum of per-block partial values in block order.
template <class T>
T ordered_sum(const std::vector<T>& partial, T zero) {
  for (const T& p : partial) zero += p;
  return zero;
}

}  // namespace granlab
