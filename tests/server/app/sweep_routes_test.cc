// The /sweeps routes through the route table, with a shell script posing as `artiqn run-job`:
// a sweep becomes one stored run per grid point, refused grids store nothing, and a cancel
// reaches every job of the sweep.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/app/server_app.h"
#include "tests/server/app/route_call.h"
#include "tests/server/jobs/job_test_util.h"
#include "tests/testutil/status_asserts.h"
#include "tests/testutil/temp_dir.h"

namespace server {
namespace {

using nlohmann::json;

class SweepRoutesTest : public ::testing::Test {
 protected:
  // A server whose jobs run `child_body` (sh), at most max_points per sweep.
  void Open(const std::string& child_body, int max_points = 64) {
    const std::string script = testing_util::WriteScript(dir_.path(), "child.sh", child_body);
    ServerOptions o;
    o.data_dir = dir_.path();
    o.migrations_dir = std::string(ARTIQN_SOURCE_DIR) + "/migrations";
    o.models_dir = std::string(ARTIQN_SOURCE_DIR) + "/models";
    o.binary = script;
    o.max_sweep_points = max_points;
    app_ = std::make_unique<ServerApp>(o);
    ASSERT_OK(app_->Open());
    routes_ = ApiRoutes(app_.get());
  }
  void TearDown() override {
    if (app_) app_->Stop();
  }

  json Call(const std::string& method, const std::string& target, const json& body = nullptr) {
    HttpResponse res =
        testutil::CallRoute(routes_, method, target, body.is_null() ? "" : body.dump());
    last_status_ = res.status;
    return json::parse(res.body, nullptr, false);
  }

  // Waits for every job of the sweep's runs to end.
  void WaitForSweep(const json& sweep) {
    for (const json& p : sweep["points"]) {
      engine::StatusOr<JobRecord> job = app_->store()->LatestJob(p["run_id"].get<int64_t>());
      ASSERT_OK(job.status());
      ASSERT_TRUE(app_->WaitJob(job->id, 30.0));
    }
  }

