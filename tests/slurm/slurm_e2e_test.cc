// The server's Slurm executor through a real one-node cluster (tests/slurm/cluster: Debian's
// munged, slurmctld and slurmd on loopback ports): a sweep of four tiny trainings ends as the
// same sweep run locally does (events and artefacts), a cancel mid-flight ends cancelled in
// Slurm and in the store, kill -9 on the node and heartbeats that stop fail the run with the
// reason, a server killed and restarted mid-sweep re-attaches and loses no event (replayed with
// since=), and a wrong token is refused. Skipped without Slurm or root.
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include "tests/server/e2e/e2e_util.h"
#include "tests/server/e2e/server_process.h"
#include "tests/server/ws/ws_test_client.h"
#include "tests/testutil/temp_dir.h"

namespace {

using e2e::Call;
using e2e::json;
using e2e::Reply;
using e2e::ServerProcess;

std::string Shell(const std::string& command) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof(buf), p)) out.append(buf, n);
  pclose(p);
  return out;
}

int FreePort() {
  return std::stoi(
      Shell("python3 -c 'import socket; s = socket.socket(); s.bind((\"127.0.0.1\", 0)); "
            "print(s.getsockname()[1])'"));
}

// The tiny training of the server tests, long enough to be caught mid-flight when asked.
std::string TrainConfig(int64_t frames, int seed) {
  return std::string(e2e::kTinyTrain) + ", \"frames\": " + std::to_string(frames) +
         ", \"seed\": " + std::to_string(seed) + ", \"checkpoint_every_frames\": 200}";
}

// A model file's weights: its container (engine/src/rl/model.cc) is magic[8], version u32,
// header length u32, the header (with wall-clock fields), payload length u64, payload, crc u32.
std::string ModelPayload(const std::string& bytes) {
  if (bytes.size() < 16) return "";
  uint32_t header = 0;
  for (int i = 0; i < 4; ++i)
    header |= static_cast<uint32_t>(static_cast<uint8_t>(bytes[12 + i])) << (8 * i);
  const size_t start = 16 + static_cast<size_t>(header) + 8;
  return start + 4 <= bytes.size() ? bytes.substr(start, bytes.size() - start - 4) : "";
}

