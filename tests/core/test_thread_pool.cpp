// SPDX-License-Identifier: Apache-2.0
#include <atomic>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "rarm/error.h"
#include "rarm/thread_pool.h"

namespace rarm {
namespace {

TEST(ThreadPool, RunsEveryTaskExactlyOnce) {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    for (int64_t n : {0, 1, 2, 7, 1000}) {
      std::vector<std::atomic<int>> hits(static_cast<size_t>(n));
      pool.parallel_for(n, [&](int64_t i) { hits[i]++; });
      for (int64_t i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << "task " << i << " of " << n;
    }
  }
}

TEST(ThreadPool, RethrowsTheTaskException) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.parallel_for(100, [](int64_t i) { if (i == 57) throw std::runtime_error("57"); }),
               std::runtime_error);
  // The pool stays usable after a failed job.
  std::atomic<int> count{0};
  pool.parallel_for(10, [&](int64_t) { count++; });
  EXPECT_EQ(count.load(), 10);
}

TEST(ThreadPool, NestedCallsRunSerially) {
  ThreadPool pool(2);
  std::atomic<int> count{0};
  pool.parallel_for(4, [&](int64_t) { pool.parallel_for(5, [&](int64_t) { count++; }); });
  EXPECT_EQ(count.load(), 20);
}

TEST(ThreadPool, SlotsAreInRangeAndNeverShared) {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    std::vector<std::atomic<int>> running(static_cast<size_t>(threads));
    std::atomic<int> out_of_range{0}, shared{0}, tasks{0};
    pool.parallel_for_slots(2000, [&](int64_t, int slot) {
      if (slot < 0 || slot >= threads) {
        out_of_range++;
        return;
      }
      if (running[slot].fetch_add(1) != 0) shared++;
      for (volatile int spin = 0; spin < 200; spin = spin + 1) {
      }
      running[slot].fetch_sub(1);
      tasks++;
    });
    EXPECT_EQ(out_of_range.load(), 0) << threads << " threads";
    EXPECT_EQ(shared.load(), 0) << threads << " threads";
    EXPECT_EQ(tasks.load(), 2000) << threads << " threads";
  }
}

TEST(ThreadPool, NestedCallsRunInSlotZero) {
  ThreadPool pool(2);
  std::atomic<int> inner_slots_not_zero{0};
  pool.parallel_for(4, [&](int64_t) {
    pool.parallel_for_slots(5, [&](int64_t, int slot) { inner_slots_not_zero += slot != 0; });
  });
  EXPECT_EQ(inner_slots_not_zero.load(), 0);
}

TEST(ThreadPool, RejectsZeroThreads) {
  try {
    ThreadPool pool(0);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kArgument);
    EXPECT_NE(std::string(e.what()).find("at least 1 thread"), std::string::npos);
  }
}

}  // namespace
}  // namespace rarm