  testutil::TempDir dir_{"artiqn_sweeps"};
  std::unique_ptr<ServerApp> app_;
  std::vector<Route> routes_;
  int last_status_ = 0;
};

const char* kQuickChild =
    R"(echo '{"type": "started", "kind": "train", "pid": 1}'
echo '{"type": "done", "status": "succeeded"}')";

TEST_F(SweepRoutesTest, ASweepIsOneStoredRunPerGridPoint) {
  Open(kQuickChild);
  json sweep = Call("POST", "/api/v1/sweeps",
                    {{"kind", "train"},
                     {"name", "seeds"},
                     {"base", {{"frames", 500}}},
                     {"grid", {{"seed", {1, 2, 3}}, {"far_start", {true, false}}}}});
  ASSERT_EQ(last_status_, 201) << sweep.dump();
  ASSERT_EQ(sweep["points"].size(), 6u);
  WaitForSweep(sweep);
  sweep = Call("GET", "/api/v1/sweeps/" + std::to_string(sweep["id"].get<int64_t>()));
  ASSERT_EQ(last_status_, 200);
  EXPECT_EQ(sweep["status"], "succeeded");
  EXPECT_EQ(sweep["status_counts"], (json{{"succeeded", 6}}));
  for (const json& p : sweep["points"]) {
    engine::StatusOr<RunRecord> run = app_->store()->GetRun(p["run_id"].get<int64_t>());
    ASSERT_OK(run.status());
    const json config = json::parse(run->config_json);
    EXPECT_EQ(config["seed"], p["values"]["seed"]);
    EXPECT_EQ(config["far_start"], p["values"]["far_start"]);
    EXPECT_EQ(config["frames"], 500);
    EXPECT_EQ(p["name"], run->name);
  }
  const json list = Call("GET", "/api/v1/sweeps");
  ASSERT_EQ(list["sweeps"].size(), 1u);
  EXPECT_EQ(list["sweeps"][0]["points_total"], 6);
  EXPECT_FALSE(list["sweeps"][0].contains("points"));
}

TEST_F(SweepRoutesTest, TheSweepCarriesItsAggregateOverSeedsOfSucceededRuns) {
  // Each run reports success_rate seed / 10 and return 10 * seed; seed 3 fails.
  Open(R"(seed=$(grep -o '"seed":[0-9]*' "$3" | head -n 1 | cut -d: -f2)
echo '{"type": "started", "kind": "train", "pid": 1}'
echo "{\"type\": \"episode\", \"episode\": 1, \"frames\": 500, \"return\": $((seed * 10)), \"success_rate\": 0.$seed, \"frames_per_s\": 50}"
[ "$seed" = 3 ] && exit 1
echo '{"type": "done", "status": "succeeded"}')");
  json sweep = Call("POST", "/api/v1/sweeps",
                    {{"kind", "train"},
                     {"base", {{"frames", 500}}},
                     {"grid", {{"seed", {1, 2, 3}}, {"far_start", {true, false}}}}});
  ASSERT_EQ(last_status_, 201) << sweep.dump();
  WaitForSweep(sweep);
  sweep = Call("GET", "/api/v1/sweeps/" + std::to_string(sweep["id"].get<int64_t>()));
  ASSERT_EQ(last_status_, 200);
  EXPECT_EQ(sweep["status_counts"], (json{{"failed", 2}, {"succeeded", 4}}));
  const json& agg = sweep["aggregate"];
  EXPECT_EQ(agg["axes"], json::array({"far_start"}));
  ASSERT_EQ(agg["cells"].size(), 2u) << agg.dump();
  for (const json& cell : agg["cells"]) {
    EXPECT_EQ(cell["run_ids"].size(), 3u);
    EXPECT_EQ(cell["n"], 2);
    EXPECT_EQ(cell["not_succeeded"], 1);
    const json& rate = cell["metrics"]["success_rate"];
    EXPECT_NEAR(rate["mean"].get<double>(), 0.15, 1e-9) << cell.dump();
    // 0.1 and 0.2: sd 0.07071, half-width 12.7062 * 0.05.
    EXPECT_NEAR(rate["hi"].get<double>(), 0.15 + 12.7062 * 0.05, 1e-6);
    EXPECT_NEAR(cell["metrics"]["return"]["mean"].get<double>(), 15.0, 1e-9);
    EXPECT_DOUBLE_EQ(cell["metrics"]["frames_per_s"]["mean"].get<double>(), 50.0);
    for (const json& id : cell["succeeded_run_ids"]) {
      const json run = Call("GET", "/api/v1/runs/" + std::to_string(id.get<int64_t>()));
      EXPECT_EQ(run["status"], "succeeded");
      EXPECT_EQ(run["config"]["far_start"], cell["values"]["far_start"]);
    }
  }
  const json list = Call("GET", "/api/v1/sweeps");
  EXPECT_FALSE(list["sweeps"][0].contains("aggregate"));  // the list shows counts only
}

TEST_F(SweepRoutesTest, AnEvaluationSweepAggregatesItsStoredTableRows) {
  // Each run stores one Table II row with success_rate seed / 10.
  Open(R"(seed=$(grep -o '"seed":[0-9]*' "$3" | head -n 1 | cut -d: -f2)
echo '{"type": "started", "kind": "eval", "pid": 1}'
echo "{\"type\": \"eval_row\", \"agent\": \"ART-IQN\", \"n_obs\": 6, \"episodes\": 10, \"success_rate\": 0.$seed}"
echo '{"type": "done", "status": "succeeded"}')");
  json sweep = Call("POST", "/api/v1/sweeps",
                    {{"kind", "eval"},
                     {"base", {{"iqn", "models/lab-iqn-s1.model"}, {"episodes", 10}}},
                     {"grid", {{"seed", {1, 2, 4}}}}});
  ASSERT_EQ(last_status_, 201) << sweep.dump();
  WaitForSweep(sweep);
  sweep = Call("GET", "/api/v1/sweeps/" + std::to_string(sweep["id"].get<int64_t>()));
  const json& agg = sweep["aggregate"];
  ASSERT_EQ(agg["cells"].size(), 1u) << agg.dump();
  const json& cell = agg["cells"][0];
  EXPECT_EQ(cell["values"], json::object());
  EXPECT_EQ(cell["n"], 3);
  ASSERT_EQ(cell["rows"].size(), 1u) << cell.dump();
  EXPECT_EQ(cell["rows"][0]["agent"], "ART-IQN");
  EXPECT_EQ(cell["rows"][0]["n_obs"], 6);
  // 0.1, 0.2, 0.4: mean 7/30, sd 0.15275, half-width 4.3027 * 0.15275 / sqrt(3).
  const json& rate = cell["rows"][0]["metrics"]["success_rate"];
  EXPECT_NEAR(rate["mean"].get<double>(), 7.0 / 30.0, 1e-9);
  EXPECT_NEAR(rate["sd"].get<double>(), 0.152753, 1e-6);
  EXPECT_NEAR(rate["hi"].get<double>() - rate["mean"].get<double>(), 0.379462, 1e-5);
  EXPECT_DOUBLE_EQ(cell["rows"][0]["metrics"]["episodes"]["mean"].get<double>(), 10.0);
}

TEST_F(SweepRoutesTest, ARefusedSweepQueuesNothing) {
  Open(kQuickChild, /*max_points=*/4);
  struct Case {
    json body;
    std::string field;
  };
  const std::vector<Case> cases = {
      {{{"kind", "train"}, {"grid", {{"seed", {1, -1}}}}}, "grid.seed[1]"},
      {{{"kind", "train"}, {"grid", {{"nope", {1}}}}}, "grid.nope"},
      {{{"kind", "train"}, {"grid", {{"seed", {1, 2, 3, 4, 5}}}}}, "grid"},  // over the server's 4
      {{{"kind", "train"}, {"grid", {{"seed", {1}}}}, {"executor", "slurm"}}, "executor"},
      {{{"kind", "eval"}, {"base", {{"iqn", "models/none.model"}}}, {"grid", {{"seed", {1, 2}}}}},
       "base.iqn"},  // a model that does not exist: refused at launch, nothing left behind
      {{{"kind", "eval"},
        {"base", {{"iqn", "models/lab-iqn-s1.model"}, {"scenario", "nowhere"}}},
        {"grid", {{"seed", {1}}}}},
       "base.scenario"},
  };
  for (const Case& c : cases) {
    const json error = Call("POST", "/api/v1/sweeps", c.body);
    EXPECT_EQ(last_status_, 400) << c.body.dump();
    EXPECT_EQ(error["error"]["field"], c.field) << error.dump();
  }
  EXPECT_TRUE(Call("GET", "/api/v1/sweeps")["sweeps"].empty());
  EXPECT_EQ(app_->store()->ListRuns(RunQuery{})->second, 0);
}

TEST_F(SweepRoutesTest, CancelReachesEveryJobAndAFinishedSweepCanBeDeleted) {
  Open(R"(echo '{"type": "started", "kind": "train", "pid": 1}'
exec sleep 30)");
  const json sweep =
      Call("POST", "/api/v1/sweeps", {{"kind", "train"}, {"grid", {{"seed", {1, 2}}}}});
  ASSERT_EQ(last_status_, 201) << sweep.dump();
  const std::string path = "/api/v1/sweeps/" + std::to_string(sweep["id"].get<int64_t>());
  Call("DELETE", path);
  EXPECT_EQ(last_status_, 409);  // running: cancel first
  const json cancelled = Call("POST", path + "/cancel");
  ASSERT_EQ(last_status_, 200) << cancelled.dump();
  EXPECT_EQ(cancelled["cancelled_jobs"], 2);  // one running, one queued (max_jobs 1)
  WaitForSweep(sweep);
  const json after = Call("GET", path);
  EXPECT_EQ(after["status"], "cancelled");
  EXPECT_EQ(after["status_counts"], (json{{"cancelled", 2}}));
  Call("DELETE", path);
  EXPECT_EQ(last_status_, 200);
  Call("GET", path);
  EXPECT_EQ(last_status_, 404);
  EXPECT_EQ(app_->store()->ListRuns(RunQuery{})->second, 2);  // the runs stay
}

}  // namespace
}  // namespace server
