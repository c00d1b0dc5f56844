// parallel_for over [0, N): the batch entry points' replacement for numba's prange.
//
// A process-wide pool of worker threads, started on first use, sleeps on a condition variable
// between batches (starting a thread per call cost ~0.1 ms here, more than a batch of a
// thousand FK configurations takes). One batch uses the pool at a time; a call that finds it
// busy (another Python thread's batch, the GIL being released) runs on its own thread instead
// of waiting. A forked child starts a new pool (the parent's threads do not exist there). The
// thread count is the CPUs this process may run on when it first splits a batch
// (sched_getaffinity), or DH_KINEMATICS_NUM_THREADS.
#pragma once

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace dhk {

// Read once: a syscall per batch would cost more than a small batch's arithmetic.
inline long available_threads() {
  static const long threads = [] {
    if (const char* env = std::getenv("DH_KINEMATICS_NUM_THREADS")) {
      long v = std::strtol(env, nullptr, 10);
      if (v >= 1) return v;
    }
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof(set), &set) == 0) return static_cast<long>(
        std::max(1, CPU_COUNT(&set)));
    return static_cast<long>(std::max(1u, std::thread::hardware_concurrency()));
  }();
  return threads;
}

class Pool {
 public:
  // Run work() on up to `threads` threads (the caller's among them) until every copy returns;
  // false if the pool was busy and work() ran on the caller alone.
  bool run(long threads, const std::function<void()>& work) {
    std::unique_lock<std::mutex> use(use_, std::try_to_lock);
    if (!use.owns_lock()) {
      work();
      return false;
    }
    long helpers = std::min(threads - 1, start_workers(threads - 1));
    {
      std::lock_guard<std::mutex> lk(m_);
      job_ = &work;
      wanted_ = helpers;
      pending_ = helpers;
      ++generation_;
    }
    wake_.notify_all();
    work();
    std::unique_lock<std::mutex> lk(m_);
    done_.wait(lk, [&] { return pending_ == 0; });
    job_ = nullptr;
    return true;
  }

 private:
  long start_workers(long want) {        // with use_ held
    while (static_cast<long>(workers_.size()) < want) {
      try {
        workers_.emplace_back([this] { loop(); });
        workers_.back().detach();
      } catch (...) {
        break;                            // fewer threads: the others take the share
      }
    }
    return static_cast<long>(workers_.size());
  }

  void loop() {
    long seen = 0;
    std::unique_lock<std::mutex> lk(m_);
    for (;;) {
      wake_.wait(lk, [&] { return generation_ != seen && wanted_ > 0; });
      seen = generation_;
      --wanted_;
      const std::function<void()>* job = job_;
      lk.unlock();
      (*job)();
      lk.lock();
      if (--pending_ == 0) done_.notify_one();
    }
  }

  std::mutex use_, m_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> workers_;
  const std::function<void()>* job_ = nullptr;
  long generation_ = 0, wanted_ = 0, pending_ = 0;
};

inline Pool*& pool_slot() {
  static Pool* pool = nullptr;
  return pool;
}

// The process's pool. Never destroyed: its detached workers sleep until the process exits;
// a forked child drops the parent's (leaked, its threads absent) and starts its own.
inline Pool& pool() {
  static std::once_flag once;
  std::call_once(once, [] { pthread_atfork(nullptr, nullptr, [] { pool_slot() = nullptr; }); });
  static std::mutex create;
  std::lock_guard<std::mutex> lk(create);
  if (!pool_slot()) pool_slot() = new Pool();
  return *pool_slot();
}

constexpr long MAX_CHUNKS = 64;

// Run fn(chunk, lo, hi) over up to MAX_CHUNKS chunks of [0, N), serially below min_parallel.
// Returns false if some chunk threw (out of memory for its scratch arrays); every other chunk
// still ran.
template <class F>
bool parallel_for(long N, long min_parallel, F&& fn) {
  if (N < min_parallel || available_threads() <= 1) {   // the common small call: no pool
    try {
      fn(0, 0, N);
      return true;
    } catch (...) {
      return false;
    }
  }
  long chunks = std::min(MAX_CHUNKS, N);
  long step = (N + chunks - 1) / chunks;
  std::atomic<long> next{0};
  std::atomic<bool> failed{false};
  std::function<void()> work = [&]() {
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
  pool().run(std::min(available_threads(), chunks), work);
  return !failed;
}

// The first index a search over a batch split by parallel_for finds, or -1: each chunk
// notes its own (its chunks cover the batch in order, so the least is the first overall).
class FirstIndex {
 public:
  explicit FirstIndex(long N) : N_(N) { std::fill(first_, first_ + MAX_CHUNKS, N); }
  void note(long chunk, long k) { first_[chunk] = std::min(first_[chunk], k); }
  long get() const {
    long f = *std::min_element(first_, first_ + MAX_CHUNKS);
    return f < N_ ? f : -1;
  }

 private:
  long N_, first_[MAX_CHUNKS];
};

}  // namespace dhk
