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
