// The route table driven without a socket: a ServerApp opened on a fresh data folder (database,
// store, runner; no HTTP or WebSocket server), its ApiRoutes matched as the server matches them,
// and a table of requests with the status and the error field each must get.
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/app/server_app.h"
#include "tests/server/app/route_call.h"
#include "tests/testutil/status_asserts.h"
#include "tests/testutil/temp_dir.h"

namespace server {
namespace {

using nlohmann::json;

class RoutesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerOptions o;
    o.data_dir = dir_.path();
    o.migrations_dir = std::string(ARTIQN_SOURCE_DIR) + "/migrations";
    o.models_dir = std::string(ARTIQN_SOURCE_DIR) + "/models";
    app_ = std::make_unique<ServerApp>(o);
    ASSERT_OK(app_->Open());
    routes_ = ApiRoutes(app_.get());
  }

  HttpResponse Call(const std::string& method, const std::string& target,
                    const std::string& body = "") {
    return testutil::CallRoute(routes_, method, target, body);
  }

  testutil::TempDir dir_{"artiqn_routes"};
  std::unique_ptr<ServerApp> app_;
  std::vector<Route> routes_;
};

const char* kClearMap = R"({"start": [0, -3], "goal": [0, 3], "obstacles": [
    {"type": "rect", "center": [1, 0], "size": [1, 1]}]})";
const char* kStartInside = R"({"start": [1, 0], "goal": [0, 3], "obstacles": [
    {"type": "rect", "center": [1, 0], "size": [1, 1]}]})";

TEST_F(RoutesTest, EveryRequestGetsItsStatusAndNamesTheBadField) {
  struct Case {
    const char* method;
    std::string target, body;
    int status;
    std::string field;  // the error's field; "" when none is expected
  };
  const std::vector<Case> cases = {
      {"GET", "/api/v1/runs", "", 200, ""},
      {"GET", "/api/v1/runs?kind=moon", "", 400, "kind"},
      {"GET", "/api/v1/runs?status=happy", "", 400, "status"},
      {"GET", "/api/v1/runs?seed=-1", "", 400, "seed"},
      {"GET", "/api/v1/runs?limit=0", "", 400, "limit"},
      {"GET", "/api/v1/runs?tag=" + std::string(41, 't'), "", 400, "tag"},
      {"GET", "/api/v1/runs/abc", "", 404, "id"},
      {"GET", "/api/v1/runs/99", "", 404, ""},
      {"PATCH", "/api/v1/runs/1", R"({"note": "x"})", 404, ""},
      {"PATCH", "/api/v1/runs/1", R"([1])", 400, "body"},
      {"GET", "/api/v1/tags", "", 200, ""},
      {"GET", "/api/v1/jobs/5", "", 404, ""},
      {"GET", "/api/v1/jobs?limit=501", "", 400, "limit"},
      {"POST", "/api/v1/jobs", "not json", 400, "body"},
      {"POST", "/api/v1/jobs", R"({"kind": "moon"})", 400, "kind"},
      {"POST", "/api/v1/jobs", R"({"kind": "eval", "config": {"iqn": 1, "scenario": "nowhere"}})",
       400, "config.scenario"},
      {"POST", "/api/v1/jobs/5/command", R"({"op": "warp"})", 400, "op"},
      {"POST", "/api/v1/jobs/5/command", R"({"op": "set_alpha", "value": 2})", 400, "value"},
      {"POST", "/api/v1/scenarios", std::string(R"({"name": "a b", "map": )") + kClearMap + "}",
       400, "name"},
      {"POST", "/api/v1/scenarios/check", std::string(R"({"map": )") + kStartInside + "}", 400,
       "map.start"},
      {"POST", "/api/v1/scenarios/check", std::string(R"({"map": )") + kClearMap + "}", 200, ""},
      {"GET", "/api/v1/scenarios/none", "", 404, ""},
      {"GET", "/api/v1/compare?runs=", "", 400, "runs"},
      {"GET", "/api/v1/compare?runs=1,x", "", 400, "runs"},
      {"GET", "/api/v1/health", "", 200, ""},
      {"DELETE", "/api/v1/health", "", 405, ""},
      {"GET", "/api/v1/nowhere", "", 404, ""},
  };
  for (const Case& c : cases) {
    const HttpResponse res = Call(c.method, c.target, c.body);
    EXPECT_EQ(res.status, c.status)
        << c.method << " " << c.target << " " << c.body << " -> " << res.body;
    if (c.status >= 400 && c.status != 405 && !(c.status == 404 && res.body.empty())) {
      const json body = json::parse(res.body, nullptr, false);
      ASSERT_TRUE(body.is_object() && body.contains("error")) << c.target << ": " << res.body;
      EXPECT_FALSE(body["error"]["message"].get<std::string>().empty()) << c.target;
      if (!c.field.empty()) {
        EXPECT_EQ(body["error"]["field"], c.field) << c.method << " " << c.target << " " << c.body;
      }
    }
  }
}

TEST_F(RoutesTest, AScenarioSavedThroughTheTableIsListedReadAndDeleted) {
  HttpResponse saved = Call("POST", "/api/v1/scenarios",
                            std::string(R"({"name": "box", "map": )") + kClearMap + "}");
  ASSERT_EQ(saved.status, 201) << saved.body;
  EXPECT_EQ(json::parse(Call("GET", "/api/v1/scenarios").body)["scenarios"].size(), 1u);
  EXPECT_EQ(json::parse(Call("GET", "/api/v1/scenarios/box").body)["obstacles"], 1);
  EXPECT_EQ(
      Call("POST", "/api/v1/scenarios", std::string(R"({"name": "box", "map": )") + kClearMap + "}")
          .status,
      409);
  EXPECT_EQ(Call("DELETE", "/api/v1/scenarios/box").status, 200);
  EXPECT_EQ(Call("GET", "/api/v1/scenarios/box").status, 404);
}

}  // namespace
}  // namespace server
