// The routes of remote jobs through the route table, with a stand-in Slurm (shell scripts:
// sbatch keeps the batch script, squeue reads the job's state from a file): a job's lines are
// taken only with its own token and once each, an upload is kept only when its size and SHA-256
// match, and the job ends when Slurm and its last batch say so. The real cluster is in
// tests/slurm/slurm_e2e_test.cc.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/app/server_app.h"
#include "server/jobs/job_token.h"
#include "tests/server/app/route_call.h"
#include "tests/server/jobs/job_test_util.h"
#include "tests/testutil/read_file.h"
#include "tests/testutil/status_asserts.h"
#include "tests/testutil/temp_dir.h"

namespace server {
namespace {

using nlohmann::json;

class RemoteJobRoutesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string bin = dir_.path() + "/slurm";
    std::filesystem::create_directories(bin);
    testing_util::WriteScript(bin, "sbatch", "cat > " + bin + "/script; echo 41");
    testing_util::WriteScript(bin, "squeue", "echo \"41|$(cat " + bin + "/state)|None\"");
    testing_util::WriteScript(
        bin, "scontrol",
        "echo \"JobId=41 JobState=$(cat " + bin + "/state) Reason=None ExitCode=0:0\"");
    testing_util::WriteScript(bin, "scancel", "echo CANCELLED > " + bin + "/state");
    SetState("PENDING");
    std::ofstream(dir_.path() + "/executor.json")
        << R"({"slurm": {"bin_dir": ")" << bin
        << R"(", "server_url": "http://127.0.0.1:1", "poll_s": 0.05}})";
    ServerOptions o;
    o.data_dir = dir_.path() + "/data";
    o.migrations_dir = std::string(ARTIQN_SOURCE_DIR) + "/migrations";
    o.models_dir = std::string(ARTIQN_SOURCE_DIR) + "/models";
    o.executor_config = dir_.path() + "/executor.json";
    o.token = "admin-token";
    o.cancel_grace_s = 0.5;
    app_ = std::make_unique<ServerApp>(o);
    ASSERT_OK(app_->Open());
    routes_ = ApiRoutes(app_.get());
    const json launched = Call("POST", "/api/v1/jobs",
                               {{"kind", "train"},
                                {"executor", "slurm"},
                                {"resources", {{"cpus", 2}}},
                                {"config", {{"frames", 500}}}});
    ASSERT_EQ(last_status_, 201) << launched.dump();
    job_ = launched["id"];
    run_ = launched["run_id"];
    const std::string script = testutil::ReadFile(bin + "/script");
    const size_t at = script.find("ARTIQN_JOB_TOKEN='") + 18;
    token_ = script.substr(at, script.find('\'', at) - at);
    ASSERT_EQ(token_.size(), 64u) << script;
  }
  void TearDown() override {
    if (app_) app_->Stop();
  }

  void SetState(const std::string& state) {
    std::ofstream(dir_.path() + "/slurm/state") << state << "\n";
  }
  json Call(const std::string& method, const std::string& target, const json& body = nullptr,
            const std::string& bearer = "") {
    std::map<std::string, std::string> headers;
    if (!bearer.empty()) headers["authorization"] = "Bearer " + bearer;
    HttpResponse res =
        testutil::CallRoute(routes_, method, target, body.is_null() ? "" : body.dump(), headers);
    last_status_ = res.status;
    last_body_ = res.body;
    return json::parse(res.body, nullptr, false);
  }
  json Lines(int64_t first, const std::vector<json>& events, const std::string& bearer) {
    json lines = json::array();
    for (const json& e : events) lines.push_back(e.dump());
    return Call("POST", "/api/v1/jobs/" + std::to_string(job_) + "/lines",
                {{"first", first}, {"lines", lines}}, bearer);
  }
  static json Episode(int n) {
    return {{"type", "episode"},  {"episode", n},         {"frames", 100 * n},
            {"return", -1.5 * n}, {"outcome", "timeout"}, {"steps", 100}};
  }
  std::vector<int> StoredEpisodes() {
    const json eps = Call("GET", "/api/v1/runs/" + std::to_string(run_) + "/episodes?limit=100");
    std::vector<int> out;
    for (const json& e : eps["episodes"]) out.push_back(e["episode"]);
    return out;
  }

  testutil::TempDir dir_{"artiqn_remote_routes"};
  std::unique_ptr<ServerApp> app_;
  std::vector<Route> routes_;
  int last_status_ = 0;
  std::string last_body_;
  int64_t job_ = 0, run_ = 0;
  std::string token_;
};

TEST_F(RemoteJobRoutesTest, OnlyTheJobsOwnTokenIsTaken) {
  EXPECT_EQ(Call("GET", "/api/v1/jobs/" + std::to_string(job_))["slurm_job_id"], "41");
  const json run = Call("GET", "/api/v1/runs/" + std::to_string(run_));
  EXPECT_EQ(run["executor"], "slurm");
  EXPECT_EQ(run["slurm_job_id"], "41");
  EXPECT_EQ(run["job_id"], job_);
  for (const std::string& bearer :
       {std::string(), std::string("wrong"), std::string("admin-token"), token_ + "x"}) {
    Lines(0, {Episode(1)}, bearer);
    EXPECT_EQ(last_status_, 401) << "bearer '" << bearer << "': " << last_body_;
  }
  EXPECT_TRUE(StoredEpisodes().empty());
  Call("GET", "/api/v1/jobs/" + std::to_string(job_) + "/inputs/iqn.model", nullptr, "wrong");
  EXPECT_EQ(last_status_, 401);
  Lines(0, {Episode(1)}, token_);
  EXPECT_EQ(last_status_, 200) << last_body_;
  EXPECT_EQ(StoredEpisodes(), std::vector<int>{1});
}

