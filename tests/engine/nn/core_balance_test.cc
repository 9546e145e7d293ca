#include "engine/nn/core_balance.h"

#include <cstring>
#include <mutex>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <omp.h>

#include "engine/nn/linear.h"
#include "engine/nn/tensor.h"
#include "engine/rng.h"

namespace engine {
namespace {

using Index = CoreBalance::Index;

CoreBalance::Cuts SplitOf(const CoreBalance& balance, Index n) {
  CoreBalance::Cuts cuts{};
  balance.Split(n, &cuts);
  return cuts;
}

// Every block of a split: contiguous, covering [0, n), empty or at least a granule long.
void ExpectValidSplit(const CoreBalance& balance, Index n) {
  const CoreBalance::Cuts cuts = SplitOf(balance, n);
  ASSERT_EQ(cuts[0], 0);
  ASSERT_EQ(cuts[static_cast<size_t>(balance.threads())], n);
  for (int t = 0; t < balance.threads(); ++t) {
    const Index begin = cuts[static_cast<size_t>(t)], end = cuts[static_cast<size_t>(t) + 1];
    ASSERT_LE(begin, end) << "n " << n << " block " << t;
    if (end < n) {
      EXPECT_EQ(end % CoreBalance::kRowGranule, 0) << "n " << n << " cut " << end;
    }
    if (end > begin && n >= CoreBalance::kRowGranule) {
      EXPECT_GE(end - begin, CoreBalance::kRowGranule) << "n " << n << " block " << t;
    }
  }
}

TEST(CoreBalance, SplitsFollowTheSharesOnGranuleCuts) {
  CoreBalance balance(2, /*adaptive=*/false);
  EXPECT_EQ(SplitOf(balance, 256)[1], 128);
  const double quarter[2] = {0.25, 0.75};
  ASSERT_TRUE(balance.SetShares(quarter));
  EXPECT_EQ(SplitOf(balance, 256)[1], 64);
  EXPECT_EQ(SplitOf(balance, 512)[1], 128);
  // 72 rows = 18 granules; a quarter is 4.5 granules, rounded to 5 (llround: half away from 0).
  EXPECT_EQ(SplitOf(balance, 72)[1], 20);
  for (Index n : {0, 1, 3, 4, 5, 7, 8, 9, 72, 255, 256, 257, 258, 259, 513})
    ExpectValidSplit(balance, n);
}

TEST(CoreBalance, LeftoverRowsJoinABlockInsteadOfFormingAShortOne) {
  CoreBalance balance(2, /*adaptive=*/false);
  const double nearly_all_first[2] = {0.999, 0.001};
  ASSERT_TRUE(balance.SetShares(nearly_all_first));
  // 258 rows: the first block would end at 256 and leave a 2-row block; it takes them instead.
  CoreBalance::Cuts cuts = SplitOf(balance, 258);
  EXPECT_EQ(cuts[1], 258);
  // Fewer rows than a granule: one block.
  cuts = SplitOf(CoreBalance(2, false), 3);
  EXPECT_EQ(cuts[1], 3);
  EXPECT_EQ(cuts[2], 3);
  // Four even threads over 10 rows (two granules): [0,4), empty, [4,8) plus the two leftover
  // rows, empty.
  CoreBalance four(4, false);
  cuts = SplitOf(four, 10);
  EXPECT_EQ(cuts[1], 4);
  EXPECT_EQ(cuts[2], 4);
  EXPECT_EQ(cuts[3], 10);
  EXPECT_EQ(cuts[4], 10);
}

TEST(CoreBalance, SharesMoveTowardTheFasterThread) {
  CoreBalance balance(2);
  CoreBalance::Cuts cuts = SplitOf(balance, 256);
  // Thread 1 takes twice as long per row: the shares head for 2/3 and 1/3.
  for (int i = 0; i < 60; ++i) {
    cuts = SplitOf(balance, 256);
    const double rows0 = static_cast<double>(cuts[1]), rows1 = static_cast<double>(256 - cuts[1]);
    balance.Record(cuts, {rows0 * 1e-6, rows1 * 2e-6});
  }
  EXPECT_NEAR(balance.share(0), 2.0 / 3.0, 0.01);
  EXPECT_NEAR(balance.share(0) + balance.share(1), 1.0, 1e-12);
  EXPECT_NEAR(static_cast<double>(SplitOf(balance, 256)[1]), 256.0 * 2 / 3, 4.0);
}

TEST(CoreBalance, ShortEmptyOrFixedSplitsDoNotMoveTheShares) {
  CoreBalance balance(2);
  CoreBalance::Cuts cuts = SplitOf(balance, 256);
  balance.Record(cuts, {1e-6, 9e-6});  // shorter than kMinTimedSeconds
  EXPECT_DOUBLE_EQ(balance.share(0), 0.5);
  cuts = SplitOf(balance, 3);  // one block holds everything, the other is empty
  balance.Record(cuts, {1e-3, 0.0});
  EXPECT_DOUBLE_EQ(balance.share(0), 0.5);
  CoreBalance fixed(2, /*adaptive=*/false);
  fixed.Record(SplitOf(fixed, 256), {1e-3, 9e-3});
  EXPECT_DOUBLE_EQ(fixed.share(0), 0.5);
  const double bad[2] = {0.5, -1.0};
  EXPECT_FALSE(fixed.SetShares(bad));
  EXPECT_DOUBLE_EQ(fixed.share(1), 0.5);
}

TEST(CoreBalance, AStalledThreadKeepsAFloorShare) {
  CoreBalance balance(2);
  for (int i = 0; i < 100; ++i) {
    const CoreBalance::Cuts cuts = SplitOf(balance, 512);
    balance.Record(cuts, {1e-3, 1.0});  // thread 1 is a thousand times slower
  }
  EXPECT_NEAR(balance.share(1), CoreBalance::kMinShareOfEven / 2, 1e-12);
  EXPECT_NEAR(balance.share(0) + balance.share(1), 1.0, 1e-12);
  EXPECT_GT(SplitOf(balance, 512)[2] - SplitOf(balance, 512)[1], 0);
}

Matrix Random(Index rows, Index cols, Rng* rng) {
  Matrix m(rows, cols);
  for (Index i = 0; i < m.size(); ++i) m.data()[i] = 2.0f * rng->Uniform01f() - 1.0f;
  return m;
}

bool SameBits(const Matrix& a, const Matrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(float) * static_cast<size_t>(a.size())) == 0;
}

// The claim the balance rests on: wherever the granule cuts fall, a layer's forward and
// backward products give the same bits as one thread computing all rows.
TEST(CoreBalance, ALayerGivesTheSameBitsForEverySplit) {
  struct Shape {
    int rows, in, out;
  };
  for (const Shape& shape : {Shape{256, 512, 512}, Shape{258, 64, 512}, Shape{72, 512, 12}}) {
    Rng rng(11);
    Linear layer(shape.in, shape.out);
    layer.InitPytorchDefault(&rng);
    const Matrix x = Random(shape.rows, shape.in, &rng);
    const Matrix dy = Random(shape.rows, shape.out, &rng);
    Matrix y1, dx1;  // no balance: one thread
    layer.ForwardRelu(x, &y1);
    layer.Backward(x, dy, &dx1);
    const Matrix grad1 = layer.grad_weight;

    CoreBalance balance(2, /*adaptive=*/false);
    int splits = 0;
    for (int sixteenths = 2; sixteenths <= 14; ++sixteenths) {
      const double share = sixteenths / 16.0;
      const double shares[2] = {share, 1.0 - share};
      ASSERT_TRUE(balance.SetShares(shares));
      Matrix y2, dx2;
      layer.ForwardRelu(x, &y2, &balance);
      layer.Backward(x, dy, &dx2, &balance);
      EXPECT_TRUE(SameBits(y1, y2)) << shape.rows << "x" << shape.in << " share " << share;
      EXPECT_TRUE(SameBits(dx1, dx2)) << shape.rows << "x" << shape.in << " share " << share;
      EXPECT_TRUE(SameBits(grad1, layer.grad_weight))
          << shape.rows << "x" << shape.in << " share " << share;
      ++splits;
    }
    EXPECT_EQ(splits, 13);
  }
}

// The thread count is the pass's own, from its balance: nothing is read from a process-wide
// setting, so one caller's count cannot leak into another's products.
TEST(ParallelRows, RunsOnTheBalancesThreadsAndNoneWithout) {
  std::mutex mutex;
  std::set<int> team_sizes;
  auto record = [&](Index, Index) {
    std::lock_guard<std::mutex> lock(mutex);
    team_sizes.insert(omp_get_num_threads());
  };
  ParallelRows(256, record, /*min_parallel=*/64, EvenSplit(2));
  EXPECT_EQ(team_sizes, std::set<int>{2});
  team_sizes.clear();
  ParallelRows(256, record, /*min_parallel=*/64, nullptr);
  EXPECT_EQ(team_sizes, std::set<int>{1});
  team_sizes.clear();
  CoreBalance three(3);
  ParallelRows(256, record, /*min_parallel=*/64, &three);
  EXPECT_EQ(team_sizes, std::set<int>{3});
}

// A pass too short to split runs whole on the calling thread, and Eigen's own parallel products
// inside it get the balance's thread count (a DQN's 32-row dx products go there).
TEST(ParallelRows, AnUnsplitPassGivesEigenTheBalancesThreads) {
  const int outside = Eigen::nbThreads();
  int inside_two = 0, inside_none = 0;
  ParallelRows(
      16, [&](Index, Index) { inside_two = Eigen::nbThreads(); }, /*min_parallel=*/64,
      EvenSplit(2));
  ParallelRows(
      16, [&](Index, Index) { inside_none = Eigen::nbThreads(); }, /*min_parallel=*/64, nullptr);
  EXPECT_EQ(inside_two, 2);
  EXPECT_EQ(inside_none, 1);
  EXPECT_EQ(Eigen::nbThreads(), outside);
}

TEST(ScopedEigenThreads, SetsTheCallingThreadsCountForTheScopeOnly) {
  const int outside = Eigen::nbThreads();
  {
    const ScopedEigenThreads three(3);
    EXPECT_EQ(Eigen::nbThreads(), 3);  // fails if anything set Eigen's process-wide count
    int other_thread = 0;
    std::thread([&] { other_thread = Eigen::nbThreads(); }).join();
    EXPECT_EQ(other_thread, outside);  // another thread keeps its own
  }
  EXPECT_EQ(Eigen::nbThreads(), outside);
}

TEST(EvenSplit, IsOneSharedBalancePerThreadCountThatDoesNotAdapt) {
  EXPECT_EQ(EvenSplit(2), EvenSplit(2));
  EXPECT_NE(EvenSplit(2), EvenSplit(3));
  EXPECT_EQ(EvenSplit(2)->threads(), 2);
  EXPECT_FALSE(EvenSplit(2)->adaptive());
  EXPECT_EQ(EvenSplit(0)->threads(), 1);
  EXPECT_EQ(EvenSplit(1000)->threads(), CoreBalance::kMaxThreads);
  CoreBalance::Cuts cuts = SplitOf(*EvenSplit(2), 256);
  EXPECT_EQ(cuts[1], 128);
}

}  // namespace
}  // namespace engine
