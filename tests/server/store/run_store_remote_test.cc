// What the store keeps of remote (Slurm) jobs: executor, Slurm id, token digest and lines
// taken; the count stored in the same transaction as the lines' events; start-up recovery that
// leaves submitted Slurm jobs to be re-attached.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "server/store/run_store.h"
#include "tests/server/store/store_test_util.h"

namespace server {
namespace {

using engine::StatusCode;
using testing_util::OpenMigrated;
using testing_util::TempDir;

class RunStoreRemoteTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db_ = OpenMigrated(dir_.File("runs.db"));
    ASSERT_NE(db_, nullptr);
    store_ = std::make_unique<RunStore>(db_.get());
  }
  std::pair<int64_t, int64_t> NewRun() {
    engine::StatusOr<std::pair<int64_t, int64_t>> ids =
        store_->CreateRun("train", "r", R"({"frames": 10})", std::nullopt);
    EXPECT_TRUE(ids.ok());
    return *ids;
  }
  StoredEvent Event(int64_t seq, const std::string& data, int64_t job = 0, int64_t lines = 0) {
    StoredEvent e;
    e.seq = seq;
    e.type = "note";
    e.data_json = data;
    e.job_id = job;
    e.job_lines = lines;
    return e;
  }

  TempDir dir_;
  std::unique_ptr<Db> db_;
  std::unique_ptr<RunStore> store_;
};

const std::string kDigest(64, 'a');

TEST_F(RunStoreRemoteTest, AJobKeepsItsExecutorSlurmIdAndTokenDigest) {
  const auto [run, job] = NewRun();
  EXPECT_EQ(store_->GetJob(job)->executor, "local");
  EXPECT_EQ(*store_->JobTokenSha256(job), "");
  ASSERT_TRUE(store_->SetJobExecutor(job, "slurm", kDigest).ok());
  ASSERT_TRUE(store_->SetJobExternalId(job, "4711").ok());
  const JobRecord j = *store_->GetJob(job);
  EXPECT_EQ(j.executor, "slurm");
  EXPECT_EQ(j.external_id, "4711");
  EXPECT_EQ(*store_->JobTokenSha256(job), kDigest);
  EXPECT_EQ(store_->SetJobExecutor(job, "cloud", kDigest).field(), "executor");
  EXPECT_EQ(store_->SetJobExecutor(job, "slurm", "not-hex").field(), "token_sha256");
  EXPECT_EQ(store_->SetJobExternalId(999, "1").code(), StatusCode::kNotFound);
}

TEST_F(RunStoreRemoteTest, LinesAreCountedInTheTransactionThatStoresThem) {
  const auto [run, job] = NewRun();
  ASSERT_TRUE(store_->AppendEvents(run, {Event(1, "{}", job, 1), Event(2, "{}", job, 2)}).ok());
  EXPECT_EQ(store_->GetJob(job)->lines_received, 2);
  // A batch the store refuses (its second event is not an object) stores nothing and counts
  // nothing: the job's resend is taken whole.
  EXPECT_FALSE(store_->AppendEvents(run, {Event(3, "{}", job, 3), Event(4, "[1]", job, 4)}).ok());
  EXPECT_EQ(store_->GetJob(job)->lines_received, 2);
  EXPECT_EQ(*store_->LastEventSeq(run), 2);
  // The count never goes down.
  ASSERT_TRUE(store_->AdvanceLinesReceived(job, 1).ok());
  EXPECT_EQ(store_->GetJob(job)->lines_received, 2);
  ASSERT_TRUE(store_->AdvanceLinesReceived(job, 5).ok());
  EXPECT_EQ(store_->GetJob(job)->lines_received, 5);
}

TEST_F(RunStoreRemoteTest, RecoveryLeavesSubmittedSlurmJobsToBeReattached) {
  const auto [local_run, local_job] = NewRun();
  const auto [slurm_run, slurm_job] = NewRun();
  const auto [unsubmitted_run, unsubmitted_job] = NewRun();  // sbatch never answered
  ASSERT_TRUE(store_->SetJobExecutor(slurm_job, "slurm", kDigest).ok());
  ASSERT_TRUE(store_->SetJobExternalId(slurm_job, "12").ok());
  ASSERT_TRUE(store_->SetJobExecutor(unsubmitted_job, "slurm", kDigest).ok());
  ASSERT_TRUE(store_->MarkJobRunning(slurm_job, 0).ok());
  EXPECT_FALSE(store_->GetJob(slurm_job)->pid.has_value()) << "no pid for a Slurm job";
  const std::vector<int64_t> interrupted = *store_->MarkInterrupted("stopped", "slurm");
  EXPECT_EQ(interrupted, (std::vector<int64_t>{local_run, unsubmitted_run}));
  EXPECT_EQ(store_->GetRun(slurm_run)->status, "running");
  EXPECT_EQ(store_->GetJob(local_job)->status, "interrupted");
  const std::vector<JobRecord> active = *store_->ActiveRemoteJobs("slurm");
  ASSERT_EQ(active.size(), 1u);
  EXPECT_EQ(active[0].id, slurm_job);
  EXPECT_EQ(active[0].external_id, "12");
  // A server started without the Slurm executor interrupts them too.
  EXPECT_EQ(*store_->MarkInterrupted("stopped"), std::vector<int64_t>{slurm_run});
}

}  // namespace
}  // namespace server
