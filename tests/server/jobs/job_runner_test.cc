// JobRunner with small shell scripts posing as `artiqn run-job`: spec and arguments, exit codes,
// stderr in the error, hangs, grace kills, over-long lines, queueing, cancel of queued jobs,
// commands on stdin, shutdown, and no leaked children or descriptors.
#include "server/jobs/job_runner.h"

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include "tests/server/jobs/job_test_util.h"
#include "tests/testutil/process.h"

namespace server {
namespace {

using testing_util::CountOpenFds;
using testing_util::Recorder;
using testing_util::TempDir;
using testing_util::WriteScript;

// Prints a line, then heartbeats until SIGTERM, which it answers like run-job (exit 3).
constexpr char kPoliteLoop[] =
    R"(trap 'echo "{\"type\":\"done\",\"status\":\"cancelled\"}"; exit 3' TERM
echo '{"type":"started"}'
while :; do echo '{"type":"heartbeat"}'; sleep 0.1; done)";

class JobRunnerTest : public ::testing::Test {
 protected:
  void TearDown() override { EXPECT_TRUE(rec_.errors().empty()) << rec_.errors().front(); }

  JobRunnerOptions Options(const std::string& binary, int max_jobs = 2) {
    JobRunnerOptions o;
    o.binary = binary;
    o.work_dir = dir_.path() + "/work";
    o.max_jobs = max_jobs;
    o.heartbeat_timeout_s = 30.0;
    o.cancel_grace_s = 10.0;
    return o;
  }
  std::string Script(const std::string& name, const std::string& body) {
    return WriteScript(dir_.path(), name, body);
  }
  static JobLaunch Launch(int64_t id, const std::string& spec = "{}") {
    JobLaunch l;
    l.job_id = id;
    l.run_id = 100 + id;
    l.spec_json = spec;
    return l;
  }

