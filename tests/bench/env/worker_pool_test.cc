#include "bench/env/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace usvs::bench {
namespace {

TEST(WorkerPool, EveryIndexRunsOnceOverManyCalls) {
  WorkerPool pool(3);
  EXPECT_EQ(pool.threads(), 3);
  for (int n : {0, 1, 2, 7, 100}) {
    std::vector<std::atomic<int>> hits(n);
    for (int call = 0; call < 20; ++call) pool.run(n, [&](int i) { ++hits[i]; });
    for (int i = 0; i < n; ++i) EXPECT_EQ(hits[i].load(), 20) << n << " " << i;
  }
}

TEST(WorkerPool, RethrowsABodysExceptionAndStaysUsable) {
  WorkerPool pool(2);
  std::atomic<int> ran{0};
  EXPECT_THROW(pool.run(10, [&](int i) {
    ++ran;
    if (i == 7) throw std::runtime_error("seven");
  }), std::runtime_error);
  EXPECT_EQ(ran.load(), 8);  // the failing block stops at 7; the other block (0-4) finishes
  std::atomic<int> after{0};
  pool.run(4, [&](int) { ++after; });
  EXPECT_EQ(after.load(), 4);
}

}  // namespace
}  // namespace usvs::bench