class SlurmE2eTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (geteuid() != 0) {
      skip_ = "slurmd must run as root";
      return;
    }
    for (const char* program :
         {"/usr/bin/sbatch", "/usr/sbin/slurmctld", "/usr/sbin/slurmd", "/usr/sbin/munged"}) {
      if (access(program, X_OK) != 0) {
        skip_ = std::string(program) +
                " is missing: Slurm is not installed (scripts/setup with ARTIQN_SETUP_TEST=1)";
        return;
      }
    }
    work_ = testutil::MakeTempDir("artiqn_slurm_e2e");
    const std::string cluster = std::string(ARTIQN_SOURCE_DIR) + "/tests/slurm/cluster";
    const int rc = std::system(("PATH=$PATH:/usr/sbin bash " + cluster + " start " + work_ +
                                "/cluster > " + work_ + "/cluster.log 2>&1")
                                   .c_str());
    if (rc != 0) {
      skip_ = "";
      failed_start_ = "the test cluster did not start; see " + work_ + "/cluster.log";
      return;
    }
    setenv("SLURM_CONF", (work_ + "/cluster/slurm.conf").c_str(), 1);
  }
  static void TearDownTestSuite() {
    if (work_.empty()) return;
    const std::string cluster = std::string(ARTIQN_SOURCE_DIR) + "/tests/slurm/cluster";
    (void)std::system(("PATH=$PATH:/usr/sbin bash " + cluster + " stop " + work_ + "/cluster >> " +
                       work_ + "/cluster.log 2>&1")
                          .c_str());
  }

  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
    ASSERT_TRUE(failed_start_.empty()) << failed_start_;
    data_ = testutil::MakeTempDir("artiqn_slurm_server");
    port_ = FreePort();
    const std::string config = data_ + "/executor.json";
    std::ofstream(config) << R"({"slurm": {"bin_dir": "/usr/bin", "partition": "debug", )"
                          << R"("server_url": "http://127.0.0.1:)" << port_
                          << R"(", "poll_s": 0.25}})";
    server_args_ = {"--executor-config", config, "--max-jobs", "4", "--heartbeat-timeout", "8"};
    StartServer();
  }

  void StartServer() {
    server_ = std::make_unique<ServerProcess>(data_, server_args_);
    server_->set_ports(port_, 0);
    ASSERT_TRUE(server_->Start()) << "server did not start; see " << data_ << "/server.log";
    client_ = server_->Client();
  }

  json Job(int64_t job) {
    return Call(*client_, "GET", "/api/v1/jobs/" + std::to_string(job)).body;
  }
  json RunOf(int64_t run) {
    return Call(*client_, "GET", "/api/v1/runs/" + std::to_string(run)).body;
  }
  json WaitJob(int64_t job, int seconds = 180) { return e2e::WaitJob(*client_, job, seconds); }

  // A Slurm training; returns {job, run}.
  std::pair<int64_t, int64_t> LaunchSlurmTraining(int64_t frames, int seed = 1) {
    const Reply r = Call(*client_, "POST", "/api/v1/jobs",
                         R"({"kind": "train", "name": "slurm", "executor": "slurm", "config": )" +
                             TrainConfig(frames, seed) + "}");
    EXPECT_EQ(r.status, 201) << r.text;
    if (r.status != 201) return {0, 0};
    return {r.body["id"].get<int64_t>(), r.body["run_id"].get<int64_t>()};
  }

  // Waits until the run's summary shows at least `episodes` episodes.
  bool WaitEpisodes(int64_t run, int episodes, int seconds = 120) {
    return testutil::WaitUntil(
        [&] {
          const json r = RunOf(run);
          return r.contains("summary") && r["summary"].value("episode", 0) >= episodes;
        },
        seconds, 200);
  }

  std::string SlurmState(const std::string& slurm_id) {
    const std::string line = Shell("scontrol -o show job " + slurm_id);
    const size_t at = line.find("JobState=");
    return at == std::string::npos ? "" : line.substr(at + 9, line.find(' ', at) - at - 9);
  }

  // The pids of the Slurm job's batch step (the relay and its run-job child).
  std::vector<pid_t> BatchPids(const std::string& slurm_id) {
    std::vector<pid_t> pids;
    std::istringstream in(Shell("scontrol listpids " + slurm_id));
    for (std::string line; std::getline(in, line);) {
      std::istringstream fields(line);
      std::string pid, job, step;
      fields >> pid >> job >> step;
      if (step == "batch" && !pid.empty() && std::isdigit(static_cast<unsigned char>(pid[0])))
        pids.push_back(static_cast<pid_t>(std::stol(pid)));
    }
    return pids;
  }

  // Every episode of a run as the store has it, without wall-clock fields.
  std::vector<json> Episodes(int64_t run) {
    const json body =
        Call(*client_, "GET", "/api/v1/runs/" + std::to_string(run) + "/episodes?limit=1000").body;
    std::vector<json> out;
    for (json e : body.value("episodes", json::array())) {
      for (const char* key : {"frames_per_s", "elapsed_s", "eta_s", "unix_s", "t", "created_at"})
        e.erase(key);
      out.push_back(e);
    }
    return out;
  }

  static std::string skip_, failed_start_, work_;
  std::string data_;
  int port_ = 0;
  std::vector<std::string> server_args_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<httplib::Client> client_;
};

std::string SlurmE2eTest::skip_;
std::string SlurmE2eTest::failed_start_;
std::string SlurmE2eTest::work_;

