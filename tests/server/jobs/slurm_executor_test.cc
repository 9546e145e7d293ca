// SlurmExecutor's watcher against a scripted Slurm (the CommandRunner seam): starts, ends,
// heartbeat loss, a job Slurm forgot, a controller that does not answer, cancel, and a refused
// sbatch. The real cluster is in tests/slurm.
#include "server/jobs/slurm_executor.h"

#include <atomic>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "tests/server/jobs/job_test_util.h"

namespace server {
namespace {

using job_protocol::JobStatus;
using testing_util::PollUntil;

// A one-job Slurm: `state` is what squeue and scontrol report; every command is recorded.
struct FakeSlurm {
  std::mutex mu;
  std::string state = "PENDING", reason = "Priority", exit_code = "0:0";
  bool controller_down = false, forgotten = false, sbatch_refuses = false;
  std::vector<std::vector<std::string>> calls;
  std::string script;

  void Set(const std::string& s, const std::string& r, const std::string& e = "0:0") {
    std::lock_guard<std::mutex> lock(mu);
    state = s;
    reason = r;
    exit_code = e;
  }
  int Count(const std::string& program) {
    std::lock_guard<std::mutex> lock(mu);
    int n = 0;
    for (const auto& c : calls) n += c[0] == "/slurm/" + program ? 1 : 0;
    return n;
  }
  CommandRunner Runner() {
    return [this](const std::vector<std::string>& argv, const std::string& in) {
      std::lock_guard<std::mutex> lock(mu);
      calls.push_back(argv);
      CommandResult r;
      r.exit_code = 0;
      const std::string& p = argv[0];
      if (p == "/slurm/sbatch") {
        script = in;
        if (sbatch_refuses) {
          r.exit_code = 1;
          r.err =
              "sbatch: error: Batch job submission failed: Requested node configuration is "
              "not available\n";
        } else {
          r.out = "17\n";
        }
      } else if (controller_down) {
        r.exit_code = 1;
        r.err = "slurm_load_jobs error: Unable to contact slurm controller (connect failure)\n";
      } else if (p == "/slurm/squeue") {
        if (forgotten) {
          r.exit_code = 1;
          r.err = "slurm_load_jobs error: Invalid job id specified\n";
        } else {
          r.out = "17|" + state + "|" + reason + "\n";
        }
      } else if (p == "/slurm/scontrol") {
        if (forgotten) {
          r.exit_code = 1;
          r.err = "slurm_load_jobs error: Invalid job id specified\n";
        } else {
          r.out = "JobId=17 JobName=artiqn-run-1-job-2 JobState=" + state + " Reason=" + reason +
                  " ExitCode=" + exit_code + " TimeLimit=UNLIMITED\n";
        }
      }
      return engine::StatusOr<CommandResult>(r);
    };
  }
};

struct Ends {
  std::mutex mu;
  std::vector<std::string> pending;
  std::vector<std::string> running;
  std::optional<JobStatus> status;
  int exit_code = 0;
  std::string error;
  SlurmCallbacks Callbacks() {
    SlurmCallbacks cb;
    cb.on_pending = [this](int64_t, const std::string& reason) {
      std::lock_guard<std::mutex> lock(mu);
      pending.push_back(reason);
    };
    cb.on_running = [this](int64_t, const std::string& id) {
      std::lock_guard<std::mutex> lock(mu);
      running.push_back(id);
    };
    cb.on_finished = [this](int64_t, JobStatus s, int code, const std::string& e) {
      std::lock_guard<std::mutex> lock(mu);
      status = s;
      exit_code = code;
      error = e;
    };
    return cb;
  }
  bool Finished() {
    std::lock_guard<std::mutex> lock(mu);
    return status.has_value();
  }
};

SlurmExecutorOptions Options(double heartbeat_s = 30.0, double grace_s = 0.3) {
  SlurmExecutorOptions o;
  o.config.bin_dir = "/slurm";
  o.config.server_url = "http://127.0.0.1:1";
  o.config.poll_s = 0.02;
  o.heartbeat_timeout_s = heartbeat_s;
  o.end_grace_s = grace_s;
  return o;
}

SlurmSubmission Job() {
  SlurmSubmission s;
  s.job_id = 2;
  s.run_id = 1;
  s.spec_json = R"({"kind":"train"})";
  s.token = "tok";
  s.artiqn_binary = "/usr/bin/artiqn";
  return s;
}

TEST(SlurmExecutorTest, FollowsAJobFromPendingToCompleted) {
  FakeSlurm slurm;
  Ends ends;
  SlurmExecutor ex(Options(), ends.Callbacks(), slurm.Runner());
  engine::StatusOr<std::string> id = ex.Submit(Job());
  ASSERT_TRUE(id.ok()) << id.status().ToString();
  EXPECT_EQ(*id, "17");
  EXPECT_NE(slurm.script.find("remote-job"), std::string::npos) << "the script went to stdin";
  ASSERT_TRUE(PollUntil(
      [&] {
        std::lock_guard<std::mutex> lock(ends.mu);
        return ex.queued_count() == 1 && !ends.pending.empty();
      },
      5));
  EXPECT_EQ(ends.pending.front(), "Priority");
  slurm.Set("RUNNING", "None");
  ASSERT_TRUE(PollUntil([&] { return ex.running_count() == 1; }, 5));
  EXPECT_EQ(ends.running, std::vector<std::string>{"17"});
  slurm.Set("COMPLETED", "None");
  ex.RelayEnded(2, RelayExit{0, ""});
  ASSERT_TRUE(PollUntil([&] { return ends.Finished(); }, 5));
  EXPECT_EQ(*ends.status, JobStatus::kSucceeded);
  EXPECT_FALSE(ex.Tracks(2));
  EXPECT_EQ(ends.running.size(), 1u) << "one start, however many polls saw it running";
}

TEST(SlurmExecutorTest, AnEndedJobWaitsForItsLastLinesOnlyUpToTheGrace) {
  FakeSlurm slurm;
  Ends ends;
  SlurmExecutor ex(Options(30.0, /*grace_s=*/0.5), ends.Callbacks(), slurm.Runner());
  ASSERT_TRUE(ex.Submit(Job()).ok());
  slurm.Set("FAILED", "JobLaunchFailure", "0:9");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(PollUntil([&] { return ends.Finished(); }, 5));
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.45);
  EXPECT_EQ(*ends.status, JobStatus::kFailed);
  EXPECT_EQ(ends.exit_code, 137);
  EXPECT_EQ(ends.error, "Slurm: FAILED (JobLaunchFailure), killed by signal 9");
}

TEST(SlurmExecutorTest, ARunningJobThatGoesQuietIsCancelledAndFailed) {
  FakeSlurm slurm;
  Ends ends;
  SlurmExecutor ex(Options(/*heartbeat_s=*/0.4), ends.Callbacks(), slurm.Runner());
  ASSERT_TRUE(ex.Submit(Job()).ok());
  slurm.Set("RUNNING", "None");
  ASSERT_TRUE(PollUntil([&] { return ex.running_count() == 1; }, 5));
  // Heard from every 50 ms for a second: alive.
  for (int i = 0; i < 20; ++i) {
    ex.Heard(2);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_FALSE(ends.Finished());
  EXPECT_EQ(slurm.Count("scancel"), 0);
  ASSERT_TRUE(PollUntil([&] { return ends.Finished(); }, 5));
  EXPECT_EQ(*ends.status, JobStatus::kFailed);
  EXPECT_EQ(ends.error, "no heartbeat for 0.4 s; Slurm job 17 was cancelled");
  EXPECT_EQ(slurm.Count("scancel"), 1);
}

TEST(SlurmExecutorTest, AJobSlurmForgotEndsByItsOwnAccountOrAsFailed) {
  for (const bool relay_said : {true, false}) {
    FakeSlurm slurm;
    Ends ends;
    SlurmExecutor ex(Options(), ends.Callbacks(), slurm.Runner());
    ASSERT_TRUE(ex.Submit(Job()).ok());
    {
      std::lock_guard<std::mutex> lock(slurm.mu);
      slurm.forgotten = true;
    }
    if (relay_said) ex.RelayEnded(2, RelayExit{job_protocol::kExitCancelled, "cancelled"});
    ASSERT_TRUE(PollUntil([&] { return ends.Finished(); }, 5));
    if (relay_said) {
      EXPECT_EQ(*ends.status, JobStatus::kCancelled);
    } else {
      EXPECT_EQ(*ends.status, JobStatus::kFailed);
      EXPECT_EQ(ends.error, "Slurm no longer knows job 17 and the job sent no end of its own");
    }
  }
}

TEST(SlurmExecutorTest, AControllerThatDoesNotAnswerIsAskedAgainNotBelieved) {
  FakeSlurm slurm;
  Ends ends;
  SlurmExecutor ex(Options(/*heartbeat_s=*/30.0), ends.Callbacks(), slurm.Runner());
  ASSERT_TRUE(ex.Submit(Job()).ok());
  {
    std::lock_guard<std::mutex> lock(slurm.mu);
    slurm.controller_down = true;
  }
  const int before = slurm.Count("squeue");
  ASSERT_TRUE(PollUntil([&] { return slurm.Count("squeue") > before + 5; }, 5));
  EXPECT_FALSE(ends.Finished());
  EXPECT_TRUE(ex.Tracks(2));
  {
    std::lock_guard<std::mutex> lock(slurm.mu);
    slurm.controller_down = false;
  }
  slurm.Set("COMPLETED", "None");
  ex.RelayEnded(2, RelayExit{0, ""});
  ASSERT_TRUE(PollUntil([&] { return ends.Finished(); }, 5));
  EXPECT_EQ(*ends.status, JobStatus::kSucceeded);
}

TEST(SlurmExecutorTest, CancelIsAnScancelAndEndsCancelled) {
  FakeSlurm slurm;
  Ends ends;
  SlurmExecutor ex(Options(), ends.Callbacks(), slurm.Runner());
  ASSERT_TRUE(ex.Submit(Job()).ok());
  EXPECT_FALSE(ex.Cancel(99)) << "not a job of this executor";
  ASSERT_TRUE(ex.Cancel(2));
  EXPECT_EQ(slurm.Count("scancel"), 1);
  slurm.Set("CANCELLED", "None", "0:15");
  ASSERT_TRUE(PollUntil([&] { return ends.Finished(); }, 5));
  EXPECT_EQ(*ends.status, JobStatus::kCancelled);
  EXPECT_EQ(ends.error, "cancelled");
}

TEST(SlurmExecutorTest, ARefusedSbatchIsAnErrorInSlurmsWords) {
  FakeSlurm slurm;
  slurm.sbatch_refuses = true;
  Ends ends;
  SlurmExecutor ex(Options(), ends.Callbacks(), slurm.Runner());
  engine::StatusOr<std::string> id = ex.Submit(Job());
  ASSERT_FALSE(id.ok());
  EXPECT_NE(id.status().message().find("Requested node configuration is not available"),
            std::string::npos)
      << id.status().ToString();
  EXPECT_FALSE(ex.Tracks(2));
}

TEST(SlurmExecutorTest, ShutdownLeavesTheSlurmJobRunning) {
  FakeSlurm slurm;
  Ends ends;
  {
    SlurmExecutor ex(Options(), ends.Callbacks(), slurm.Runner());
    ASSERT_TRUE(ex.Submit(Job()).ok());
    slurm.Set("RUNNING", "None");
    ASSERT_TRUE(PollUntil([&] { return ex.running_count() == 1; }, 5));
  }
  EXPECT_EQ(slurm.Count("scancel"), 0);
  EXPECT_FALSE(ends.Finished());
  // A new executor (a restarted server) takes it up again.
  SlurmExecutor again(Options(), ends.Callbacks(), slurm.Runner());
  again.Attach(2, "17", /*running=*/true);
  EXPECT_EQ(again.running_count(), 1);
  slurm.Set("COMPLETED", "None");
  again.RelayEnded(2, RelayExit{0, ""});
  ASSERT_TRUE(PollUntil([&] { return ends.Finished(); }, 5));
  EXPECT_EQ(*ends.status, JobStatus::kSucceeded);
}

}  // namespace
}  // namespace server
