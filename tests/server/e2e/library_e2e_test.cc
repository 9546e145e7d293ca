// The scenario library and run annotations end to end: a real server, its SQLite store, and
// jobs launched on a saved scenario, read back through the API as a client would.
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "tests/server/e2e/e2e_util.h"
#include "tests/server/e2e/server_process.h"

namespace e2e {
namespace {

// A corridor: one wall across the middle with a gap on the right.
const char* kCorridor = R"({"arena_half_width_m": 4, "start": [0, -3], "goal": [0, 3],
  "obstacles": [{"type": "rect", "center": [-1, 0], "size": [6, 0.4]},
                {"type": "rotated_rect", "center": [2.5, 2], "size": [0.5, 0.5], "angle_deg": 30},
                {"type": "polyline", "points": [[3, -2], [3.5, -1.5]], "closed": false}]})";

// Runs `command` in a shell; returns its exit code and stdout.
std::pair<int, std::string> Shell(const std::string& command) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (p == nullptr) return {-1, out};
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class LibraryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(MakeTempDir("artiqn_library"));
    ASSERT_TRUE(server_->Start()) << "server did not start; see " << server_->data_dir();
    client_ = server_->Client();
  }
  Reply Save(const std::string& name, const std::string& map) {
    return Call(*client_, "POST", "/api/v1/scenarios",
                R"({"name": ")" + name + R"(", "map": )" + map + "}");
  }
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<httplib::Client> client_;
};

TEST_F(LibraryTest, ScenariosAreSavedListedRenamedAndDeleted) {
  Reply saved = Save("corridor", kCorridor);
  ASSERT_EQ(saved.status, 201) << saved.text;
  EXPECT_EQ(saved.body["name"], "corridor");
  EXPECT_EQ(saved.body["obstacles"], 3);
  EXPECT_EQ(saved.body["map"]["obstacles"][1]["angle_deg"], 30);  // kept as written

  Reply list = Call(*client_, "GET", "/api/v1/scenarios");
  ASSERT_EQ(list.body["scenarios"].size(), 1u);
  EXPECT_EQ(list.body["scenarios"][0]["map"], saved.body["map"]);

  Reply renamed = Call(*client_, "PATCH", "/api/v1/scenarios/corridor", R"({"name": "gap-right"})");
  ASSERT_EQ(renamed.status, 200) << renamed.text;
  EXPECT_EQ(Call(*client_, "GET", "/api/v1/scenarios/corridor").status, 404);
  EXPECT_EQ(Call(*client_, "GET", "/api/v1/scenarios/gap-right").body["map"], saved.body["map"]);

  ASSERT_EQ(Save("other", kCorridor).status, 201);
  Reply taken = Call(*client_, "PATCH", "/api/v1/scenarios/other", R"({"name": "gap-right"})");
  EXPECT_EQ(taken.status, 409);
  EXPECT_EQ(taken.body["error"]["field"], "name");
  Reply twice = Save("other", kCorridor);
  EXPECT_EQ(twice.status, 409);

  EXPECT_EQ(Call(*client_, "DELETE", "/api/v1/scenarios/other").status, 200);
  EXPECT_EQ(Call(*client_, "DELETE", "/api/v1/scenarios/other").status, 404);
  EXPECT_EQ(Call(*client_, "GET", "/api/v1/scenarios").body["scenarios"].size(), 1u);
}