TEST_F(SlurmE2eTest, ASweepOfFourTrainingsEndsAsTheSameSweepDoesLocally) {
  auto sweep = [&](const char* executor) {
    const std::string body = std::string(R"({"kind": "train", "name": ")") + executor +
                             R"(", "executor": ")" + executor + R"(", "base": )" +
                             TrainConfig(400, 1) +
                             R"(, "grid": {"seed": [1, 2], "gamma": [0.95, 0.99]}})";
    const Reply r = Call(*client_, "POST", "/api/v1/sweeps", body);
    EXPECT_EQ(r.status, 201) << r.text;
    return r.body.value("id", int64_t{0});
  };
  const int64_t local = sweep("local"), slurm = sweep("slurm");
  ASSERT_GT(local, 0);
  ASSERT_GT(slurm, 0);
  auto done = [&](int64_t id) {
    return e2e::PollUntil(
        *client_, "/api/v1/sweeps/" + std::to_string(id),
        [](const json& s) { return s.value("status", "") != "running"; }, 300);
  };
  const json a = done(local), b = done(slurm);
  ASSERT_EQ(a["status"], "succeeded") << a.dump();
  ASSERT_EQ(b["status"], "succeeded") << b.dump();
  ASSERT_EQ(a["points"].size(), 4u);
  ASSERT_EQ(b["points"].size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    const int64_t ra = a["points"][i]["run_id"], rb = b["points"][i]["run_id"];
    EXPECT_EQ(a["points"][i]["values"], b["points"][i]["values"]);
    // The same episodes (returns, losses, outcomes, frames) as the local run: the same job.
    const std::vector<json> ea = Episodes(ra), eb = Episodes(rb);
    ASSERT_GT(ea.size(), 1u);
    ASSERT_EQ(ea.size(), eb.size()) << "run " << ra << " vs " << rb;
    for (size_t k = 0; k < ea.size(); ++k) EXPECT_EQ(ea[k], eb[k]) << "episode " << k;
    // The same artefacts: a model and the last checkpoint at the same frame.
    const json fa = Call(*client_, "GET", "/api/v1/runs/" + std::to_string(ra) + "/artefacts").body;
    const json fb = Call(*client_, "GET", "/api/v1/runs/" + std::to_string(rb) + "/artefacts").body;
    ASSERT_TRUE(fb["model"].is_object()) << fb.dump();
    // The same weights, bit for bit (the headers differ in their wall-clock fields).
    const std::string ma =
        Call(*client_, "GET", "/api/v1/runs/" + std::to_string(ra) + "/model").text;
    const std::string mb =
        Call(*client_, "GET", "/api/v1/runs/" + std::to_string(rb) + "/model").text;
    ASSERT_FALSE(ModelPayload(ma).empty());
    EXPECT_TRUE(ModelPayload(ma) == ModelPayload(mb)) << "run " << ra << " vs " << rb;
    ASSERT_TRUE(fb["checkpoint"].is_object()) << fb.dump();
    EXPECT_EQ(fa["checkpoint"]["frames"], fb["checkpoint"]["frames"]);
  }
  // And the jobs ran in Slurm: each has its Slurm id, and Slurm says it completed.
  const json jobs = Call(*client_, "GET", "/api/v1/jobs?limit=20").body;
  int slurm_jobs = 0;
  for (const json& j : jobs["jobs"]) {
    if (j.value("executor", "") != "slurm") continue;
    ++slurm_jobs;
    EXPECT_EQ(SlurmState(j["slurm_job_id"]), "COMPLETED") << j.dump();
  }
  EXPECT_EQ(slurm_jobs, 4);
}

TEST_F(SlurmE2eTest, AnEvaluationOnSlurmFetchesItsModelsAndReportsAsTheLocalOneDoes) {
  // Models stay on the server: the job downloads them (inputs) and checks their SHA-256.
  auto eval = [&](const char* executor) {
    const Reply r = Call(
        *client_, "POST", "/api/v1/jobs",
        std::string(R"({"kind": "eval", "executor": ")") + executor +
            R"(", "config": {"iqn": "models/lab-iqn-s1.model", "dqn": "models/lab-dqn-s1.model", )"
            R"("n_obs": [2], "episodes": 2, "seed": 5, "preset": "reference"}})");
    EXPECT_EQ(r.status, 201) << r.text;
    const json ended = WaitJob(r.body.value("id", int64_t{0}), 240);
    EXPECT_EQ(ended["status"], "succeeded") << ended.dump();
    return r.body.value("run_id", int64_t{0});
  };
  const int64_t local = eval("local"), slurm = eval("slurm");
  const json a = Call(*client_, "GET", "/api/v1/runs/" + std::to_string(local) + "/report").body;
  const json b = Call(*client_, "GET", "/api/v1/runs/" + std::to_string(slurm) + "/report").body;
  ASSERT_TRUE(a.contains("eval")) << a.dump();
  // IQN at 5 alphas, ART-IQN, Oracle, Reactive and DQN, at one n_obs.
  ASSERT_EQ(a["eval"].size(), 9u) << a["eval"].dump();
  EXPECT_EQ(a["eval"], b["eval"]);
}

