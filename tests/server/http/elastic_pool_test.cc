// The HTTP workers' pool: blocked tasks never delay the next one, the cap holds, idle threads
// end, and shutdown runs what was queued.
#include "server/http/elastic_pool.h"

#include <atomic>
#include <chrono>
#include <future>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/testutil/wait_until.h"

namespace server {
namespace {

using namespace std::chrono_literals;

TEST(ElasticPool, ATaskIsNotDelayedByTasksThatBlock) {
  ElasticPool pool({2, 1024, 30.0});
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  for (int i = 0; i < 300; ++i) pool.Submit([gate] { gate.wait(); });  // 300 idle "connections"
  std::promise<void> ran;
  pool.Submit([&] { ran.set_value(); });
  EXPECT_EQ(ran.get_future().wait_for(5s), std::future_status::ready);
  EXPECT_GE(pool.threads(), 301);
  release.set_value();
  pool.Shutdown();
  EXPECT_EQ(pool.threads(), 0);
}

TEST(ElasticPool, TheThreadCapHolds) {
  ElasticPool pool({1, 4, 30.0});
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<int> running{0}, most{0}, done{0};
  for (int i = 0; i < 12; ++i) {
    pool.Submit([&, gate, i] {
      const int now = ++running;
      int seen = most.load();
      while (now > seen && !most.compare_exchange_weak(seen, now)) {
      }
      if (i < 4) gate.wait();
      --running;
      ++done;
    });
  }
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(pool.threads(), 4);
  EXPECT_EQ(pool.peak_threads(), 4);
  EXPECT_EQ(done.load(), 0);  // the four threads are held; the rest wait
  release.set_value();
  pool.Shutdown();  // runs the queued tasks first
  EXPECT_LE(most.load(), 4);
  EXPECT_EQ(done.load(), 12);
}

// With one thread, what waits runs in the order it came. (With more, tasks taken in order can
// finish in any order, so only a single thread shows the queue's order from outside.)
TEST(ElasticPool, QueuedTasksRunInTheOrderTheyCame) {
  ElasticPool pool({1, 1, 30.0});
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::vector<int> order;
  std::mutex order_mutex;
  for (int i = 0; i < 12; ++i) {
    pool.Submit([&, gate, i] {
      if (i == 0) gate.wait();
      std::lock_guard<std::mutex> lock(order_mutex);
      order.push_back(i);
    });
  }
  release.set_value();
  pool.Shutdown();
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}));
}

TEST(ElasticPool, IdleThreadsEndDownToTheMinimum) {
  ElasticPool pool({1, 64, 0.05});
  std::atomic<int> done{0};
  for (int i = 0; i < 20; ++i)
    pool.Submit([&] {
      std::this_thread::sleep_for(20ms);
      ++done;
    });
  testutil::WaitUntil([&] { return done == 20; }, /*timeout_s=*/5.0, /*poll_ms=*/10);
  ASSERT_EQ(done.load(), 20);
  EXPECT_GE(pool.peak_threads(), 10);
  testutil::WaitUntil([&] { return pool.threads() <= 1; }, /*timeout_s=*/5.0, /*poll_ms=*/10);
  EXPECT_EQ(pool.threads(), 1);
  std::promise<void> ran;  // the one left still works
  pool.Submit([&] { ran.set_value(); });
  EXPECT_EQ(ran.get_future().wait_for(5s), std::future_status::ready);
}

}  // namespace
}  // namespace server
