// The server end to end: a real `artiqn serve` process on ephemeral loopback ports, a real HTTP
// client, a real SQLite file, real job child processes.
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "tests/server/e2e/e2e_util.h"
#include "tests/server/e2e/server_process.h"
#include "tests/server/ws/ws_test_client.h"
#include "tests/testutil/process.h"
#include "tests/testutil/wait_until.h"

namespace e2e {
namespace {

using nlohmann::json;

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(MakeTempDir("artiqn_e2e"));
    ASSERT_TRUE(server_->Start()) << "server did not start; see " << server_->data_dir();
    client_ = server_->Client();
  }
  int64_t RunCount() {
    return Call(*client_, "GET", "/api/v1/runs?limit=500").body.value("total", int64_t{-1});
  }
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<httplib::Client> client_;
};

TEST_F(ServerTest, HealthOpenApiAndDashboard) {
  Reply h = Call(*client_, "GET", "/api/v1/health");
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(h.body["status"], "ok");
  EXPECT_EQ(h.body["ws_port"], server_->ws_port());
  Reply o = Call(*client_, "GET", "/api/v1/openapi.json");
  EXPECT_EQ(o.status, 200);
  EXPECT_EQ(o.body["openapi"], "3.0.3");
  EXPECT_TRUE(o.body["paths"].contains("/api/v1/jobs"));
  httplib::Result page = client_->Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<html"), std::string::npos);
  // The source tree's web/ after scripts/setup: uPlot is served, the browser tests' driver and
  // the package files beside the dashboard are not.
  for (const auto& [path, status] :
       std::vector<std::pair<std::string, int>>{{"/node_modules/uplot/dist/uPlot.esm.js", 200},
                                                {"/css/app.css", 200},
                                                {"/node_modules/playwright-core/package.json", 404},
                                                {"/package.json", 404}}) {
    httplib::Result r = client_->Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, status) << path;
  }
  Reply m = Call(*client_, "GET", "/api/v1/metrics");
  EXPECT_EQ(m.status, 200);
  EXPECT_NE(m.text.find("artiqn_jobs{state=\"running\"}"), std::string::npos);
  EXPECT_NE(m.text.find("artiqn_http_request_duration_seconds_bucket"), std::string::npos);
}

struct BadCase {
  std::string method, path, body;
  int status;
  std::string field;  // expected error.field ("" = don't check)
};

