// What the server makes of the lines a job writes, with a shell script posing as the child: each
// line is read once at ingest; a line the protocol refuses is kept as a warning in the run's
// events and costs none of its neighbours.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/app/server_app.h"
#include "tests/server/jobs/job_test_util.h"
#include "tests/testutil/status_asserts.h"
#include "tests/testutil/temp_dir.h"

namespace server {
namespace {

using nlohmann::json;

// A child that echoes `lines` to its stdout and exits 0.
std::string WriteChild(const std::string& dir, const std::vector<std::string>& lines) {
  std::string body;
  for (const std::string& line : lines) body += "echo '" + line + "'\n";
  return testing_util::WriteScript(dir, "child.sh", body);
}

TEST(JobLinesTest, ARefusedLineBecomesAWarningAndItsNeighboursAreStored) {
  testutil::TempDir dir("artiqn_job_lines");
  ServerOptions o;
  o.data_dir = dir.path();
  o.migrations_dir = std::string(ARTIQN_SOURCE_DIR) + "/migrations";
  o.models_dir = std::string(ARTIQN_SOURCE_DIR) + "/models";
  o.binary = WriteChild(dir.path(), {
                                        R"({"type": "started", "kind": "train", "pid": 1})",
                                        R"({"type": "episode", "episode": 1, "frames": 10})",
                                        R"({"type": "episode", "frames": 20})",  // no episode
                                        R"(not json at all)",
                                        R"({"type": "episode", "episode": 2, "frames": 30})",
                                        R"({"type": "done", "status": "succeeded"})",
                                    });
  ServerApp app(o);
  ASSERT_OK(app.Open());
  engine::StatusOr<JobRequest> request =
      ParseJobRequest(R"({"kind": "train", "name": "lines", "config": {"frames": 100}})");
  ASSERT_OK(request.status());
  engine::StatusOr<std::pair<int64_t, int64_t>> ids = app.Launch(*request);
  ASSERT_OK(ids.status());
  ASSERT_TRUE(app.WaitJob(ids->first, 30.0));

  const int64_t run = ids->second;
  engine::StatusOr<RunRecord> record = app.store()->GetRun(run);
  ASSERT_OK(record.status());
  EXPECT_EQ(record->status, "succeeded") << record->error;
  engine::StatusOr<std::vector<std::string>> episodes = app.store()->Episodes(run, 10, 0);
  ASSERT_OK(episodes.status());
  ASSERT_EQ(episodes->size(), 2u);
  EXPECT_EQ(json::parse(episodes->at(1))["idx"], 2);

  engine::StatusOr<std::vector<StoredEvent>> events = app.store()->EventsSince(run, 0, 100);
  ASSERT_OK(events.status());
  std::vector<std::string> types, warnings;
  for (const StoredEvent& e : *events) {
    types.push_back(e.type);
    if (e.type == "warning") warnings.push_back(json::parse(e.data_json)["message"]);
  }
  EXPECT_EQ(types, (std::vector<std::string>{"started", "episode", "warning", "warning", "episode",
                                             "done"}));
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("data.episode"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find("not json at all"), std::string::npos) << warnings[1];
  app.Stop();
}

}  // namespace
}  // namespace server
