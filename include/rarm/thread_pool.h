// SPDX-License-Identifier: Apache-2.0
// ThreadPool: the only source of threads in rarm. The caller creates it with an explicit size and passes
// it to the calls that compute; nothing in rarm starts threads of its own.
#pragma once

#include <cstdint>
#include <memory>
#include <type_traits>

namespace rarm {

class ThreadPool {
 public:
  /// `n_threads` ≥ 1 counts the calling thread: ThreadPool(1) starts no thread at all.
  /// Throws rarm::Error(kArgument) for n_threads < 1.
  explicit ThreadPool(int n_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const noexcept;

  /// Runs `task(i)` for every i in [0, n) and returns when all are done; the caller works too.
  /// Which thread runs which i is not fixed, so callers split work into fixed pieces whose results do not
  /// depend on the thread count. The first exception a task throws is rethrown here. A call from inside a
  /// task runs serially. One `parallel_for` at a time per pool (a pool is not shared across threads).
  /// `task` is any callable taking an int64_t; it is called through a reference, never copied, so a call
  /// allocates nothing.
  template <typename Task>
  void parallel_for(int64_t n, const Task& task) {
    run(n, TaskRef{&task, [](const void* t, int64_t i, int) { (*static_cast<const Task*>(t))(i); }});
  }

  /// parallel_for whose `task(i, slot)` also learns which of the call's threads runs it: slot is in
  /// [0, size()), and two tasks of one call with the same slot never run at the same time (a call from
  /// inside a task runs serially, all in slot 0). A caller that gives every slot its own scratch, sized
  /// before the call, lets the tasks work without locks, and without the first-use allocations of
  /// thread-local scratch, whose timing depends on which threads took tasks.
  template <typename Task>
  void parallel_for_slots(int64_t n, const Task& task) {
    run(n, TaskRef{&task, [](const void* t, int64_t i, int slot) { (*static_cast<const Task*>(t))(i, slot); }});
  }

 private:
  struct TaskRef {
    const void* object;
    void (*call)(const void*, int64_t, int);
    void operator()(int64_t i, int slot) const { call(object, i, slot); }
  };
  void run(int64_t n, TaskRef task);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rarm