TEST_F(SlurmE2eTest, ACancelMidFlightEndsCancelledInSlurmAndInTheStore) {
  const auto [job, run] = LaunchSlurmTraining(1000000);
  ASSERT_TRUE(WaitEpisodes(run, 2)) << RunOf(run).dump();
  const std::string slurm_id = Job(job)["slurm_job_id"];
  const Reply cancel =
      Call(*client_, "POST", "/api/v1/jobs/" + std::to_string(job) + "/cancel", "{}");
  ASSERT_EQ(cancel.status, 202) << cancel.text;
  const json ended = WaitJob(job, 60);
  EXPECT_EQ(ended["status"], "cancelled") << ended.dump();
  EXPECT_EQ(RunOf(run)["status"], "cancelled");
  EXPECT_EQ(SlurmState(slurm_id), "CANCELLED");
  // The job checkpointed on its way out, and the checkpoint reached the store.
  const json files =
      Call(*client_, "GET", "/api/v1/runs/" + std::to_string(run) + "/artefacts").body;
  ASSERT_TRUE(files["checkpoint"].is_object()) << files.dump();
  const int64_t frames = files["checkpoint"]["frames"];
  const size_t episodes = Episodes(run).size();
  // Resumed, on Slurm again: the new job downloads that checkpoint and trains on from it.
  const Reply resumed =
      Call(*client_, "POST", "/api/v1/runs/" + std::to_string(run) + "/resume", "{}");
  ASSERT_EQ(resumed.status, 201) << resumed.text;
  const int64_t again = resumed.body["id"];
  EXPECT_EQ(Job(again)["executor"], "slurm");
  ASSERT_TRUE(WaitEpisodes(run, static_cast<int>(episodes) + 1)) << RunOf(run).dump();
  const std::vector<json> eps = Episodes(run);
  EXPECT_GT(eps[episodes]["frames"].get<int64_t>(), frames) << "it went on from the checkpoint";
  Call(*client_, "POST", "/api/v1/jobs/" + std::to_string(again) + "/cancel", "{}");
  EXPECT_EQ(WaitJob(again, 60)["status"], "cancelled");
}

TEST_F(SlurmE2eTest, KillNineOnTheNodeFailsTheRunWithSlurmsReason) {
  const auto [job, run] = LaunchSlurmTraining(1000000);
  ASSERT_TRUE(WaitEpisodes(run, 1)) << RunOf(run).dump();
  const std::string slurm_id = Job(job)["slurm_job_id"];
  const std::vector<pid_t> pids = BatchPids(slurm_id);
  ASSERT_FALSE(pids.empty()) << Shell("scontrol listpids " + slurm_id);
  // The batch script's own process: the relay (the script exec'd it).
  ASSERT_EQ(kill(pids.front(), SIGKILL), 0);
  const json ended = WaitJob(job, 60);
  EXPECT_EQ(ended["status"], "failed") << ended.dump();
  EXPECT_EQ(ended["error"], "Slurm: FAILED (JobLaunchFailure), killed by signal 9") << ended.dump();
  EXPECT_EQ(SlurmState(slurm_id), "FAILED");
}

TEST_F(SlurmE2eTest, AJobWhoseHeartbeatsStopIsFailedAndCancelledInSlurm) {
  const auto [job, run] = LaunchSlurmTraining(1000000);
  ASSERT_TRUE(WaitEpisodes(run, 1)) << RunOf(run).dump();
  const std::string slurm_id = Job(job)["slurm_job_id"];
  // Frozen, not dead: Slurm still has it running, but nothing reaches the server.
  for (pid_t p : BatchPids(slurm_id)) kill(p, SIGSTOP);
  const json ended = WaitJob(job, 60);
  EXPECT_EQ(ended["status"], "failed") << ended.dump();
  EXPECT_EQ(ended["error"], "no heartbeat for 8 s; Slurm job " + slurm_id + " was cancelled");
  EXPECT_TRUE(testutil::WaitUntil([&] { return SlurmState(slurm_id) == "CANCELLED"; }, 30, 250))
      << SlurmState(slurm_id);
}

