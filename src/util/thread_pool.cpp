// SPDX-License-Identifier: Apache-2.0
#include "rarm/thread_pool.h"

#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "util/check.h"

namespace rarm {
namespace {
thread_local bool t_inside_task = false;
}

struct ThreadPool::Impl {
  std::vector<std::thread> workers;
  std::mutex mutex;
  std::condition_variable wake;
  std::condition_variable finished;
  uint64_t generation = 0;  // bumped for every job
  bool stopping = false;
  TaskRef task{nullptr, nullptr};
  int64_t task_count = 0;
  std::atomic<int64_t> next{0};
  int busy_workers = 0;
  std::exception_ptr error;

  // Takes task indices until none are left. Runs on the caller and on every worker.
  void drain() {
    t_inside_task = true;
    for (int64_t i = next.fetch_add(1); i < task_count; i = next.fetch_add(1)) {
      try {
        task(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
      }
    }
    t_inside_task = false;
  }

  void worker_loop() {
    uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex);
        wake.wait(lock, [&] { return stopping || generation != seen; });
        if (stopping) return;
        seen = generation;
      }
      drain();
      std::lock_guard<std::mutex> lock(mutex);
      if (--busy_workers == 0) finished.notify_one();
    }
  }
};

ThreadPool::ThreadPool(int n_threads) : impl_(std::make_unique<Impl>()) {
  RARM_CHECK(n_threads >= 1, ErrorCode::kArgument, "ThreadPool needs at least 1 thread, got ",
             n_threads);
  for (int i = 1; i < n_threads; ++i) impl_->workers.emplace_back([this] { impl_->worker_loop(); });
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
    for (int64_t i = 0; i < n; ++i) task(i);
    return;
  }
  Impl& s = *impl_;
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.task = task;
    s.task_count = n;
    s.next = 0;
    s.error = nullptr;
    s.busy_workers = static_cast<int>(s.workers.size());
    ++s.generation;
  }
  s.wake.notify_all();
  s.drain();
  std::unique_lock<std::mutex> lock(s.mutex);
  s.finished.wait(lock, [&] { return s.busy_workers == 0; });
  s.task = TaskRef{nullptr, nullptr};
  if (s.error) std::rethrow_exception(s.error);
}

}  // namespace rarm