TEST_F(ServerTest, BadInputGetsTheRightCodeAndChangesNothing) {
  const int64_t before = RunCount();
  const std::vector<BadCase> cases = {
      {"POST", "/api/v1/jobs", "{", 400, "body"},
      {"POST", "/api/v1/jobs", "[1, 2]", 400, "body"},
      {"POST", "/api/v1/jobs", R"({"kind": 5})", 400, "kind"},
      {"POST", "/api/v1/jobs", R"({"kind": "dance"})", 400, "kind"},
      {"POST", "/api/v1/jobs", R"({"config": {}})", 400, "kind"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "colour": 1})", 400, "colour"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "name": 7})", 400, "name"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "config": []})", 400, "config"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "config": {"frames": -5}})", 400,
       "config.frames"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "config": {"frames": 1e15}})", 400,
       "config.frames"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "config": {"frames": "many"}})", 400,
       "config.frames"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "config": {"gamma": NaN}})", 400, "body"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "config": {"seed": -1}})", 400, "config.seed"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "config": {"preset": "fast"}})", 400,
       "config.preset"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "config": {"env": {"dt_s": 0}}})", 400,
       "config.env.dt_s"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "config": {"lr": 0.1}})", 400, "config.lr"},
      // Slurm's: refused on a server started without --executor-config, and never for flights.
      {"POST", "/api/v1/jobs", R"({"kind": "train", "executor": "slurm", "config": {}})", 400,
       "executor"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "executor": "cloud", "config": {}})", 400,
       "executor"},
      {"POST", "/api/v1/jobs", R"({"kind": "train", "resources": {"cpus": 2}, "config": {}})", 400,
       "resources"},
      {"POST", "/api/v1/jobs",
       R"({"kind": "flight", "executor": "slurm", "config": {"model": "models/iqn-s1.model"}})",
       400, "executor"},
      {"POST", "/api/v1/jobs/999999/lines", R"({"first": 0, "lines": []})", 404, ""},
      {"POST", "/api/v1/jobs", R"({"kind": "eval", "config": {}})", 400, "config.iqn"},
      {"POST", "/api/v1/jobs", R"({"kind": "eval", "config": {"iqn": "../../etc/passwd"}})", 400,
       "config.iqn"},
      {"POST", "/api/v1/jobs", R"({"kind": "eval", "config": {"iqn": "models/../x.model"}})", 400,
       "config.iqn"},
      {"POST", "/api/v1/jobs", R"({"kind": "eval", "config": {"iqn": 424242}})", 400, "config.iqn"},
      {"POST", "/api/v1/jobs", R"({"kind": "eval", "config": {"iqn": "models/none.model"}})", 400,
       "config.iqn"},
      {"POST", "/api/v1/jobs", R"({"kind": "eval", "config": {"iqn": 1, "n_obs": [2, "x"]}})", 400,
       "config.n_obs[1]"},
      {"POST", "/api/v1/jobs", R"({"kind": "eval", "config": {"iqn": 1, "episodes": 0}})", 400,
       "config.episodes"},
      {"POST", "/api/v1/jobs",
       R"({"kind": "eval", "config": {"iqn": 1, "thresholds": [{"agent": "ART-IQN"}]}})", 400,
       "config.thresholds[0].metric"},
      {"POST", "/api/v1/jobs", R"({"kind": "flight", "config": {}})", 400, "config.model"},
      // A model of the wrong kind is refused at launch, naming the slot.
      {"POST", "/api/v1/jobs", R"({"kind": "eval", "config": {"iqn": "models/dqn-s1.model"}})", 400,
       "config.iqn"},
      {"POST", "/api/v1/jobs",
       R"({"kind": "eval", "config": {"iqn": "models/iqn-s1.model", "dqn": "models/iqn-s2.model"}})",
       400, "config.dqn"},
      {"POST", "/api/v1/jobs", R"({"kind": "flight", "config": {"model": "models/dqn-s1.model"}})",
       400, "config.model"},
      {"POST", "/api/v1/jobs", R"({"kind": "eval", "config": {"iqn": 1, "trace_quantiles": true}})",
       400, "config.trace_quantiles"},
      {"POST", "/api/v1/jobs", R"({"kind": "flight", "config": {"model": 1, "drone": "tcp://x"}})",
       400, "config.drone"},
      {"POST", "/api/v1/jobs", R"({"kind": "flight", "config": {"model": 1, "scenario": "moon"}})",
       400, "config.scenario"},
      {"POST", "/api/v1/jobs", R"({"kind": "flight", "config": {"model": 1, "alpha": 0}})", 400,
       "config.alpha"},
      {"POST", "/api/v1/jobs",
       R"({"kind": "flight", "config": {"model": 1, "sim": {"latency_s": -1}}})", 400,
       "config.sim.latency_s"},
      {"GET", "/api/v1/runs/abc", "", 404, ""},
      {"GET", "/api/v1/runs/999999", "", 404, ""},
      {"GET", "/api/v1/runs?limit=0", "", 400, "limit"},
      {"GET", "/api/v1/runs?limit=abc", "", 400, "limit"},
      {"GET", "/api/v1/runs?kind=boat", "", 400, "kind"},
      {"GET", "/api/v1/runs?status=done", "", 400, "status"},
      {"GET", "/api/v1/jobs/1?wait=-1", "", 400, "wait"},
      {"GET", "/api/v1/jobs/999999", "", 404, ""},
      {"POST", "/api/v1/jobs/999999/cancel", "", 404, ""},
      {"POST", "/api/v1/jobs/999999/command", R"({"op": "dance"})", 400, "op"},
      {"DELETE", "/api/v1/runs/999999", "", 404, ""},
      {"POST", "/api/v1/runs/999999/resume", "", 404, ""},
      {"GET", "/api/v1/compare?runs=1,x", "", 400, "runs"},
      {"GET", "/api/v1/compare", "", 400, "runs"},
      {"GET", "/api/v1/nothing-here", "", 404, ""},
  };
  for (const BadCase& bc : cases) {
    Reply r = Call(*client_, bc.method, bc.path, bc.body);
    EXPECT_EQ(r.status, bc.status)
        << bc.method << " " << bc.path << " " << bc.body << " -> " << r.text;
    ASSERT_TRUE(r.body.is_object() && r.body.contains("error")) << bc.path << " -> " << r.text;
    EXPECT_FALSE(r.body["error"]["message"].get<std::string>().empty());
    if (!bc.field.empty()) {
      EXPECT_EQ(r.body["error"]["field"], bc.field) << bc.path << " " << bc.body;
    }
    const std::string message = r.body["error"]["message"].get<std::string>();
    if (bc.body.find("models/dqn-s1") != std::string::npos) {
      EXPECT_NE(message.find("is a DQN model"), std::string::npos) << message;
    }
    if (bc.body.find("models/iqn-s2") != std::string::npos) {
      EXPECT_NE(message.find("is an IQN model"), std::string::npos) << message;
    }
    // A refused launch never shows a path on the server.
    if (bc.path == "/api/v1/jobs") {
      EXPECT_FALSE(std::regex_search(message, std::regex(R"((^|[\s(:"])/[A-Za-z])"))) << message;
    }
  }
  // A 10 MB body is refused before it is parsed.
  Reply big = Call(*client_, "POST", "/api/v1/jobs", std::string(10 << 20, 'x'));
  EXPECT_EQ(big.status, 413);
  // Path traversal in static paths never reaches outside web/.
  for (const char* path :
       {"/../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/..%2f..%2fetc%2fpasswd"}) {
    httplib::Result r = client_->Get(path);
    if (r) {
      EXPECT_NE(r->status, 200) << path;
      EXPECT_EQ(r->body.find("root:"), std::string::npos) << path;
    }
  }
  EXPECT_EQ(RunCount(), before);
  EXPECT_EQ(Call(*client_, "GET", "/api/v1/health").status, 200);
}