  TempDir dir_;
  Recorder rec_;
};

TEST_F(JobRunnerTest, PassesSpecAndArgumentsAndClosesOtherDescriptors) {
  JobRunnerOptions options = Options(Script("echo.sh", R"(printf '%s\n' "$*"
cat "$3"
echo
exec ls /proc/self/fd)"));
  options.extra_args = {"--x", "y"};
  JobRunner runner(options, rec_.Callbacks());
  runner.Submit(Launch(7, R"({"hello": 1})"));
  ASSERT_TRUE(rec_.WaitFinished(7));
  EXPECT_EQ(rec_.finished(7).status, "succeeded");
  EXPECT_EQ(rec_.finished(7).exit_code, 0);
  EXPECT_EQ(rec_.finished(7).error, "");
  EXPECT_GT(rec_.pid(7), 0);

  const std::vector<std::string> lines = rec_.lines(7);
  ASSERT_GE(lines.size(), 3u);
  const std::string spec_path = runner.JobDir(7) + "/spec.json";
  EXPECT_EQ(lines[0], "run-job --spec " + spec_path + " --x y");
  EXPECT_EQ(lines[1], R"({"hello": 1})");
  // ls sees stdin, stdout, stderr and the descriptor of the folder it lists, nothing else.
  const std::set<std::string> fds(lines.begin() + 2, lines.end());
  for (const std::string& fd : fds)
    EXPECT_TRUE(fd == "0" || fd == "1" || fd == "2" || fd == "3") << fd;
  EXPECT_TRUE(std::filesystem::exists(spec_path));
  EXPECT_TRUE(std::filesystem::exists(runner.JobDir(7) + "/stderr.log"));
}

TEST_F(JobRunnerTest, CrashReportsExitCodeAndLastStderrLine) {
  JobRunner runner(Options(Script("crash.sh", R"(echo '{"type":"started"}'
echo 'loading the model' >&2
echo 'boom: model file is corrupt' >&2
exit 7)")),
                   rec_.Callbacks());
  runner.Submit(Launch(1));
  ASSERT_TRUE(rec_.WaitFinished(1));
  EXPECT_EQ(rec_.finished(1).status, "failed");
  EXPECT_EQ(rec_.finished(1).exit_code, 7);
  EXPECT_EQ(rec_.finished(1).error, "exit code 7: boom: model file is corrupt");
  EXPECT_EQ(rec_.lines(1), std::vector<std::string>{R"({"type":"started"})"});
}

TEST_F(JobRunnerTest, SilentChildIsKilledForMissingHeartbeat) {
  JobRunnerOptions options = Options(Script("hang.sh", R"(echo '{"type":"started"}'
sleep 1000 &
echo "{\"sleeper\": $!}"
wait)"));
  options.heartbeat_timeout_s = 1.0;
  JobRunner runner(options, rec_.Callbacks());
  const auto start = std::chrono::steady_clock::now();
  runner.Submit(Launch(1));
  ASSERT_TRUE(rec_.WaitFinished(1));
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(rec_.finished(1).status, "failed");
  EXPECT_EQ(rec_.finished(1).error, "no heartbeat for 1s");
  EXPECT_EQ(rec_.finished(1).exit_code, 128 + SIGKILL);
  EXPECT_GE(elapsed, 1.0);
  EXPECT_LT(elapsed, 20.0);
  // The whole process group went down: the background sleep too (gone or a zombie of init).
  const std::vector<std::string> lines = rec_.lines(1);
  ASSERT_EQ(lines.size(), 2u);
  const int sleeper = nlohmann::json::parse(lines[1])["sleeper"].get<int>();
  EXPECT_TRUE(testing_util::PollUntil([&] { return testutil::ProcessGone(sleeper); }))
      << "the background sleep " << sleeper << " outlived its job";
}

TEST_F(JobRunnerTest, CancelEndsPolitelyWithinTheGrace) {
  JobRunner runner(Options(Script("polite.sh", kPoliteLoop)), rec_.Callbacks());
  runner.Submit(Launch(1));
  ASSERT_TRUE(rec_.WaitLineType(1, "heartbeat"));  // the trap is installed
  EXPECT_TRUE(runner.Cancel(1));
  ASSERT_TRUE(rec_.WaitFinished(1));
  EXPECT_EQ(rec_.finished(1).status, "cancelled");
  EXPECT_EQ(rec_.finished(1).exit_code, 3);
  EXPECT_EQ(rec_.finished(1).error, "cancelled by request");
  EXPECT_EQ(rec_.types(1).back(), "done");
  EXPECT_FALSE(runner.Cancel(1));  // already finished
}

TEST_F(JobRunnerTest, ChildIgnoringTermIsKilledAfterTheGrace) {
  JobRunnerOptions options = Options(Script("stubborn.sh", R"(trap '' TERM
echo '{"type":"started"}'
while :; do echo '{"type":"heartbeat"}'; sleep 0.1; done)"));
  options.cancel_grace_s = 0.5;
  JobRunner runner(options, rec_.Callbacks());
  runner.Submit(Launch(1));
  ASSERT_TRUE(rec_.WaitLineType(1, "started"));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(runner.Cancel(1));
  ASSERT_TRUE(rec_.WaitFinished(1));
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(rec_.finished(1).status, "cancelled");
  EXPECT_EQ(rec_.finished(1).error, "killed after 0.5 s grace");
  EXPECT_EQ(rec_.finished(1).exit_code, 128 + SIGKILL);
  EXPECT_GE(elapsed, 0.5);
}

TEST_F(JobRunnerTest, OverlongLineFailsTheJob) {
  JobRunner runner(Options(Script("flood.sh", R"(echo '{"type":"started"}'
head -c 17000000 /dev/zero | tr '\0' a
echo
sleep 1000)")),
                   rec_.Callbacks());
  runner.Submit(Launch(1));
  ASSERT_TRUE(rec_.WaitFinished(1));
  EXPECT_EQ(rec_.finished(1).status, "failed");
  EXPECT_NE(rec_.finished(1).error.find("longer than 16 MiB"), std::string::npos)
      << rec_.finished(1).error;
  EXPECT_EQ(rec_.lines(1).size(), 1u);
}

TEST_F(JobRunnerTest, MissingBinaryFailsWithoutStarting) {
  JobRunner runner(Options(dir_.path() + "/no-such-binary"), rec_.Callbacks());
  runner.Submit(Launch(1));
  ASSERT_TRUE(rec_.WaitFinished(1));
  EXPECT_EQ(rec_.finished(1).status, "failed");
  EXPECT_EQ(rec_.finished(1).exit_code, -1);
  EXPECT_NE(rec_.finished(1).error.find("cannot start job"), std::string::npos)
      << rec_.finished(1).error;
  EXPECT_FALSE(rec_.has_started(1));
}

TEST_F(JobRunnerTest, QueueRunsJobsOneAtATimeInOrder) {
  JobRunner runner(Options(Script("short.sh", R"(echo '{"type":"started"}'
sleep 0.2
echo '{"type":"done","status":"succeeded"}')"),
                           /*max_jobs=*/1),
                   rec_.Callbacks());
  for (int64_t id : {1, 2, 3}) runner.Submit(Launch(id));
  EXPECT_LE(runner.running_count(), 1);
  ASSERT_TRUE(rec_.WaitFinished(3));
  for (int64_t id : {1, 2, 3}) EXPECT_EQ(rec_.finished(id).status, "succeeded") << id;
  EXPECT_EQ(rec_.order(), (std::vector<std::string>{"start 1", "finish 1", "start 2", "finish 2",
                                                    "start 3", "finish 3"}));
  EXPECT_EQ(rec_.max_running(), 1);
  EXPECT_EQ(runner.queued_count(), 0);
}

TEST_F(JobRunnerTest, CancelOfAQueuedJobReportsWithoutStarting) {
  JobRunner runner(Options(Script("polite.sh", kPoliteLoop), /*max_jobs=*/1), rec_.Callbacks());
  runner.Submit(Launch(1));
  runner.Submit(Launch(2));
  ASSERT_TRUE(rec_.WaitLineType(1, "heartbeat"));
  EXPECT_EQ(runner.running_count(), 1);
  EXPECT_EQ(runner.queued_count(), 1);
  EXPECT_TRUE(runner.Cancel(2));
  ASSERT_TRUE(rec_.WaitFinished(2));
  EXPECT_EQ(rec_.finished(2).status, "cancelled");
  EXPECT_EQ(rec_.finished(2).exit_code, -1);
  EXPECT_FALSE(rec_.has_started(2));
  EXPECT_FALSE(runner.Cancel(2));
  EXPECT_FALSE(runner.Cancel(99));
  EXPECT_EQ(runner.queued_count(), 0);
  EXPECT_FALSE(rec_.has_finished(1));  // the running job was not touched
  EXPECT_TRUE(runner.Cancel(1));
  ASSERT_TRUE(rec_.WaitFinished(1));
  EXPECT_EQ(rec_.finished(1).status, "cancelled");
  EXPECT_FALSE(std::filesystem::exists(runner.JobDir(2)));
}

TEST_F(JobRunnerTest, SendCommandWritesALineToStdin) {
  JobRunner runner(Options(Script("echo_stdin.sh", R"(echo '{"type":"started"}'
read line
echo "got $line")")),
                   rec_.Callbacks());
  EXPECT_FALSE(runner.SendCommand(1, R"({"op":"x"})"));  // unknown job
  runner.Submit(Launch(1));
  ASSERT_TRUE(rec_.WaitLineType(1, "started"));
  EXPECT_FALSE(runner.SendCommand(1, "two\nlines"));
  EXPECT_TRUE(runner.SendCommand(1, R"({"op":"x"})"));
  ASSERT_TRUE(rec_.WaitFinished(1));
  EXPECT_EQ(rec_.finished(1).status, "succeeded");
  EXPECT_EQ(rec_.lines(1).back(), R"(got {"op":"x"})");
  EXPECT_FALSE(runner.SendCommand(1, R"({"op":"x"})"));  // finished
}

TEST_F(JobRunnerTest, SendCommandToAClosedStdinFailsWithoutSigpipe) {
  JobRunner runner(Options(Script("no_stdin.sh", R"(exec 0<&-
echo '{"type":"started"}'
while :; do echo '{"type":"heartbeat"}'; sleep 0.1; done)")),
                   rec_.Callbacks());
  runner.Submit(Launch(1));
  ASSERT_TRUE(rec_.WaitLineType(1, "heartbeat"));
  // The first send may still land in the socket buffer; a later one sees the closed peer.
  bool refused = false;
  for (int i = 0; i < 10 && !refused; ++i) refused = !runner.SendCommand(1, R"({"op":"x"})");
  EXPECT_TRUE(refused);
  EXPECT_TRUE(runner.Cancel(1));
  ASSERT_TRUE(rec_.WaitFinished(1));
  EXPECT_EQ(rec_.finished(1).status, "cancelled");
}

TEST_F(JobRunnerTest, CallbacksMayCallBackIntoTheRunner) {
  std::unique_ptr<JobRunner> runner;
  server::JobCallbacks callbacks = rec_.Callbacks();
  auto record_finished = callbacks.on_finished;
  callbacks.on_finished = [&](int64_t id, job_protocol::JobStatus status, int code,
                              const std::string& error) {
    if (id == 1) runner->Submit(Launch(2));  // chain the next job from the callback
    runner->Cancel(id);                      // a no-op, but must not deadlock
    record_finished(id, status, code, error);
  };
  runner = std::make_unique<JobRunner>(Options(Script("quick.sh", "echo '{\"type\":\"done\"}'")),
                                       callbacks);
  runner->Submit(Launch(1));
  ASSERT_TRUE(rec_.WaitFinished(2));
  EXPECT_EQ(rec_.finished(1).status, "succeeded");
  EXPECT_EQ(rec_.finished(2).status, "succeeded");
  runner.reset();
}

TEST_F(JobRunnerTest, ShutdownCancelsEverythingAndLeavesNoChildrenOrDescriptors) {
  const int fds_before = CountOpenFds();
  {
    JobRunner runner(Options(Script("polite.sh", kPoliteLoop), /*max_jobs=*/1), rec_.Callbacks());
    runner.Submit(Launch(1));
    runner.Submit(Launch(2));
    ASSERT_TRUE(rec_.WaitLineType(1, "heartbeat"));
    runner.Shutdown();
    EXPECT_EQ(rec_.finished(1).status, "cancelled");
    EXPECT_EQ(rec_.finished(1).exit_code, 3);
    EXPECT_EQ(rec_.finished(2).status, "cancelled");
    EXPECT_FALSE(rec_.has_started(2));
    EXPECT_EQ(runner.running_count(), 0);
    EXPECT_EQ(runner.queued_count(), 0);
    runner.Submit(Launch(3));  // after shutdown: reported at once, never run
    EXPECT_EQ(rec_.finished(3).status, "cancelled");
    runner.Shutdown();  // idempotent
  }
  errno = 0;
  EXPECT_EQ(waitpid(-1, nullptr, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD);
  EXPECT_EQ(CountOpenFds(), fds_before);
}

}  // namespace
}  // namespace server
