// engine/thread_clock.hpp -- how long each OpenMP thread works inside the step's
// parallel loops: the measure of the worker's idle share (benchmarks/bench_cases).
//
// Off by default, and then a BusySpan costs one relaxed load. When on, a BusySpan made
// at the start of a thread's part of a parallel region (before an `omp for nowait`)
// adds the seconds until its end, before the region's closing barrier, to that thread's
// busy time: time spent waiting at that barrier, or spinning while the master runs the
// step's serial parts, is not work. Over a span of wall time W on n threads, thread t's
// idle share is 1 - busy_t / W. The loops it covers: the contact forces of the pairs and
// of the walls, the gather and integration of the bodies, the sub-sphere positions, the
// neighbour search and the new contact records of a rebuild.
// Nothing it measures changes a result.
#pragma once

#include <vector>

namespace granlab::thread_clock {

// The parallel loops it tells apart.
enum class Loop { pairs, walls, bodies, sub_positions, search, records };
inline constexpr int kLoops = 6;
const char* loop_name(Loop l);

// Starts (or stops) measuring, and sets every thread's busy time to zero.
void enable(bool on);
bool enabled();
// Busy seconds per thread (index: omp_get_thread_num()) since enable(true), in one loop
// or in all.
std::vector<double> busy_seconds(Loop l);
std::vector<double> busy_seconds();

class BusySpan {
 public:
  explicit BusySpan(Loop l);
  ~BusySpan();
  BusySpan(const BusySpan&) = delete;
  BusySpan& operator=(const BusySpan&) = delete;

 private:
  double start_ = -1;  // omp_get_wtime() at the start; < 0 when not measuring
  Loop loop_;
};

}  // namespace granlab::thread_clock