TEST_F(ServerTest, SqlMetacharactersInNamesAreJustText) {
  const std::string name = R"(x'; DROP TABLE runs; -- %_\)";
  Reply created = Call(*client_, "POST", "/api/v1/jobs",
                       json{{"kind", "train"},
                            {"name", name},
                            {"config", json::parse(std::string(kTinyTrain) + ", \"frames\": 50}")}}
                           .dump());
  ASSERT_EQ(created.status, 201) << created.text;
  WaitJob(*client_, created.body["id"]);
  Reply found = Call(*client_, "GET", "/api/v1/runs?name=" + UrlEncode("DROP TABLE"));
  ASSERT_EQ(found.status, 200);
  ASSERT_EQ(found.body["total"], 1);
  EXPECT_EQ(found.body["runs"][0]["name"], name);
  Reply pct = Call(*client_, "GET", "/api/v1/runs?name=" + UrlEncode("%"));
  EXPECT_EQ(pct.body["total"], 1);  // '%' matched literally, not as a wildcard for everything
  EXPECT_EQ(RunCount(), 1);
}

TEST_F(ServerTest, TrainThenEvaluateThenReport) {
  Reply created = Call(*client_, "POST", "/api/v1/jobs", TrainBody("e2e-train", 600));
  ASSERT_EQ(created.status, 201) << created.text;
  EXPECT_EQ(created.body["status"], "queued");
  const int64_t job = created.body["id"], run = created.body["run_id"];
  server::wstest::TestWsClient live(server_->ws_port());
  ASSERT_TRUE(live.Connect("/ws?topics=run:" + std::to_string(run) + ",jobs&since=0").ok);
  const json done = WaitJob(*client_, job);
  ASSERT_EQ(done["status"], "succeeded") << done.dump();

  // The WebSocket saw the run's events in order, without gaps, from "started" to "done", and
  // the job's status changes on the jobs topic.
  std::vector<json> run_messages;
  bool job_succeeded = false;
  while (std::optional<json> m = live.ReadJson(std::chrono::milliseconds(3000))) {
    if ((*m)["topic"] == "jobs") {
      job_succeeded |= (*m)["type"] == "succeeded" && (*m)["data"]["job_id"] == job;
      continue;
    }
    run_messages.push_back(*m);
    if ((*m)["type"] == "done" && job_succeeded) break;
  }
  ASSERT_FALSE(run_messages.empty());
  EXPECT_TRUE(job_succeeded);
  int ws_episodes = 0;
  for (size_t i = 0; i < run_messages.size(); ++i) {
    EXPECT_EQ(run_messages[i]["seq"], static_cast<int64_t>(i) + 1);
    EXPECT_EQ(run_messages[i]["topic"], "run:" + std::to_string(run));
    ws_episodes += run_messages[i]["type"] == "episode" ? 1 : 0;
  }
  EXPECT_EQ(run_messages.front()["type"], "started");
  EXPECT_EQ(run_messages.back()["type"], "done");
  for (const char* key : {"episode", "return", "outcome", "steps", "alpha", "epsilon", "loss",
                          "stage", "frames_per_s"})
    EXPECT_TRUE(run_messages[1]["data"].contains(key) || run_messages[2]["data"].contains(key))
        << key;

  Reply r = Call(*client_, "GET", "/api/v1/runs/" + std::to_string(run));
  EXPECT_EQ(r.body["status"], "succeeded");
  EXPECT_DOUBLE_EQ(r.body["progress"].get<double>(), 1.0);
  EXPECT_EQ(r.body["config"]["frames"], 600);
  Reply eps = Call(*client_, "GET", "/api/v1/runs/" + std::to_string(run) + "/episodes");
  ASSERT_GT(eps.body["episodes"].size(), 0u);
  EXPECT_EQ(eps.body["episodes"].size(), static_cast<size_t>(ws_episodes));
  Reply metrics =
      Call(*client_, "GET",
           "/api/v1/runs/" + std::to_string(run) + "/metrics?keys=return,epsilon&max_points=10");
  ASSERT_EQ(metrics.status, 200) << metrics.text;
  EXPECT_LE(metrics.body["series"]["return"]["values"].size(), 10u);
  EXPECT_GT(metrics.body["series"]["epsilon"]["values"].size(), 0u);
  httplib::Result model = client_->Get(("/api/v1/runs/" + std::to_string(run) + "/model").c_str());
  ASSERT_TRUE(model);
  EXPECT_EQ(model->status, 200);
  EXPECT_EQ(model->body.substr(0, 8), "ARTIQNMD");

  // Evaluate the model of that run, with one rule that passes and one that cannot.
  const json eval_body = {
      {"kind", "eval"},
      {"name", "e2e-eval"},
      {"config",
       {{"iqn", run},
        {"n_obs", {2}},
        {"episodes", 3},
        {"seed", 5},
        {"thresholds",
         {{{"agent", "IQN(1.0)"}, {"n_obs", 2}, {"metric", "collision_rate"}, {"max", 1.0}},
          {{"agent", "ART-IQN"}, {"n_obs", 2}, {"metric", "success_rate"}, {"min", 1.01}}}}}}};
  Reply ev = Call(*client_, "POST", "/api/v1/jobs", eval_body.dump());
  ASSERT_EQ(ev.status, 201) << ev.text;
  const json ev_done = WaitJob(*client_, ev.body["id"]);
  ASSERT_EQ(ev_done["status"], "succeeded") << ev_done.dump();
  const int64_t eval_run = ev.body["run_id"];
  Reply report = Call(*client_, "GET", "/api/v1/runs/" + std::to_string(eval_run) + "/report");
  ASSERT_EQ(report.status, 200);
  // 5 fixed alphas, ART-IQN, Oracle and Reactive at one n_obs, each with its diagnostics.
  ASSERT_EQ(report.body["eval"].size(), 8u);
  for (const json& row : report.body["eval"]) {
    EXPECT_TRUE(row.contains("detour_share")) << row.dump();
    EXPECT_EQ(row["line_blocked"]["episodes"].get<int>() + row["line_free"]["episodes"].get<int>(),
              3);
  }
  ASSERT_EQ(report.body["thresholds"].size(), 2u);
  EXPECT_EQ(report.body["thresholds"][0]["pass"], true);
  EXPECT_EQ(report.body["thresholds"][1]["pass"], false);
  EXPECT_EQ(report.body["pass"], false);
  Reply eval_eps = Call(*client_, "GET", "/api/v1/runs/" + std::to_string(eval_run) + "/episodes");
  ASSERT_EQ(eval_eps.body["episodes"].size(), 8u * 3u);  // 8 agents x 3 episodes
  const int64_t first = eval_eps.body["episodes"][0]["idx"];
  Reply traj = Call(
      *client_, "GET",
      "/api/v1/runs/" + std::to_string(eval_run) + "/trajectory?episode=" + std::to_string(first));
  ASSERT_EQ(traj.status, 200) << traj.text;
  EXPECT_GT(traj.body["steps"].size(), 0u);
  EXPECT_EQ(traj.body["steps"][0].size(), 7u);  // t, x, y, lasers, action, alpha, rtv
  httplib::Result csv =
      client_->Get(("/api/v1/runs/" + std::to_string(eval_run) + "/export?format=csv").c_str());
  ASSERT_TRUE(csv);
  EXPECT_EQ(csv->status, 200);
  // Flat: intervals as _lo / _hi columns, one row per agent and n_obs, in Table II's order.
  EXPECT_EQ(csv->body.rfind("run_id,run_name,agent,n_obs,episodes,return_mean,return_sd,"
                            "return_ci_lo,return_ci_hi,success_rate,success_ci_lo,",
                            0),
            0u)
      << csv->body.substr(0, 120);
  EXPECT_EQ(csv->body.find('['), std::string::npos) << "no JSON arrays in cells";
  std::istringstream lines(csv->body);
  std::string line;
  std::vector<std::string> agents;
  std::getline(lines, line);
  while (std::getline(lines, line)) {
    const size_t a = line.find(',', line.find(',') + 1);  // after run_id and run_name
    agents.push_back(line.substr(a + 1, line.find(',', a + 1) - a - 1));
  }
  EXPECT_EQ(agents, (std::vector<std::string>{"IQN(0.1)", "IQN(0.25)", "IQN(0.5)", "IQN(0.75)",
                                              "IQN(1.0)", "ART-IQN", "Oracle", "Reactive"}));
  Reply cmp = Call(*client_, "GET",
                   "/api/v1/compare?runs=" + std::to_string(run) + "," + std::to_string(eval_run));
  ASSERT_EQ(cmp.status, 200);
  EXPECT_EQ(cmp.body["runs"].size(), 2u);
  // A finished run can be deleted; then it is gone.
  const int64_t listed = RunCount();  // the listing is cached: it must notice the delete
  EXPECT_EQ(Call(*client_, "DELETE", "/api/v1/runs/" + std::to_string(eval_run)).status, 200);
  EXPECT_EQ(RunCount(), listed - 1);
  EXPECT_EQ(Call(*client_, "GET", "/api/v1/runs/" + std::to_string(eval_run)).status, 404);
}

