#include "bench/ws_bench.h"

#include <gtest/gtest.h>

namespace bench {
namespace {

// A smoke run of the fan-out benchmark: every frame reaches every client and the report has its
// figures. Speed targets are the benchmark's business, not this test's.
TEST(WsBench, FanoutDeliversEveryFrameAndReports) {
  const nlohmann::json r = BenchWsFanout(4, 40.0, 0.25);
  ASSERT_FALSE(r.contains("ws_fanout_error")) << r.dump();
  EXPECT_EQ(r["ws_fanout_clients"], 4);
  EXPECT_EQ(r["ws_fanout_frames"], 10);
  EXPECT_EQ(r["ws_fanout_expected"], 40);
  EXPECT_EQ(r["ws_fanout_deliveries"], 40);
  EXPECT_EQ(r["ws_fanout_lagged"], 0);
  EXPECT_GT(r["ws_fanout_p99_ms"].get<double>(), 0.0);
  EXPECT_GE(r["ws_fanout_p99_ms"].get<double>(), r["ws_fanout_p50_ms"].get<double>());
  EXPECT_GT(r["ws_baseline_p50_ms"].get<double>(), 0.0);
}

}  // namespace
}  // namespace bench