TEST_F(RemoteJobRoutesTest, ABatchSentTwiceIsStoredOnceAndAGapIsRefused) {
  EXPECT_EQ(Lines(0, {Episode(1), Episode(2)}, token_)["lines_received"], 2);
  // The answer was lost: the relay sends lines 0..2 again, with one new.
  EXPECT_EQ(Lines(0, {Episode(1), Episode(2), Episode(3)}, token_)["lines_received"], 3);
  EXPECT_EQ(StoredEpisodes(), (std::vector<int>{1, 2, 3}));
  Lines(5, {Episode(6)}, token_);
  EXPECT_EQ(last_status_, 409) << last_body_;
  EXPECT_NE(last_body_.find("send from line 3"), std::string::npos) << last_body_;
  EXPECT_EQ(app_->store()->GetJob(job_)->lines_received, 3) << "the count is stored";
  for (const json& bad : {json{{"lines", json::array()}}, json{{"first", -1}},
                          json{{"first", 0}, {"lines", {1}}}, json{{"first", 0}, {"more", 1}}}) {
    Call("POST", "/api/v1/jobs/" + std::to_string(job_) + "/lines", bad, token_);
    EXPECT_EQ(last_status_, 400) << bad.dump();
  }
}

TEST_F(RemoteJobRoutesTest, AnUploadIsKeptOnlyWhenItsSizeAndChecksumMatch) {
  const std::string path = "/api/v1/jobs/" + std::to_string(job_) + "/uploads/";
  auto put = [&](const std::string& name, int64_t offset, const std::string& bytes) {
    HttpResponse res =
        testutil::CallRoute(routes_, "PUT", path + name + "?offset=" + std::to_string(offset),
                            bytes, {{"authorization", "Bearer " + token_}});
    last_status_ = res.status;
    return json::parse(res.body, nullptr, false);
  };
  const std::string ckpt(3000, 'c');
  EXPECT_EQ(put("l0-ckpt", 0, ckpt.substr(0, 1000))["size"], 1000);
  EXPECT_EQ(put("l0-ckpt", 0, ckpt.substr(0, 1000))["size"], 1000) << "409 says where it stands";
  EXPECT_EQ(last_status_, 409);
  EXPECT_EQ(put("l0-ckpt", 1000, ckpt.substr(1000))["size"], 3000);
  put("..hidden", 0, "x");  // (a slash never reaches the route: 404)
  EXPECT_EQ(last_status_, 400);
  // A wrong checksum: no checkpoint (the run's events get a warning).
  Lines(0,
        {{{"type", "checkpoint"},
          {"frames", 100},
          {"upload", "l0-ckpt"},
          {"size", 3000},
          {"sha256", Sha256Hex(std::string(3000, 'd'))}}},
        token_);
  ASSERT_EQ(last_status_, 200);
  int64_t frames = 0;
  EXPECT_FALSE(app_->store()->LatestCheckpoint(run_, &frames).ok());
  // The right one is kept, and the upload is gone from the server's folder.
  put("l1-ckpt", 0, ckpt);
  Lines(1,
        {{{"type", "checkpoint"},
          {"frames", 200},
          {"upload", "l1-ckpt"},
          {"size", 3000},
          {"sha256", Sha256Hex(ckpt)}}},
        token_);
  engine::StatusOr<std::vector<uint8_t>> kept = app_->store()->LatestCheckpoint(run_, &frames);
  ASSERT_OK(kept.status());
  EXPECT_EQ(frames, 200);
  EXPECT_EQ(std::string(kept->begin(), kept->end()), ckpt);
  const json files = Call("GET", "/api/v1/runs/" + std::to_string(run_) + "/artefacts");
  EXPECT_EQ(files["checkpoint"]["sha256"], Sha256Hex(ckpt));
}

TEST_F(RemoteJobRoutesTest, TheJobEndsWhenSlurmAndItsLastBatchSaySo) {
  SetState("RUNNING");
  ASSERT_TRUE(
      testing_util::PollUntil([&] { return app_->store()->GetJob(job_)->status == "running"; }, 5));
  SetState("COMPLETED");
  Call("POST", "/api/v1/jobs/" + std::to_string(job_) + "/lines",
       {{"first", 0}, {"lines", {Episode(1).dump()}}, {"exit", {{"code", 0}, {"error", ""}}}},
       token_);
  ASSERT_EQ(last_status_, 200) << last_body_;
  ASSERT_TRUE(app_->WaitJob(job_, 10.0));
  EXPECT_EQ(app_->store()->GetRun(run_)->status, "succeeded");
  // An ended job's token opens nothing any more.
  Lines(1, {Episode(2)}, token_);
  EXPECT_EQ(last_status_, 409);
}

TEST_F(RemoteJobRoutesTest, AJobSbatchRefusesIsAFailedRunWithSbatchsWords) {
  testing_util::WriteScript(dir_.path() + "/slurm", "sbatch",
                            "echo 'sbatch: error: invalid partition specified: gpu' >&2; exit 1");
  const json refused =
      Call("POST", "/api/v1/jobs",
           {{"kind", "train"}, {"executor", "slurm"}, {"config", {{"frames", 5}}}});
  EXPECT_EQ(last_status_, 409) << last_body_;
  EXPECT_NE(last_body_.find("invalid partition specified: gpu"), std::string::npos) << last_body_;
  const json runs = Call("GET", "/api/v1/runs?status=failed");
  ASSERT_EQ(runs["runs"].size(), 1u) << runs.dump();
  EXPECT_NE(runs["runs"][0]["error"].get<std::string>().find("invalid partition"),
            std::string::npos);
}

}  // namespace
}  // namespace server