TEST_F(ServerTest, CancelStopsAJobWithACheckpointAndItResumes) {
  Reply created = Call(*client_, "POST", "/api/v1/jobs", TrainBody("long", 10000000, 500));
  ASSERT_EQ(created.status, 201);
  const int64_t job = created.body["id"], run = created.body["run_id"];
  PollUntil(*client_, "/api/v1/runs/" + std::to_string(run),
            [](const json& r) { return r.value("progress", 0.0) > 0.0001; });
  Reply cancel = Call(*client_, "POST", "/api/v1/jobs/" + std::to_string(job) + "/cancel");
  EXPECT_EQ(cancel.status, 202) << cancel.text;
  const json done = WaitJob(*client_, job, 60);
  EXPECT_EQ(done["status"], "cancelled") << done.dump();
  EXPECT_EQ(Call(*client_, "POST", "/api/v1/jobs/" + std::to_string(job) + "/cancel").status, 409);
  Reply resumed = Call(*client_, "POST", "/api/v1/runs/" + std::to_string(run) + "/resume");
  ASSERT_EQ(resumed.status, 201) << resumed.text;
  const int64_t job2 = resumed.body["id"];
  PollUntil(*client_, "/api/v1/jobs/" + std::to_string(job2),
            [](const json& j) { return j.value("status", "") == "running"; });
  EXPECT_EQ(Call(*client_, "POST", "/api/v1/jobs/" + std::to_string(job2) + "/cancel").status, 202);
  EXPECT_EQ(WaitJob(*client_, job2, 60)["status"], "cancelled");
}