TEST_F(LibraryTest, MapsTheEngineWouldRefuseAreRefusedNamingTheField) {
  struct Case {
    std::string body, field;
  };
  const std::vector<Case> cases = {
      {R"({"map": {"start": [0, -3], "goal": [0, 3], "obstacles": []}})", "name"},
      {R"({"name": "x"})", "map"},
      {R"({"name": "x", "map": [1]})", "map"},
      {R"({"name": "x", "map": {"start": [0, -3], "goal": [0, 3], "obstacles": []}, "tag": 1})",
       "tag"},
      {R"({"name": "room1", "map": {"start": [0, -3], "goal": [0, 3], "obstacles": []}})", "name"},
      {R"({"name": "a b", "map": {"start": [0, -3], "goal": [0, 3], "obstacles": []}})", "name"},
      {R"({"name": "x", "map": {"start": [0, -3], "goal": [0, 3], "obstacles": [
          {"type": "rect", "center": [0, 0], "size": [1, -1]}]}})",
       "map.obstacles[0].size"},
      {R"({"name": "x", "map": {"start": [0, -3], "goal": [0, 9], "obstacles": []}})", "map.goal"},
      {R"({"name": "x", "map": {"start": [0, -3], "goal": [0, 3], "obstacles": [
          {"type": "rect", "center": [0, -3], "size": [1, 1]}]}})",
       "map.start"},  // inside a box
      {R"({"name": "x", "map": {"start": [0, -3], "goal": [0, 3], "obstacles": [
          {"type": "rect", "center": [0, 3], "size": [1, 1]}]}})",
       "map.goal"},
  };
  for (const Case& c : cases) {
    Reply r = Call(*client_, "POST", "/api/v1/scenarios", c.body);
    EXPECT_EQ(r.status, 400) << c.body << " -> " << r.text;
    EXPECT_EQ(r.body["error"]["field"], c.field) << c.body << " -> " << r.text;
  }
  ASSERT_EQ(Save("kept", kCorridor).status, 201);
  Reply bad_update = Call(*client_, "PATCH", "/api/v1/scenarios/kept",
                          R"({"map": {"start": [0, -3], "goal": [0, 3], "obstacles": [
                              {"type": "rect", "center": [0, -3], "size": [1, 1]}]}})");
  EXPECT_EQ(bad_update.body["error"]["field"], "map.start") << bad_update.text;
  EXPECT_EQ(Call(*client_, "GET", "/api/v1/scenarios/kept").body["obstacles"], 3);  // unchanged
  EXPECT_EQ(Call(*client_, "GET", "/api/v1/scenarios").body["scenarios"].size(), 1u);
}