TEST_F(SlurmE2eTest, AServerKilledMidSweepReattachesAndLosesNoEvent) {
  const Reply r = Call(*client_, "POST", "/api/v1/sweeps",
                       R"({"kind": "train", "name": "restart", "executor": "slurm", "base": )" +
                           TrainConfig(20000, 1) + R"(, "grid": {"seed": [1, 2]}})");
  ASSERT_EQ(r.status, 201) << r.text;
  const int64_t sweep = r.body["id"];
  const int64_t run = r.body["points"][0]["run_id"];
  ASSERT_TRUE(WaitEpisodes(run, 2)) << RunOf(run).dump();
  ASSERT_EQ(RunOf(run)["status"], "running") << RunOf(run).dump();
  server_->Stop(SIGKILL);                                // a crash, mid-sweep
  std::this_thread::sleep_for(std::chrono::seconds(3));  // the jobs go on, and queue their lines
  StartServer();
  const json s = e2e::PollUntil(
      *client_, "/api/v1/sweeps/" + std::to_string(sweep),
      [](const json& x) { return x.value("status", "") != "running"; }, 240);
  ASSERT_EQ(s["status"], "succeeded") << s.dump();
  for (const json& p : s["points"]) {
    const int64_t id = p["run_id"];
    // Every episode once, in order: nothing lost while the server was down, nothing twice.
    const std::vector<json> eps = Episodes(id);
    ASSERT_FALSE(eps.empty());
    for (size_t k = 0; k < eps.size(); ++k) EXPECT_EQ(eps[k]["episode"], k + 1) << "run " << id;
    // The run's stream replayed from the start holds the same episodes, with gapless seqs.
    server::wstest::TestWsClient ws(server_->ws_port());
    ASSERT_TRUE(ws.Connect("/ws?topics=run:" + std::to_string(id) + "&since=0").ok);
    int64_t last_seq = 0;
    size_t episodes = 0;
    while (std::optional<json> m = ws.ReadJson(std::chrono::milliseconds(1500))) {
      if ((*m)["topic"] != "run:" + std::to_string(id)) continue;
      EXPECT_EQ((*m)["seq"].get<int64_t>(), last_seq + 1);
      last_seq = (*m)["seq"];
      if ((*m)["type"] == "episode") ++episodes;
    }
    EXPECT_EQ(episodes, eps.size()) << "run " << id << ", stream ended at seq " << last_seq;
  }
}

TEST_F(SlurmE2eTest, AWrongTokenIsRefusedAndStoresNothing) {
  const auto [job, run] = LaunchSlurmTraining(1000000);
  ASSERT_TRUE(WaitEpisodes(run, 1)) << RunOf(run).dump();
  const std::string path = "/api/v1/jobs/" + std::to_string(job) + "/lines";
  const std::string forged =
      R"({"first": 0, "lines": ["{\"type\":\"episode\",\"episode\":999,\"frames\":1}"]})";
  for (const httplib::Headers& h :
       {httplib::Headers{}, httplib::Headers{{"Authorization", "Bearer wrong"}},
        httplib::Headers{{"Authorization", "Bearer "}}}) {
    const Reply r = Call(*client_, "POST", path, forged, h);
    EXPECT_EQ(r.status, 401) << r.text;
  }
  for (const json& e : Episodes(run)) EXPECT_NE(e["episode"], 999);
  const Reply cancel =
      Call(*client_, "POST", "/api/v1/jobs/" + std::to_string(job) + "/cancel", "{}");
  EXPECT_EQ(cancel.status, 202) << cancel.text;
  EXPECT_EQ(WaitJob(job, 60)["status"], "cancelled");
}

}  // namespace