TEST_F(ServerTest, AJobKilledFromOutsideFailsAndTheServerCarriesOn) {
  Reply created = Call(*client_, "POST", "/api/v1/jobs", TrainBody("victim", 10000000, 100000));
  ASSERT_EQ(created.status, 201);
  const int64_t job = created.body["id"];
  const json running = PollUntil(*client_, "/api/v1/jobs/" + std::to_string(job),
                                 [](const json& j) { return j["pid"].is_number(); });
  ASSERT_TRUE(running["pid"].is_number()) << running.dump();
  kill(running["pid"].get<int>(), SIGKILL);
  const json done = WaitJob(*client_, job, 60);
  EXPECT_EQ(done["status"], "failed");
  EXPECT_NE(done["error"].get<std::string>().find("signal 9"), std::string::npos) << done.dump();
  EXPECT_EQ(Call(*client_, "GET", "/api/v1/health").status, 200);
  // And the next job runs normally.
  Reply next = Call(*client_, "POST", "/api/v1/jobs", TrainBody("after", 100));
  EXPECT_EQ(WaitJob(*client_, next.body["id"])["status"], "succeeded");
}

TEST(ServerRestart, AServerKilledMidJobMarksItInterruptedAndResumeContinues) {
  const std::string dir = MakeTempDir("artiqn_restart");
  int64_t run = 0;
  pid_t job_pid = 0;
  {
    ServerProcess first(dir);
    ASSERT_TRUE(first.Start());
    auto c = first.Client();
    Reply created = Call(*c, "POST", "/api/v1/jobs", TrainBody("crash", 10000000, 300));
    ASSERT_EQ(created.status, 201);
    run = created.body["run_id"];
    // Wait for a checkpoint to be stored (progress events past 2 checkpoints).
    PollUntil(*c, "/api/v1/runs/" + std::to_string(run),
              [](const json& r) { return r["summary"].value("frames", 0) > 700; });
    const json job = Call(*c, "GET", "/api/v1/jobs/" + created.body["id"].dump()).body;
    ASSERT_TRUE(job["pid"].is_number()) << job.dump();
    job_pid = job["pid"];
    first.Stop(SIGKILL);
  }
  // The orphaned job dies on EPIPE at its next event line.
  ASSERT_GE(testutil::WaitUntil([&] { return testutil::ProcessGone(job_pid); }, 30.0, 20), 0.0)
      << "the orphaned job " << job_pid << " still runs";
  ServerProcess second(dir);
  ASSERT_TRUE(second.Start());
  auto c = second.Client();
  Reply r = Call(*c, "GET", "/api/v1/runs/" + std::to_string(run));
  ASSERT_EQ(r.status, 200) << r.text;
  EXPECT_EQ(r.body["status"], "interrupted");
  Reply resumed = Call(*c, "POST", "/api/v1/runs/" + std::to_string(run) + "/resume");
  ASSERT_EQ(resumed.status, 201) << resumed.text;
  // The resumed job continues from the last stored checkpoint (>= 600 frames: the first job had
  // passed 700), not from zero: its first episode ends past frame 600. The run's stream shows
  // both jobs, one after the other ("started" twice).
  server::wstest::TestWsClient live(second.ws_port());
  ASSERT_TRUE(live.Connect("/ws?topics=run:" + std::to_string(run) + "&since=0").ok);
  int started = 0;
  int64_t first_resumed_frames = -1;
  while (std::optional<json> m = live.ReadJson(std::chrono::milliseconds(20000))) {
    if ((*m)["type"] == "started") ++started;
    if (started == 2 && (*m)["type"] == "episode") {
      first_resumed_frames = (*m)["data"]["frames"];
      break;
    }
  }
  EXPECT_EQ(started, 2);
  EXPECT_GT(first_resumed_frames, 600);
  Call(*c, "POST", "/api/v1/jobs/" + std::to_string(resumed.body["id"].get<int64_t>()) + "/cancel");
  WaitJob(*c, resumed.body["id"], 60);
}

