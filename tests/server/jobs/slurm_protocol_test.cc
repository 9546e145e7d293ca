// The Slurm protocol as pure functions: the executor config, the sbatch command line and the
// batch script (run by a real /bin/sh against a stand-in artiqn), squeue / scontrol lines as
// Slurm 22.05 prints them (docs/slurm.md), and the states mapped onto a run's status.
#include "server/jobs/slurm_protocol.h"

#include <algorithm>
#include <fstream>

#include <gtest/gtest.h>

#include "server/jobs/run_command.h"
#include "tests/server/jobs/job_test_util.h"
#include "tests/testutil/read_file.h"
#include "tests/testutil/temp_dir.h"

namespace server {
namespace {

using job_protocol::JobStatus;

bool Has(const std::vector<std::string>& argv, const std::string& arg) {
  return std::find(argv.begin(), argv.end(), arg) != argv.end();
}

TEST(SlurmConfigTest, ReadsEveryFieldAndNamesTheBadOne) {
  engine::StatusOr<SlurmConfig> c = ParseExecutorConfig(R"({"slurm": {
      "bin_dir": "/opt/slurm/bin", "partition": "debug", "account": "lab-1",
      "server_url": "http://10.0.0.5:8080/", "sbatch_args": ["--qos=short"], "cpus_per_task": 2,
      "mem_mb": 4000, "time_limit_min": 90, "artiqn_binary": "/usr/local/bin/artiqn",
      "node_tmp_dir": "/scratch", "poll_s": 0.5}})");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->bin_dir, "/opt/slurm/bin");
  EXPECT_EQ(c->server_url, "http://10.0.0.5:8080");  // the trailing slash dropped
  EXPECT_EQ(c->account, "lab-1");
  EXPECT_EQ(c->sbatch_args, std::vector<std::string>{"--qos=short"});
  EXPECT_EQ(c->cpus_per_task, 2);
  EXPECT_EQ(c->mem_mb, 4000);
  EXPECT_EQ(c->time_limit_min, 90);
  EXPECT_DOUBLE_EQ(c->poll_s, 0.5);