TEST_F(LibraryTest, AnEvaluationAndAFlightOnASavedScenarioFlyItsMap) {
  Reply train = Call(*client_, "POST", "/api/v1/jobs", TrainBody("pilot", 300));
  ASSERT_EQ(train.status, 201) << train.text;
  ASSERT_EQ(WaitJob(*client_, train.body["id"])["status"], "succeeded");
  const std::string model = train.body["run_id"].dump();
  ASSERT_EQ(Save("corridor", kCorridor).status, 201);

  Reply eval = Call(*client_, "POST", "/api/v1/jobs",
                    R"({"kind": "eval", "name": "on corridor", "config": {"iqn": )" + model +
                        R"(, "scenario": "corridor", "episodes": 3, "thresholds": [
                        {"agent": "Oracle", "n_obs": 3, "metric": "success_rate", "min": 0.4}]}})");
  ASSERT_EQ(eval.status, 201) << eval.text;
  // The map is copied into the run: renaming or deleting the scenario cannot change it.
  ASSERT_EQ(Call(*client_, "DELETE", "/api/v1/scenarios/corridor").status, 200);
  ASSERT_EQ(WaitJob(*client_, eval.body["id"])["status"], "succeeded");
  const std::string run = "/api/v1/runs/" + eval.body["run_id"].dump();
  Reply stored = Call(*client_, "GET", run);
  EXPECT_EQ(stored.body["config"]["scenario"], "corridor");
  EXPECT_EQ(stored.body["config"]["n_obs"], json::array({3}));
  EXPECT_EQ(stored.body["config"]["map"]["obstacles"].size(), 3u);
  Reply report = Call(*client_, "GET", run + "/report");
  ASSERT_EQ(report.status, 200) << report.text;
  ASSERT_EQ(report.body["eval"].size(), 8u) << report.text;  // IQN x 5, ART-IQN, Oracle, Reactive
  for (const json& row : report.body["eval"]) EXPECT_EQ(row["n_obs"], 3) << row.dump();
  // The Oracle knows the map: 3 of 3, whose Wilson lower bound (0.44) passes the rule.
  EXPECT_EQ(report.body["thresholds"][0]["observed"], 1.0) << report.text;
  EXPECT_EQ(report.body["pass"], true);
  Reply traj = Call(*client_, "GET", run + "/trajectory?episode=1");
  ASSERT_EQ(traj.status, 200) << traj.text;
  EXPECT_EQ(traj.body["world"]["obstacles"].size(), 3u);
  EXPECT_DOUBLE_EQ(traj.body["steps"][0]["y"].get<double>(), -3.0);

  // An unknown name is refused at launch, naming the field; so is a name and a map at once.
  Reply unknown =
      Call(*client_, "POST", "/api/v1/jobs",
           R"({"kind": "eval", "config": {"iqn": )" + model + R"(, "scenario": "corridor"}})");
  EXPECT_EQ(unknown.status, 400);
  EXPECT_EQ(unknown.body["error"]["field"], "config.scenario") << unknown.text;
  Reply both = Call(*client_, "POST", "/api/v1/jobs",
                    R"({"kind": "eval", "config": {"iqn": )" + model +
                        R"(, "scenario": "room1", "map": )" + kCorridor + "}}");
  EXPECT_EQ(both.body["error"]["field"], "config.map") << both.text;
  // A built-in fixed world is named the same way.
  Reply room = Call(*client_, "POST", "/api/v1/jobs",
                    R"({"kind": "eval", "config": {"iqn": )" + model +
                        R"(, "scenario": "room2", "episodes": 1, "n_obs": [2]}})");
  EXPECT_EQ(room.body["error"]["field"], "config.n_obs") << room.text;  // a map sets n_obs

  ASSERT_EQ(Save("corridor", kCorridor).status, 201);
  Reply flight = Call(*client_, "POST", "/api/v1/jobs",
                      R"({"kind": "flight", "name": "fly corridor", "config": {"model": )" + model +
                          R"(, "scenario": "corridor", "time_scale": 8, "max_steps": 20}})");
  ASSERT_EQ(flight.status, 201) << flight.text;
  WaitJob(*client_, flight.body["id"], 60);
  Reply flown = Call(*client_, "GET", "/api/v1/runs/" + flight.body["run_id"].dump());
  EXPECT_EQ(flown.body["config"]["scenario"], "map");
  EXPECT_EQ(flown.body["config"]["scenario_name"], "corridor");
  Reply path = Call(*client_, "GET",
                    "/api/v1/runs/" + flight.body["run_id"].dump() + "/trajectory?episode=1");
  ASSERT_EQ(path.status, 200) << path.text;
  EXPECT_EQ(path.body["world"]["obstacles"].size(), 3u);
}

TEST_F(LibraryTest, RunsCarryTagsAndANoteAndTheListFiltersByTag) {
  Reply a = Call(*client_, "POST", "/api/v1/jobs", TrainBody("a", 100));
  Reply b = Call(*client_, "POST", "/api/v1/jobs", TrainBody("b", 100));
  ASSERT_EQ(a.status, 201);
  ASSERT_EQ(b.status, 201);
  const std::string ra = "/api/v1/runs/" + a.body["run_id"].dump();
  const std::string rb = "/api/v1/runs/" + b.body["run_id"].dump();
  // Annotations are taken while the run is queued or running, too.
  Reply tagged =
      Call(*client_, "PATCH", ra, R"({"tags": ["sweep", "lr-3e-4", "sweep"], "note": "first"})");
  ASSERT_EQ(tagged.status, 200) << tagged.text;
  EXPECT_EQ(tagged.body["tags"], json::array({"lr-3e-4", "sweep"}));
  EXPECT_EQ(tagged.body["note"], "first");
  ASSERT_EQ(Call(*client_, "PATCH", rb, R"({"tags": ["sweep"]})").status, 200);

  Reply sweep = Call(*client_, "GET", "/api/v1/runs?tag=sweep");
  EXPECT_EQ(sweep.body["total"], 2);
  Reply lr = Call(*client_, "GET", "/api/v1/runs?tag=lr-3e-4");
  ASSERT_EQ(lr.body["total"], 1);
  EXPECT_EQ(lr.body["runs"][0]["note"], "first");
  EXPECT_EQ(lr.body["runs"][0]["tags"], json::array({"lr-3e-4", "sweep"}));
  EXPECT_TRUE(lr.body["runs"][0]["seed"].is_number());
  Reply tags = Call(*client_, "GET", "/api/v1/tags");
  EXPECT_EQ(tags.body["tags"],
            json::parse(R"([{"tag": "lr-3e-4", "runs": 1}, {"tag": "sweep", "runs": 2}])"));

  struct Case {
    std::string body, field;
  };
  for (const Case& c : std::vector<Case>{{R"({"tags": "sweep"})", "tags"},
                                         {R"({"tags": ["ok", 3]})", "tags[1]"},
                                         {R"({"tags": ["two words"]})", "tags[0]"},
                                         {R"({"note": 5})", "note"},
                                         {R"({"colour": "red"})", "colour"},
                                         {R"([1])", "body"}}) {
    Reply r = Call(*client_, "PATCH", ra, c.body);
    EXPECT_EQ(r.status, 400) << c.body;
    EXPECT_EQ(r.body["error"]["field"], c.field) << c.body << " -> " << r.text;
  }
  EXPECT_EQ(Call(*client_, "GET", ra).body["tags"], json::array({"lr-3e-4", "sweep"}));
  EXPECT_EQ(Call(*client_, "PATCH", "/api/v1/runs/999", R"({"note": "x"})").status, 404);
  EXPECT_EQ(Call(*client_, "GET", "/api/v1/runs?tag=" + std::string(41, 't')).status, 400);
}