TEST(ServerToken, BeyondLoopbackNeedsATokenAndMutationsCheckIt) {
  const std::string dir = MakeTempDir("artiqn_token");
  // Refused at start: a public address without a token.
  const std::string cmd = std::string(ARTIQN_BINARY) +
                          " serve --host 0.0.0.0 --port 0 --ws-port 0 --data " + dir +
                          " 2>/dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 2);
  ServerProcess s(dir, {"--token", "s3cret"});
  ASSERT_TRUE(s.Start());
  auto c = s.Client();
  EXPECT_EQ(Call(*c, "POST", "/api/v1/jobs", TrainBody("t", 50)).status, 401);
  EXPECT_EQ(Call(*c, "GET", "/api/v1/runs").status, 200);  // reads stay open on loopback
  Reply ok =
      Call(*c, "POST", "/api/v1/jobs", TrainBody("t", 50), {{"Authorization", "Bearer s3cret"}});
  EXPECT_EQ(ok.status, 201) << ok.text;
}

// `artiqn sweep` against a real server with real run-job children: a two-seed sweep of tiny
// trainings is followed to its end (exit 0, both runs succeeded, each with its seed), a refused
// one exits 2 naming the field and queues nothing.
TEST(SweepCommand, FollowsASweepToItsEndAndRefusesABadGrid) {
  const std::string dir = MakeTempDir("artiqn_sweep");
  ServerProcess s(dir, {"--token", "s3cret"});
  ASSERT_TRUE(s.Start());
  const std::string server = " --server http://127.0.0.1:" + std::to_string(s.http_port());
  const std::string good = dir + "/good.json", bad = dir + "/bad.json";
  std::ofstream(good) << R"({"kind": "train", "name": "two", "base": )" << kTinyTrain
                      << R"(, "frames": 60}, "grid": {"seed": [5, 6]}})";
  std::ofstream(bad) << R"({"kind": "train", "grid": {"seed": [5, -6]}})";
  const std::string bin = std::string(ARTIQN_BINARY) + " sweep --token s3cret --poll-s 0.1";
  const std::string out = dir + "/out.json", err = dir + "/err.txt";
  int status =
      std::system((bin + server + " --file " + good + " --wait >" + out + " 2>" + err).c_str());
  ASSERT_EQ(WEXITSTATUS(status), 0) << testutil::ReadFile(err);
  const json ended = json::parse(testutil::ReadFile(out));
  EXPECT_EQ(ended["status"], "succeeded");
  ASSERT_EQ(ended["points"].size(), 2u);
  auto c = s.Client();
  for (const json& p : ended["points"]) {
    EXPECT_EQ(p["status"], "succeeded");
    Reply run = Call(*c, "GET", "/api/v1/runs/" + std::to_string(p["run_id"].get<int64_t>()));
    EXPECT_EQ(run.body["config"]["seed"], p["values"]["seed"]) << run.text;
  }
  status = std::system((bin + server + " --file " + bad + " >" + out + " 2>" + err).c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(testutil::ReadFile(err).find("grid.seed[1]"), std::string::npos)
      << testutil::ReadFile(err);
  EXPECT_EQ(Call(*c, "GET", "/api/v1/sweeps").body["sweeps"].size(), 1u);
  // Without the token the server refuses, and the command says so.
  status = std::system((std::string(ARTIQN_BINARY) + " sweep" + server + " --file " + good + " >" +
                        out + " 2>" + err)
                           .c_str());
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_NE(testutil::ReadFile(err).find("401"), std::string::npos) << testutil::ReadFile(err);
}

}  // namespace
}  // namespace e2e