  const std::pair<const char*, const char*> bad[] = {
      {R"({"slurm": {}})", "slurm.server_url"},
      {R"({"kubernetes": {}})", "kubernetes"},
      {R"({})", "slurm"},
      {R"({"slurm": {"server_url": "ftp://x"}})", "slurm.server_url"},
      {R"({"slurm": {"server_url": "http://h:1", "partition": "a b"}})", "slurm.partition"},
      {R"({"slurm": {"server_url": "http://h:1", "bin_dir": "usr/bin"}})", "slurm.bin_dir"},
      {R"({"slurm": {"server_url": "http://h:1", "cpus_per_task": 0}})", "slurm.cpus_per_task"},
      {R"({"slurm": {"server_url": "http://h:1", "poll_s": 0}})", "slurm.poll_s"},
      {R"({"slurm": {"server_url": "http://h:1", "sbatch_args": ["-p x"]}})",
       "slurm.sbatch_args[0]"},
      {R"({"slurm": {"server_url": "http://h:1", "nope": 1}})", "slurm.nope"},
      {R"(not json)", "executor_config"},
      {R"({"": {"server_url": "http://h:1"}})", "executor_config"},  // found by the fuzzer
  };
  for (const auto& [text, field] : bad) {
    engine::StatusOr<SlurmConfig> r = ParseExecutorConfig(text);
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.status().field(), field) << text << ": " << r.status().ToString();
  }
}

TEST(SlurmConfigTest, ResourcesAreCheckedFieldByField) {
  engine::StatusOr<SlurmResources> r = ParseSlurmResources(
      R"({"cpus": 4, "mem_mb": 2000, "time_limit_min": 30, "partition": "gpu"})");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r->cpus, 4);
  EXPECT_EQ(*r->partition, "gpu");
  EXPECT_FALSE(r->account.has_value());
  for (const auto& [text, field] : std::vector<std::pair<std::string, std::string>>{
           {R"({"cpus": 0})", "resources.cpus"},
           {R"({"gpus": 1})", "resources.gpus"},
           {R"({"account": ";rm"})", "resources.account"},
           {R"([1])", "resources"}}) {
    engine::StatusOr<SlurmResources> bad = ParseSlurmResources(text);
    ASSERT_FALSE(bad.ok()) << text;
    EXPECT_EQ(bad.status().field(), field);
  }
}

SlurmConfig Config() {
  SlurmConfig c;
  c.server_url = "http://127.0.0.1:8080";
  c.partition = "debug";
  c.sbatch_args = {"--qos=short"};
  return c;
}

TEST(SbatchTest, TheCommandLineCarriesTheRunAndTheResourcesButNoSecret) {
  SlurmSubmission job;
  job.job_id = 9;
  job.run_id = 7;
  job.token = "secret-token";
  job.resources.cpus = 3;
  job.resources.time_limit_min = 45;
  const std::vector<std::string> argv = SbatchArgv(Config(), job);
  EXPECT_EQ(argv[0], "/usr/bin/sbatch");
  for (const char* want :
       {"--parsable", "--no-requeue", "--job-name=artiqn-run-7-job-9", "--export=ALL",
        "--partition=debug", "--cpus-per-task=3", "--time=45", "--qos=short"})
    EXPECT_TRUE(Has(argv, want)) << want;
  EXPECT_FALSE(Has(argv, "--mem=0")) << "no memory asked: the partition's default";
  for (const std::string& a : argv) EXPECT_EQ(a.find("secret"), std::string::npos) << a;
  // A job's own partition wins over the config's.
  job.resources.partition = "long";
  EXPECT_TRUE(Has(SbatchArgv(Config(), job), "--partition=long"));
}

TEST(SbatchTest, SlurmCommandsSeeSlurmsEnvironmentAndNotTheServers) {
  const char* server_env[] = {"PATH=/usr/bin",
                              "SLURM_CONF=/etc/slurm/slurm.conf",
                              "ARTIQN_TOKEN=admin-secret",
                              "HOME=/root",
                              "LC_ALL=C.UTF-8",
                              "AWS_SECRET_ACCESS_KEY=x",
                              "SLURMISH=no",
                              nullptr};
  EXPECT_EQ(SlurmEnvironment(server_env),
            (std::vector<std::string>{"PATH=/usr/bin", "SLURM_CONF=/etc/slurm/slurm.conf",
                                      "HOME=/root", "LC_ALL=C.UTF-8"}));
}

TEST(SbatchTest, TheBatchScriptRunsUnderShAndHandsOverSpecAndToken) {
  testutil::TempDir dir;
  // A stand-in for artiqn that records its arguments, its token and the spec it was given.
  const std::string fake = testing_util::WriteScript(
      dir.path(), "artiqn",
      "out=" + dir.path() +
          "/seen\n"
          "printf '%s\\n' \"$@\" > $out.args\n"
          "printf '%s' \"$ARTIQN_JOB_TOKEN\" > $out.token\n"
          "while [ $# -gt 0 ]; do [ \"$1\" = --spec ] && cp \"$2\" $out.spec; shift; done\n");
  SlurmConfig c = Config();
  c.node_tmp_dir = dir.path();
  SlurmSubmission job;
  job.job_id = 12;
  job.run_id = 4;
  job.artiqn_binary = fake;
  job.token = "t0k'en with \"quotes\" $HOME";
  job.spec_json = R"j({"kind":"train","name":"it's $(not run)","config":{"frames":5}})j";
  const std::string script_path = dir.path() + "/batch.sh";
  std::ofstream(script_path) << BatchScript(c, job);
  engine::StatusOr<CommandResult> r = RunCommand({"/bin/sh", script_path}, "", 10.0);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->exit_code, 0) << r->err;
  EXPECT_EQ(testutil::ReadFile(dir.path() + "/seen.token"), job.token);
  EXPECT_EQ(testutil::ReadFile(dir.path() + "/seen.spec"), job.spec_json + "\n");
  const std::string args = testutil::ReadFile(dir.path() + "/seen.args");
  EXPECT_NE(args.find("remote-job\n--server\nhttp://127.0.0.1:8080\n--job\n12\n"),
            std::string::npos)
      << args;
  EXPECT_NE(args.find("--remove-work-dir"), std::string::npos);
}

TEST(SlurmOutputTest, SbatchSqueueAndScontrolAsSlurmPrintsThem) {
  EXPECT_EQ(*ParseSbatchOutput("41\n"), "41");
  EXPECT_EQ(*ParseSbatchOutput("41;cluster\n"), "41");
  EXPECT_FALSE(ParseSbatchOutput("sbatch: error: Batch job submission failed\n").ok());

  const std::vector<SlurmJobState> q =
      ParseSqueue("3|RUNNING|None\n4|PENDING|Resources\ngarbage\n5|CANCELLED by 0|None\n");
  ASSERT_EQ(q.size(), 3u);
  EXPECT_EQ(q[1].id, "4");
  EXPECT_EQ(q[1].reason, "Resources");
  EXPECT_EQ(q[2].state, "CANCELLED");

  engine::StatusOr<SlurmJobState> s = ParseScontrolJob(
      "JobId=7 JobName=artiqn-run-3-job-7 UserId=root(0) GroupId=root(0) Priority=1 "
      "JobState=FAILED Reason=NonZeroExitCode Dependency=(null) Requeue=0 Restarts=0 "
      "BatchFlag=1 Reboot=0 ExitCode=3:0 RunTime=00:00:01 TimeLimit=00:01:00 "
      "NodeList=localhost\n");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->state, "FAILED");
  EXPECT_EQ(s->reason, "NonZeroExitCode");
  EXPECT_EQ(*s->exit_status, 3);
  EXPECT_EQ(*s->exit_signal, 0);
  EXPECT_EQ(*s->time_limit_min, 1);
  EXPECT_EQ(ParseScontrolJob("slurm_load_jobs error: Invalid job id specified\n").status().code(),
            engine::StatusCode::kNotFound);
}

TEST(SlurmStateTest, PhasesAndEndsMapOntoTheRunStatus) {
  EXPECT_EQ(PhaseOf("PENDING"), SlurmPhase::kPending);
  EXPECT_EQ(PhaseOf("CONFIGURING"), SlurmPhase::kPending);
  EXPECT_EQ(PhaseOf("RUNNING"), SlurmPhase::kRunning);
  EXPECT_EQ(PhaseOf("COMPLETING"), SlurmPhase::kRunning);  // lines may still arrive
  EXPECT_EQ(PhaseOf("NODE_FAIL"), SlurmPhase::kEnded);

  auto state = [](const char* st, const char* reason, int status, int signal) {
    SlurmJobState s;
    s.state = st;
    s.reason = reason;
    s.exit_status = status;
    s.exit_signal = signal;
    s.time_limit_min = 1;
    return s;
  };
  struct Case {
    SlurmJobState s;
    std::optional<RelayExit> relay;
    bool cancel_requested;
    JobStatus status;
    int exit_code;
    const char* error;
  };
  const Case cases[] = {
      {state("COMPLETED", "None", 0, 0), RelayExit{0, ""}, false, JobStatus::kSucceeded, 0, ""},
      {state("COMPLETED", "None", 0, 0), std::nullopt, false, JobStatus::kSucceeded, 0, ""},
      {state("FAILED", "NonZeroExitCode", 1, 0), RelayExit{1, "config.frames: must be > 0"}, false,
       JobStatus::kFailed, 1, "config.frames: must be > 0"},
      {state("FAILED", "NonZeroExitCode", 137, 0), RelayExit{137, "killed by signal 9"}, false,
       JobStatus::kFailed, 137, "killed by signal 9"},
      {state("FAILED", "JobLaunchFailure", 0, 9), std::nullopt, false, JobStatus::kFailed, 137,
       "Slurm: FAILED (JobLaunchFailure), killed by signal 9"},
      {state("CANCELLED", "None", 0, 15), std::nullopt, true, JobStatus::kCancelled, 143,
       "cancelled"},
      {state("CANCELLED", "None", 0, 15), std::nullopt, false, JobStatus::kCancelled, 143,
       "cancelled in Slurm (not by this server)"},
      {state("FAILED", "NonZeroExitCode", 3, 0), RelayExit{3, ""}, true, JobStatus::kCancelled, 3,
       "cancelled"},
      {state("TIMEOUT", "TimeLimit", 0, 15), std::nullopt, false, JobStatus::kFailed, 143,
       "Slurm: TIMEOUT (the time limit of 1 min was reached)"},
      {state("NODE_FAIL", "NodeDown", 0, 0), std::nullopt, false, JobStatus::kFailed, 0,
       "Slurm: NODE_FAIL (the node running the job failed: NodeDown)"},
      {state("OUT_OF_MEMORY", "OutOfMemory", 0, 9), std::nullopt, false, JobStatus::kFailed, 137,
       "Slurm: OUT_OF_MEMORY (OutOfMemory)"},
  };
  for (const Case& c : cases) {
    const SlurmVerdict v = VerdictOf(c.s, c.relay, c.cancel_requested);
    const std::string what = c.s.state + "/" + c.s.reason;
    EXPECT_EQ(v.status, c.status) << what;
    EXPECT_EQ(v.exit_code, c.exit_code) << what;
    EXPECT_EQ(v.error, c.error) << what;
  }
}

}  // namespace
}  // namespace server