TEST_F(LibraryTest, TheCommandLineFliesASavedScenarioByName) {
  Reply train = Call(*client_, "POST", "/api/v1/jobs", TrainBody("pilot", 300));
  ASSERT_EQ(train.status, 201) << train.text;
  ASSERT_EQ(WaitJob(*client_, train.body["id"])["status"], "succeeded");
  httplib::Result model =
      client_->Get(("/api/v1/runs/" + train.body["run_id"].dump() + "/model").c_str());
  ASSERT_TRUE(model && model->status == 200);
  const std::string model_path = server_->data_dir() + "/pilot.model";
  std::ofstream(model_path, std::ios::binary) << model->body;
  ASSERT_EQ(Save("corridor", kCorridor).status, 201);
  const std::string bin = ARTIQN_BINARY, data = " --data " + server_->data_dir();

  auto [list_code, listed] = Shell(bin + " scenarios list" + data);
  EXPECT_EQ(list_code, 0);
  EXPECT_EQ(listed.rfind("corridor\t3 obstacles", 0), 0u) << listed;
  auto [show_code, shown] = Shell(bin + " scenarios show corridor" + data);
  EXPECT_EQ(show_code, 0);
  EXPECT_EQ(json::parse(shown)["obstacles"].size(), 3u);

  // While the server runs (the library is read beside it).
  auto [eval_code, report_text] = Shell(bin + " eval --iqn " + model_path +
                                        " --scenario corridor --episodes 2 --json --quiet" + data);
  ASSERT_EQ(eval_code, 0) << report_text;
  const json report = json::parse(report_text);
  EXPECT_EQ(report["scenario"], "corridor");
  EXPECT_EQ(report["n_obs"], json::array({3}));
  EXPECT_EQ(report["map"]["obstacles"].size(), 3u);
  EXPECT_EQ(report["rows"].size(), 8u);

  auto [fly_code, result_text] =
      Shell(bin + " fly --model " + model_path +
            " --scenario corridor --time-scale 8 --max-steps 5 --json" + data + " 2>/dev/null");
  const json result = json::parse(result_text, nullptr, false);
  ASSERT_TRUE(result.is_object()) << result_text;
  EXPECT_NE(result.value("outcome", ""), "") << result_text;
  EXPECT_NE(result.value("outcome", ""), "aborted") << result_text;
  (void)fly_code;  // a collision exits 1; the outcome is what matters

  auto [missing_code, missing] =
      Shell(bin + " eval --iqn " + model_path + " --scenario nowhere" + data + " 2>&1");
  EXPECT_EQ(missing_code, 2);
  EXPECT_NE(missing.find("no scenario named \"nowhere\""), std::string::npos) << missing;
}

}  // namespace
}  // namespace e2e
