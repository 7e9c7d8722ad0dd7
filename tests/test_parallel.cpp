// The engine's parallel loops: work shared by cost (engine/parallel.hpp) and the clock
// of each thread's work (engine/thread_clock.hpp).
#include "engine/parallel.hpp"
#include "engine/thread_clock.hpp"

#include <catch2/catch.hpp>

#include <omp.h>

#include <numeric>
#include <vector>

using namespace granlab;

TEST_CASE("a block balance gives each thread consecutive whole blocks of about its share of the cost", "[parallel]") {
  // 40 blocks: the first ten cost 5 each, the rest 1 (80 in all)
  std::vector<double> cost(40, 1.0);
  for (int b = 0; b < 10; ++b) cost[b] = 5;
  BlockBalance balance;
  balance.set(cost);
  for (int T : {1, 2, 3, 4}) {
    INFO(T << " threads");
    size_t next = 0;
    for (int t = 0; t < T; ++t) {
      size_t first = 0, last = 0;
      balance.range(40, t, T, first, last);
      CHECK(first == next);  // consecutive, no gap and no overlap
      next = last;
      const double share = std::accumulate(cost.begin() + first, cost.begin() + last, 0.0);
      CHECK(std::abs(share - 80.0 / T) <= 5);  // within the largest block of the share
    }
    CHECK(next == 40);
  }
  // two threads: the first takes the eight dear blocks (40), the second the rest
  size_t first = 0, last = 0;
  balance.range(40, 0, 2, first, last);
  CHECK(last == 8);
  // made for another loop length, or with no cost: by count
  balance.range(41, 1, 2, first, last);
  CHECK(first == 20);
  CHECK(last == 41);
  BlockBalance none;
  none.range(10, 0, 2, first, last);
  CHECK(last == 5);
}

TEST_CASE("a balanced loop visits every block once, and the thread clock counts its work only when on", "[parallel]") {
  std::vector<double> cost(100);
  for (int b = 0; b < 100; ++b) cost[b] = 1 + b % 7;
  BlockBalance balance;
  balance.set(cost);
  const size_t n = 100 * kReductionBlock - 3;
  // written by the threads, checked after the loop (Catch's assertions are not thread-safe)
  std::vector<int> visits(100, 0);
  std::vector<size_t> begins(100), ends(100);
  omp_set_num_threads(2);
  thread_clock::enable(true);
  const size_t blocks = for_blocks(n, thread_clock::Loop::bodies, &balance, [&](size_t begin, size_t end, size_t block) {
    ++visits[block];
    begins[block] = begin;
    ends[block] = end;
    volatile double x = 0;
    for (int k = 0; k < 20000; ++k) x = x + k;
  });
  const std::vector<double> busy = thread_clock::busy_seconds(thread_clock::Loop::bodies);
  thread_clock::enable(false);
  CHECK(blocks == 100);
  for (size_t b = 0; b < 100; ++b) {
    CHECK(visits[b] == 1);
    CHECK(begins[b] == b * kReductionBlock);
    CHECK(ends[b] == std::min(n, (b + 1) * kReductionBlock));
  }
  REQUIRE(!busy.empty());
  CHECK(busy[0] > 0);
  CHECK(thread_clock::busy_seconds(thread_clock::Loop::pairs)[0] == 0);
  // off: nothing is counted
  for_blocks(n, thread_clock::Loop::bodies, nullptr, [&](size_t, size_t, size_t) {});
  for (double s : thread_clock::busy_seconds()) CHECK(s == 0);
}
