// SPDX-License-Identifier: Apache-2.0
#include "rarm/thread_pool.h"

#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include "util/check.h"

namespace rarm {
namespace {
thread_local bool t_inside_task = false;

// A scored step makes dozens of short parallel_for calls back to back. Sleeping on a condition variable
// between them costs a futex wake-up each (tens of µs on a VM), so workers and the caller first spin this
// many pauses (roughly 30-50 µs) before they block.
constexpr int kSpins = 2000;

inline void pause() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

// Spins until `done()` or the budget runs out; returns done().
template <typename Done>
bool spin_until(const Done& done) {
  for (int i = 0; i < kSpins; ++i) {
    if (done()) return true;
    pause();
  }
  return done();
}
}  // namespace

struct ThreadPool::Impl {
  std::vector<std::thread> workers;
  std::mutex mutex;
  std::condition_variable wake;
  std::condition_variable finished;
  // The job: written by the caller before it bumps `generation`, read by workers after they see the bump.
  TaskRef task{nullptr, nullptr};
  int64_t task_count = 0;
  std::atomic<int64_t> next{0};
  std::atomic<uint64_t> generation{0};
  std::atomic<bool> stopping{false};
  std::atomic<int> busy_workers{0};  // workers that have not finished the current job
  std::atomic<int> sleepers{0};      // workers blocked on `wake`
  std::exception_ptr error;          // guarded by mutex

  // Takes task indices until none are left. Runs on the caller (slot 0) and on every worker.
  void drain(int slot) {
    t_inside_task = true;
    for (int64_t i = next.fetch_add(1); i < task_count; i = next.fetch_add(1)) {
      try {
        task(i, slot);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
      }
    }
    t_inside_task = false;
  }

  void worker_loop(int slot) {
    uint64_t seen = 0;
    for (;;) {
      auto has_news = [&] { return stopping.load() || generation.load() != seen; };
      if (!spin_until(has_news)) {
        std::unique_lock<std::mutex> lock(mutex);
        ++sleepers;
        wake.wait(lock, has_news);
        --sleepers;
      }
      if (stopping.load()) return;
      seen = generation.load();
      drain(slot);
      if (busy_workers.fetch_sub(1) == 1) {
        std::lock_guard<std::mutex> lock(mutex);  // the caller checks busy_workers under this lock
        finished.notify_one();
      }
    }
  }
};

ThreadPool::ThreadPool(int n_threads) : impl_(std::make_unique<Impl>()) {
  RARM_CHECK(n_threads >= 1, ErrorCode::kArgument, "ThreadPool needs at least 1 thread, got ",
             n_threads);
  for (int slot = 1; slot < n_threads; ++slot) {
    impl_->workers.emplace_back([this, slot] { impl_->worker_loop(slot); });
  }
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->wake.notify_all();
  for (auto& w : impl_->workers) w.join();
}

int ThreadPool::size() const noexcept { return static_cast<int>(impl_->workers.size()) + 1; }

void ThreadPool::run(int64_t n, TaskRef task) {
  if (n <= 0) return;
  if (n == 1 || impl_->workers.empty() || t_inside_task) {
    for (int64_t i = 0; i < n; ++i) task(i, 0);
    return;
  }
  Impl& s = *impl_;
  s.task = task;
  s.task_count = n;
  s.next = 0;
  s.error = nullptr;  // no worker touches it between jobs
  s.busy_workers = static_cast<int>(s.workers.size());
  ++s.generation;  // sequentially consistent, like `sleepers`: a worker either sees it or is woken below
  if (s.sleepers.load() > 0) {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.wake.notify_all();
  }
  s.drain(0);
  auto all_done = [&] { return s.busy_workers.load() == 0; };
  if (!spin_until(all_done)) {
    std::unique_lock<std::mutex> lock(s.mutex);
    s.finished.wait(lock, all_done);
  }
  s.task = TaskRef{nullptr, nullptr};
  if (s.error) std::rethrow_exception(s.error);
}

}  // namespace rarm
