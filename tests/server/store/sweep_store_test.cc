#include "server/store/sweep_store.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "server/store/run_store.h"
#include "tests/server/store/store_test_util.h"

namespace server {
namespace {

using engine::StatusCode;
using engine::StatusOr;
using testing_util::OpenMigrated;
using testing_util::TempDir;

class SweepStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db_ = OpenMigrated(dir_.File("runs.db"));
    ASSERT_NE(db_, nullptr);
    runs_ = std::make_unique<RunStore>(db_.get());
    sweeps_ = std::make_unique<SweepStore>(db_.get());
  }

  SweepRecord TwoSeeds() {
    SweepRecord s;
    s.name = "seeds";
    s.kind = "train";
    s.executor = "local";
    s.base_json = R"({"frames": 1000})";
    s.grid_json = R"({"seed": [1, 2]})";
    s.points = {{0, R"({"seed": 1})", std::nullopt}, {0, R"({"seed": 2})", std::nullopt}};
    return s;
  }

  int64_t NewRun() {
    StatusOr<std::pair<int64_t, int64_t>> ids = runs_->CreateRun("train", "r", "{}", std::nullopt);
    EXPECT_TRUE(ids.ok()) << ids.status().ToString();
    return ids.ok() ? ids->first : 0;
  }

  TempDir dir_;
  std::unique_ptr<Db> db_;
  std::unique_ptr<RunStore> runs_;
  std::unique_ptr<SweepStore> sweeps_;
};

TEST_F(SweepStoreTest, ASweepKeepsItsPointsInOrderAndTheirRuns) {
  StatusOr<int64_t> id = sweeps_->Create(TwoSeeds());
  ASSERT_OK(id.status());
  const int64_t run = NewRun();
  ASSERT_OK(sweeps_->SetPointRun(*id, 1, run));
  StatusOr<SweepRecord> got = sweeps_->Get(*id);
  ASSERT_OK(got.status());
  EXPECT_EQ(got->name, "seeds");
  EXPECT_EQ(got->grid_json, R"({"seed": [1, 2]})");
  EXPECT_FALSE(got->created_at.empty());
  ASSERT_EQ(got->points.size(), 2u);
  EXPECT_EQ(got->points[0].idx, 0);
  EXPECT_EQ(got->points[1].idx, 1);  // numbered by the store, in order
  EXPECT_EQ(got->points[1].values_json, R"({"seed": 2})");
  EXPECT_FALSE(got->points[0].run_id.has_value());
  EXPECT_EQ(got->points[1].run_id, run);

  // A deleted run leaves its point without a run; the sweep stays.
  ASSERT_OK(runs_->DeleteRun(run));
  EXPECT_FALSE(sweeps_->Get(*id)->points[1].run_id.has_value());
  // Deleting the sweep leaves other runs alone.
  const int64_t other = NewRun();
  ASSERT_OK(sweeps_->SetPointRun(*id, 0, other));
  ASSERT_OK(sweeps_->Delete(*id));
  EXPECT_EQ(sweeps_->Get(*id).status().code(), StatusCode::kNotFound);
  EXPECT_OK(runs_->GetRun(other).status());
  EXPECT_EQ(sweeps_->Delete(*id).code(), StatusCode::kNotFound);
}

TEST_F(SweepStoreTest, ListIsNewestFirst) {
  ASSERT_OK(sweeps_->Create(TwoSeeds()).status());
  SweepRecord second = TwoSeeds();
  second.name = "second";
  ASSERT_OK(sweeps_->Create(second).status());
  StatusOr<std::vector<SweepRecord>> all = sweeps_->List(10);
  ASSERT_OK(all.status());
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ(all->at(0).name, "second");
  EXPECT_EQ(all->at(1).points.size(), 2u);
  EXPECT_EQ(sweeps_->List(0)->size(), 1u);  // limit clamped to 1
}

TEST_F(SweepStoreTest, BadInputWritesNothing) {
  struct Case {
    SweepRecord sweep;
    std::string field;
  };
  std::vector<Case> cases;
  cases.push_back({TwoSeeds(), "name"});
  cases.back().sweep.name = "";
  cases.push_back({TwoSeeds(), "kind"});
  cases.back().sweep.kind = "flight";
  cases.push_back({TwoSeeds(), "executor"});
  cases.back().sweep.executor = "cloud";
  cases.push_back({TwoSeeds(), "base"});
  cases.back().sweep.base_json = "[1]";
  cases.push_back({TwoSeeds(), "grid"});
  cases.back().sweep.grid_json = "{";
  cases.push_back({TwoSeeds(), "points"});
  cases.back().sweep.points.clear();
  cases.push_back({TwoSeeds(), "points[1].values"});
  cases.back().sweep.points[1].values_json = "2";
  for (const Case& c : cases) {
    StatusOr<int64_t> id = sweeps_->Create(c.sweep);
    ASSERT_FALSE(id.ok()) << c.field;
    EXPECT_EQ(id.status().field(), c.field);
  }
  EXPECT_TRUE(sweeps_->List(10)->empty());
  StatusOr<int64_t> id = sweeps_->Create(TwoSeeds());
  ASSERT_OK(id.status());
  EXPECT_EQ(sweeps_->SetPointRun(*id, 5, NewRun()).code(), StatusCode::kNotFound);
  EXPECT_EQ(sweeps_->SetPointRun(*id, 0, 9999).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(sweeps_->SetPointRun(9999, 0, NewRun()).code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace server
