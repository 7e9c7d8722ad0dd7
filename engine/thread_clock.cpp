// engine/thread_clock.cpp -- see thread_clock.hpp.
#include "thread_clock.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>

namespace granlab::thread_clock {

namespace {

constexpr int kMaxThreads = 256;

// one cache line per thread, so that the threads' additions never share one
struct alignas(64) Slot {
  double seconds = 0;
};

std::atomic<bool> on{false};
Slot slots[kLoops][kMaxThreads];

}  // namespace

const char* loop_name(Loop l) {
  static const char* const names[kLoops] = {"pairs", "walls", "bodies", "sub_positions", "search", "records"};
  return names[static_cast<int>(l)];
}

void enable(bool state) {
  for (auto& loop : slots)
    for (Slot& s : loop) s.seconds = 0;
  on.store(state, std::memory_order_relaxed);
}

bool enabled() { return on.load(std::memory_order_relaxed); }

std::vector<double> busy_seconds(Loop l) {
  const int n = std::min(kMaxThreads, omp_get_max_threads());
  std::vector<double> out(n);
  for (int t = 0; t < n; ++t) out[t] = slots[static_cast<int>(l)][t].seconds;
  return out;
}

std::vector<double> busy_seconds() {
  std::vector<double> out = busy_seconds(Loop::pairs);
  for (int l = 1; l < kLoops; ++l) {
    const std::vector<double> b = busy_seconds(static_cast<Loop>(l));
    for (size_t t = 0; t < out.size(); ++t) out[t] += b[t];
  }
  return out;
}

BusySpan::BusySpan(Loop l) : loop_(l) {
  if (on.load(std::memory_order_relaxed)) start_ = omp_get_wtime();
}

BusySpan::~BusySpan() {
  if (start_ < 0) return;
  const int t = omp_get_thread_num();
  if (t < kMaxThreads) slots[static_cast<int>(loop_)][t].seconds += omp_get_wtime() - start_;
}

}  // namespace granlab::thread_clock
