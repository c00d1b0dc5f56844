// parallel_for over [0, N): the batch entry points' replacement for numba's prange.
//
// Threads are started per call (no pool survives a fork of the process, and none is left
// running at interpreter exit); callers use it only for batches large enough that the ~30 us
// of starting a thread is small against the work. The count is the CPUs this process may run
// on (sched_getaffinity), or DH_KINEMATICS_NUM_THREADS.
#pragma once

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <thread>
#include <vector>

namespace dhk {

inline long available_threads() {
  if (const char* env = std::getenv("DH_KINEMATICS_NUM_THREADS")) {
    long v = std::strtol(env, nullptr, 10);
    if (v >= 1) return v;
  }
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof(set), &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

constexpr long MAX_CHUNKS = 64;

// Run fn(chunk, lo, hi) over up to MAX_CHUNKS chunks of [0, N), serially below min_parallel.
// Returns false if some chunk threw (out of memory for its scratch arrays); every chunk
// still ran or was attempted. A thread that cannot be started leaves its share to the others.
template <class F>
bool parallel_for(long N, long min_parallel, F&& fn) {
  long chunks = N < min_parallel ? 1 : std::min(MAX_CHUNKS, N);
  long step = chunks > 0 ? (N + chunks - 1) / chunks : 0;
  std::atomic<long> next{0};
  std::atomic<bool> failed{false};
  auto work = [&]() {
    for (;;) {
      long c = next.fetch_add(1);
      if (c >= chunks) return;
      try {
        fn(c, c * step, std::min(N, (c + 1) * step));
      } catch (...) {
        failed = true;
      }
    }
  };
  long n_threads = std::min(available_threads(), chunks);
  std::vector<std::thread> threads;
  for (long t = 1; t < n_threads; ++t) {
    try {
      threads.emplace_back(work);
    } catch (...) {
      break;
    }
  }
  work();
  for (auto& t : threads) t.join();
  return !failed;
}

}  // namespace dhk
