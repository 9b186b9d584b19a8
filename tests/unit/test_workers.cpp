// SPDX-License-Identifier: Apache-2.0
// The long-lived workers boothd gives the reconstruction's parallel loops
// (firmware/src/daemon/workers.hpp): every part of a loop runs exactly once, part 0 on the
// caller, however the thread count changes from loop to loop, and no worker is started twice.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "daemon/workers.hpp"

namespace booth::firmware {
namespace {

TEST(Workers, EveryPartRunsOnceAndPartZeroOnTheCaller) {
  Workers workers;
  const std::thread::id caller = std::this_thread::get_id();
  for (int round = 0; round < 2000; ++round) {
    const int n = 1 + round % 4;  // 1, 2, 3, 4 threads, in turn
    std::vector<std::atomic<int>> hits(static_cast<std::size_t>(n));
    std::atomic<bool> zero_on_caller{false};
    workers.run(n, [&](int t) {
      hits[static_cast<std::size_t>(t)].fetch_add(1);
      if (t == 0) zero_on_caller = std::this_thread::get_id() == caller;
    });
    for (int t = 0; t < n; ++t) ASSERT_EQ(hits[static_cast<std::size_t>(t)].load(), 1) << round;
    ASSERT_TRUE(zero_on_caller) << round;
  }
}

TEST(Workers, PartsRunOnAsManyThreadsAsAsked) {
  Workers workers;
  std::vector<std::thread::id> ids(3);
  std::atomic<int> arrived{0};
  // Each part waits for the others: only three threads at once can finish this loop.
  workers.run(3, [&](int t) {
    ids[static_cast<std::size_t>(t)] = std::this_thread::get_id();
    arrived.fetch_add(1);
    while (arrived.load() < 3) std::this_thread::yield();
  });
  EXPECT_NE(ids[0], ids[1]);
  EXPECT_NE(ids[1], ids[2]);
  EXPECT_NE(ids[0], ids[2]);
}

}  // namespace
}  // namespace booth::firmware
