#include "server/store/run_store.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "bench/store_bench.h"
#include "server/jobs/job_event.h"
#include "tests/server/store/store_test_util.h"

namespace server {
namespace {

using engine::Status;
using engine::StatusCode;
using engine::StatusOr;
using nlohmann::json;
using testing_util::OpenMigrated;
using testing_util::TempDir;

class RunStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db_ = OpenMigrated(dir_.File("runs.db"));
    ASSERT_NE(db_, nullptr);
    store_ = std::make_unique<RunStore>(db_.get());
  }

  // A new run of `kind`; returns its id (0 on failure, reported).
  int64_t NewRun(const std::string& kind = "train", const std::string& name = "run",
                 int64_t* job_id = nullptr) {
    StatusOr<std::pair<int64_t, int64_t>> ids =
        store_->CreateRun(kind, name, R"({"frames": 1000})", std::nullopt);
    EXPECT_TRUE(ids.ok()) << ids.status().ToString();
    if (!ids.ok()) return 0;
    if (job_id != nullptr) *job_id = ids->second;
    return ids->first;
  }

  int64_t Count(const std::string& table) {
    StatusOr<std::vector<DbRow>> rows = db_->Query("SELECT COUNT(*) FROM " + table);
    EXPECT_TRUE(rows.ok()) << rows.status().ToString();
    return rows.ok() ? AsInt(rows->at(0)[0]) : -1;
  }

  TempDir dir_;
  std::unique_ptr<Db> db_;
  std::unique_ptr<RunStore> store_;
};

// An event as the server's ingest makes it: its rows read by the job protocol's reader, its
// data stored as given (`text`, or data.dump()).
StoredEvent EventText(int64_t seq, const std::string& type, const std::string& text) {
  json object = json::parse(text);
  object["type"] = type;
  StatusOr<JobEvent> event = ReadJobEvent(std::move(object));
  EXPECT_TRUE(event.ok()) << event.status().ToString();
  return {seq, type, 0.0, text, event.ok() ? event->row : EventRow{}};
}
StoredEvent Event(int64_t seq, const std::string& type, const json& data) {
  return EventText(seq, type, data.dump());
}
// An event with no rows, its text as given: what the store alone must check.
StoredEvent Raw(int64_t seq, const std::string& type, const std::string& text) {
  return {seq, type, 0.0, text, EventRow{}};
}

json TrainEpisode(int64_t episode, double ret, double loss) {
  return {{"type", "episode"}, {"episode", episode},   {"frames", episode * 100},
          {"return", ret},     {"outcome", "reached"}, {"steps", 42},
          {"alpha", 0.5},      {"epsilon", 0.1},       {"loss", loss},
          {"stage", 1},        {"success_rate", 0.25}, {"frames_per_s", nullptr}};
}

// ----- runs and jobs -------------------------------------------------------------------------

TEST_F(RunStoreTest, CreateAndGetRunAndJob) {
  int64_t job_id = 0;
  const int64_t run_id = NewRun("eval", "table II", &job_id);
  StatusOr<RunRecord> run = store_->GetRun(run_id);
  ASSERT_OK(run.status());
  EXPECT_EQ(run->kind, "eval");
  EXPECT_EQ(run->name, "table II");
  EXPECT_EQ(run->status, "queued");
  EXPECT_EQ(run->config_json, R"({"frames": 1000})");
  EXPECT_EQ(run->summary_json, "{}");
  EXPECT_FALSE(run->exit_code.has_value());
  EXPECT_FALSE(run->parent_run.has_value());
  EXPECT_FALSE(run->build_rev.empty());
  ASSERT_EQ(run->created_at.size(), 24u) << run->created_at;  // 2024-05-01T12:34:56.789Z
  EXPECT_EQ(run->created_at[10], 'T');
  EXPECT_EQ(run->created_at[19], '.');
  EXPECT_EQ(run->created_at.back(), 'Z');
  EXPECT_TRUE(run->started_at.empty());

  StatusOr<JobRecord> job = store_->GetJob(job_id);
  ASSERT_OK(job.status());
  EXPECT_EQ(job->run_id, run_id);
  EXPECT_EQ(job->status, "queued");
  EXPECT_FALSE(job->resume);
  EXPECT_FALSE(job->pid.has_value());

  StatusOr<std::pair<int64_t, int64_t>> child = store_->CreateRun("flight", "child", "{}", run_id);
  ASSERT_OK(child.status());
  EXPECT_EQ(store_->GetRun(child->first)->parent_run, run_id);

  EXPECT_EQ(store_->GetRun(9999).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store_->GetJob(9999).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store_->CreateRun("dance", "x", "{}", std::nullopt).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->CreateRun("train", "x", "{not json", std::nullopt).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->CreateRun("train", "x", "{}", 9999).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(Count("runs"), 2);

  StatusOr<std::vector<JobRecord>> jobs = store_->ListJobs(10);
  ASSERT_OK(jobs.status());
  ASSERT_EQ(jobs->size(), 2u);
  EXPECT_GT(jobs->at(0).id, jobs->at(1).id);  // newest first
}

TEST_F(RunStoreTest, VersionGrowsWithEveryChangeToRunsOrJobs) {
  uint64_t v = store_->version();
  int64_t job = 0;
  const int64_t run = NewRun("train", "v", &job);
  EXPECT_GT(store_->version(), v);
  v = store_->version();
  ASSERT_OK(store_->MarkJobRunning(job, 1));
  EXPECT_GT(store_->version(), v);
  v = store_->version();
  ASSERT_OK(store_->SetRunProgress(run, 0.5, "{}"));
  EXPECT_GT(store_->version(), v);
  v = store_->version();
  ASSERT_OK(store_->ListRuns(RunQuery{}).status());  // reads leave it alone
  ASSERT_OK(store_->GetRun(run).status());
  EXPECT_EQ(store_->version(), v);
  ASSERT_OK(store_->FinishJob(job, "succeeded", 0, ""));
  EXPECT_GT(store_->version(), v);
  v = store_->version();
  ASSERT_OK(store_->DeleteRun(run));
  EXPECT_GT(store_->version(), v);
}

TEST_F(RunStoreTest, ListRunsFiltersPagesAndCounts) {
  for (int i = 0; i < 7; ++i) NewRun("train", "alpha " + std::to_string(i));
  for (int i = 0; i < 3; ++i) NewRun("eval", "beta " + std::to_string(i));
  int64_t job = 0;
  const int64_t flight = NewRun("flight", "Alpha flight", &job);
  ASSERT_OK(store_->MarkJobRunning(job, 123));

  RunQuery all;
  StatusOr<std::pair<std::vector<RunRecord>, int64_t>> list = store_->ListRuns(all);
  ASSERT_OK(list.status());
  EXPECT_EQ(list->second, 11);
  ASSERT_EQ(list->first.size(), 11u);
  EXPECT_EQ(list->first.front().id, flight);  // newest first
  for (size_t i = 1; i < list->first.size(); ++i) {
    EXPECT_GT(list->first[i - 1].id, list->first[i].id);
  }

  RunQuery trains;
  trains.kind = "train";
  trains.limit = 3;
  trains.offset = 5;
  list = store_->ListRuns(trains);
  ASSERT_OK(list.status());
  EXPECT_EQ(list->second, 7);  // the total ignores paging
  ASSERT_EQ(list->first.size(), 2u);
  EXPECT_EQ(list->first[0].name, "alpha 1");
  EXPECT_EQ(list->first[1].name, "alpha 0");

  RunQuery by_name;
  by_name.name = "alpha";  // substring, ASCII case ignored
  list = store_->ListRuns(by_name);
  ASSERT_OK(list.status());
  EXPECT_EQ(list->second, 8);

  RunQuery running;
  running.status = "running";
  list = store_->ListRuns(running);
  ASSERT_OK(list.status());
  ASSERT_EQ(list->second, 1);
  EXPECT_EQ(list->first.at(0).id, flight);

  RunQuery combined;
  combined.kind = "eval";
  combined.status = "queued";
  combined.name = "beta 2";
  list = store_->ListRuns(combined);
  ASSERT_OK(list.status());
  EXPECT_EQ(list->second, 1);

  RunQuery clamped;
  clamped.limit = 0;     // -> 1
  clamped.offset = -20;  // -> 0
  list = store_->ListRuns(clamped);
  ASSERT_OK(list.status());
  EXPECT_EQ(list->first.size(), 1u);
  EXPECT_EQ(list->second, 11);
  clamped.limit = 100000;  // -> 500
  list = store_->ListRuns(clamped);
  ASSERT_OK(list.status());
  EXPECT_EQ(list->first.size(), 11u);

  RunQuery past_end;
  past_end.offset = 50;
  list = store_->ListRuns(past_end);
  ASSERT_OK(list.status());
  EXPECT_TRUE(list->first.empty());
  EXPECT_EQ(list->second, 11);
}

TEST_F(RunStoreTest, ListRunsFiltersByTheModelAndSeedOfTheConfig) {
  auto make = [&](const std::string& kind, const std::string& config) {
    StatusOr<std::pair<int64_t, int64_t>> ids = store_->CreateRun(kind, "r", config, std::nullopt);
    EXPECT_TRUE(ids.ok()) << ids.status().ToString();
    return ids.ok() ? ids->first : 0;
  };
  const int64_t train = make("train", R"({"seed": 3})");
  const int64_t by_run = make("eval", R"({"iqn": 7, "seed": 2022})");
  const int64_t by_file = make("eval", R"({"iqn": "models/a.model", "dqn": 7, "seed": 2023})");
  const int64_t flight = make("flight", R"({"model": "models/a.model", "seed": 3})");
  auto ids = [&](RunQuery q) {
    std::vector<int64_t> out;
    const auto listed = store_->ListRuns(q);  // kept: the loop reads into it
    for (const RunRecord& r : listed->first) out.push_back(r.id);
    return out;
  };
  RunQuery q;
  q.model = "7";  // a run id matches the integer in iqn or dqn, not the text "7"
  EXPECT_EQ(ids(q), (std::vector<int64_t>{by_file, by_run}));
  q.model = "models/a.model";
  EXPECT_EQ(ids(q), (std::vector<int64_t>{flight, by_file}));
  q.model = "models/a";  // exact, not a prefix
  EXPECT_TRUE(ids(q).empty());
  q = RunQuery{};
  q.seed = 3;
  EXPECT_EQ(ids(q), (std::vector<int64_t>{flight, train}));
  q.model = "models/a.model";
  EXPECT_EQ(ids(q), (std::vector<int64_t>{flight}));
  EXPECT_EQ(store_->ListRuns(q)->second, 1);
}

TEST_F(RunStoreTest, SqlMetacharactersInNamesAreJustText) {
  const std::vector<std::string> names = {"'; DROP TABLE runs; --", "100% done", "a_b", "a\\b",
                                          "ab"};
  std::vector<int64_t> ids;
  for (const std::string& n : names) ids.push_back(NewRun("train", n));
  EXPECT_EQ(Count("runs"), 5);
  for (size_t i = 0; i < names.size(); ++i) EXPECT_EQ(store_->GetRun(ids[i])->name, names[i]);

  auto find = [&](const std::string& needle, const std::string& kind = "") {
    RunQuery q;
    q.name = needle;
    q.kind = kind;
    StatusOr<std::pair<std::vector<RunRecord>, int64_t>> list = store_->ListRuns(q);
    EXPECT_TRUE(list.ok()) << list.status().ToString();
    std::vector<std::string> found;
    if (list.ok()) {
      for (const RunRecord& r : list->first) found.push_back(r.name);
    }
    return found;
  };
  EXPECT_EQ(find("'; DROP TABLE runs; --"), std::vector<std::string>{names[0]});
  EXPECT_EQ(find("%"), std::vector<std::string>{"100% done"});  // not "everything"
  EXPECT_EQ(find("_"), std::vector<std::string>{"a_b"});        // not "any character"
  EXPECT_EQ(find("a_b"), std::vector<std::string>{"a_b"});      // not "a\b" or "ab"
  EXPECT_EQ(find("\\"), std::vector<std::string>{"a\\b"});
  EXPECT_TRUE(find("' OR '1'='1").empty());
  EXPECT_TRUE(find("x", "train' OR 'a'='a").empty());
  EXPECT_EQ(Count("runs"), 5);  // the table is still there and whole
}

TEST_F(RunStoreTest, StatusTransitions) {
  int64_t job = 0;
  const int64_t run = NewRun("train", "t", &job);
  EXPECT_EQ(store_->FinishJob(job, "running", std::nullopt, "").code(),
            StatusCode::kInvalidArgument);  // not a finished status
  EXPECT_EQ(store_->FinishJob(job, "bogus", std::nullopt, "").code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->MarkJobRunning(9999, 1).code(), StatusCode::kNotFound);

  ASSERT_OK(store_->MarkJobRunning(job, 4242));
  StatusOr<JobRecord> j = store_->GetJob(job);
  ASSERT_OK(j.status());
  EXPECT_EQ(j->status, "running");
  EXPECT_EQ(j->pid, 4242);
  EXPECT_FALSE(j->started_at.empty());
  StatusOr<RunRecord> r = store_->GetRun(run);
  ASSERT_OK(r.status());
  EXPECT_EQ(r->status, "running");
  const std::string first_start = r->started_at;
  EXPECT_FALSE(first_start.empty());
  EXPECT_EQ(store_->MarkJobRunning(job, 1).code(), StatusCode::kFailedPrecondition);

  ASSERT_OK(store_->SetRunProgress(run, 0.5, R"({"success_rate": 0.4})"));
  EXPECT_EQ(store_->SetRunProgress(run, 1.5, "{}").code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->SetRunProgress(run, 0.5, "[1]").code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->SetRunProgress(9999, 0.5, "{}").code(), StatusCode::kNotFound);

  ASSERT_OK(store_->FinishJob(job, "failed", 3, "NaN loss"));
  j = store_->GetJob(job);
  r = store_->GetRun(run);
  ASSERT_OK(r.status());
  EXPECT_EQ(j->status, "failed");
  EXPECT_EQ(j->exit_code, 3);
  EXPECT_EQ(j->error, "NaN loss");
  EXPECT_FALSE(j->finished_at.empty());
  EXPECT_EQ(r->status, "failed");
  EXPECT_EQ(r->exit_code, 3);
  EXPECT_EQ(r->error, "NaN loss");
  EXPECT_FALSE(r->finished_at.empty());
  EXPECT_DOUBLE_EQ(r->progress, 0.5);
  EXPECT_EQ(json::parse(r->summary_json)["success_rate"], 0.4);
  EXPECT_EQ(store_->FinishJob(job, "succeeded", 0, "").code(), StatusCode::kFailedPrecondition);

  // A resume: a new job, the run live again, its first start kept.
  StatusOr<int64_t> resumed = store_->CreateJob(run, true);
  ASSERT_OK(resumed.status());
  EXPECT_EQ(store_->CreateJob(run, true).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(store_->CreateJob(9999, false).status().code(), StatusCode::kNotFound);
  EXPECT_TRUE(store_->GetJob(*resumed)->resume);
  r = store_->GetRun(run);
  EXPECT_EQ(r->status, "queued");
  EXPECT_TRUE(r->error.empty());
  EXPECT_TRUE(r->finished_at.empty());
  EXPECT_FALSE(r->exit_code.has_value());
  ASSERT_OK(store_->MarkJobRunning(*resumed, 5000));
  ASSERT_OK(store_->FinishJob(*resumed, "succeeded", 0, ""));
  r = store_->GetRun(run);
  EXPECT_EQ(r->status, "succeeded");
  EXPECT_EQ(r->started_at, first_start);
  EXPECT_EQ(r->exit_code, 0);
  EXPECT_TRUE(r->error.empty());

  // Cancelling a job that never started.
  int64_t other_job = 0;
  const int64_t other = NewRun("flight", "f", &other_job);
  ASSERT_OK(store_->FinishJob(other_job, "cancelled", std::nullopt, "cancelled by user"));
  EXPECT_EQ(store_->GetRun(other)->status, "cancelled");
  EXPECT_FALSE(store_->GetRun(other)->exit_code.has_value());

  ASSERT_OK(store_->SetRunOutcome(other, "collision"));
  EXPECT_EQ(store_->GetRun(other)->outcome, "collision");
  EXPECT_EQ(store_->SetRunOutcome(other, "crashed").code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->SetRunOutcome(9999, "landed").code(), StatusCode::kNotFound);
}

TEST_F(RunStoreTest, MarkInterruptedCatchesQueuedAndRunning) {
  int64_t queued_job = 0, running_job = 0, done_job = 0;
  const int64_t queued = NewRun("train", "q", &queued_job);
  const int64_t running = NewRun("eval", "r", &running_job);
  const int64_t done = NewRun("train", "d", &done_job);
  ASSERT_OK(store_->MarkJobRunning(running_job, 77));
  ASSERT_OK(store_->MarkJobRunning(done_job, 78));
  ASSERT_OK(store_->FinishJob(done_job, "succeeded", 0, ""));

  StatusOr<std::vector<int64_t>> hit = store_->MarkInterrupted("server restarted");
  ASSERT_OK(hit.status());
  EXPECT_EQ(*hit, (std::vector<int64_t>{queued, running}));
  for (int64_t id : {queued, running}) {
    StatusOr<RunRecord> r = store_->GetRun(id);
    EXPECT_EQ(r->status, "interrupted");
    EXPECT_EQ(r->error, "server restarted");
    EXPECT_FALSE(r->finished_at.empty());
  }
  for (int64_t id : {queued_job, running_job}) {
    StatusOr<JobRecord> j = store_->GetJob(id);
    EXPECT_EQ(j->status, "interrupted");
    EXPECT_EQ(j->error, "server restarted");
    EXPECT_FALSE(j->finished_at.empty());
  }
  EXPECT_EQ(store_->GetRun(done)->status, "succeeded");
  EXPECT_EQ(store_->GetJob(done_job)->status, "succeeded");
  hit = store_->MarkInterrupted("again");
  ASSERT_OK(hit.status());
  EXPECT_TRUE(hit->empty());
  // An interrupted run can be resumed.
  EXPECT_OK(store_->CreateJob(running, true).status());
}

TEST_F(RunStoreTest, DeleteRunCascades) {
  const int64_t parent = NewRun("train", "parent");
  StatusOr<std::pair<int64_t, int64_t>> child = store_->CreateRun("eval", "child", "{}", parent);
  ASSERT_OK(child.status());
  ASSERT_OK(store_->AppendEvents(
      parent, {Event(1, "episode", TrainEpisode(1, 1.0, 0.1)),
               Event(2, "trajectory", {{"episode", 1}, {"steps", json::array()}})}));
  ASSERT_OK(store_->PutCheckpoint(parent, 100, "{}", {1, 2, 3}));
  ASSERT_OK(store_->PutModel(parent, "{}", {4, 5}));
  ASSERT_OK(
      store_->AppendEvents(child->first, {Event(1, "eval_row", {{"agent", "iqn"}, {"n_obs", 4}})}));

  ASSERT_OK(store_->DeleteRun(parent));
  EXPECT_EQ(store_->GetRun(parent).status().code(), StatusCode::kNotFound);
  for (const char* table :
       {"jobs", "events", "episodes", "metrics", "trajectories", "checkpoints", "models"}) {
    StatusOr<std::vector<DbRow>> rows =
        db_->Query(std::string("SELECT COUNT(*) FROM ") + table + " WHERE run_id = ?1", {parent});
    ASSERT_OK(rows.status());
    EXPECT_EQ(AsInt(rows->at(0)[0]), 0) << table;
  }
  EXPECT_EQ(Count("events"), 1);  // the child's
  // The child stays, its parent link cleared; its own rows are untouched.
  StatusOr<RunRecord> c = store_->GetRun(child->first);
  ASSERT_OK(c.status());
  EXPECT_FALSE(c->parent_run.has_value());
  EXPECT_EQ(Count("eval_rows"), 1);
  EXPECT_EQ(store_->DeleteRun(parent).code(), StatusCode::kNotFound);
}

// ----- events --------------------------------------------------------------------------------

TEST_F(RunStoreTest, TrainingEpisodesFillEpisodesAndMetrics) {
  const int64_t run = NewRun();
  ASSERT_OK(store_->AppendEvents(
      run, {Event(1, "episode", TrainEpisode(1, -2.0, 0.9)), Event(2, "heartbeat", json::object()),
            Event(3, "episode", TrainEpisode(2, 3.5, 0.4))}));
  EXPECT_EQ(Count("events"), 3);
  StatusOr<int64_t> last = store_->LastEventSeq(run);
  ASSERT_OK(last.status());
  EXPECT_EQ(*last, 3);

  StatusOr<std::vector<std::string>> episodes = store_->Episodes(run, 10, 0);
  ASSERT_OK(episodes.status());
  ASSERT_EQ(episodes->size(), 2u);
  const json e2 = json::parse(episodes->at(1));
  EXPECT_EQ(e2["idx"], 2);
  EXPECT_EQ(e2["return"], 3.5);
  EXPECT_EQ(e2["outcome"], "reached");
  EXPECT_EQ(e2["steps"], 42);
  EXPECT_EQ(e2["frames"], 200);  // the rest of the event's data
  EXPECT_TRUE(e2["nav_time_s"].is_null());
  EXPECT_EQ(e2["agent"], "");

  StatusOr<std::vector<std::string>> keys = store_->MetricKeys(run);
  ASSERT_OK(keys.status());
  // Numeric fields only: not "episode" (the step), "outcome", "type" or the null frames_per_s.
  EXPECT_EQ(*keys, (std::vector<std::string>{"alpha", "epsilon", "frames", "loss", "return",
                                             "stage", "steps", "success_rate"}));
  StatusOr<std::vector<MetricPoint>> loss = store_->Metrics(run, "loss", 0, 100);
  ASSERT_OK(loss.status());
  ASSERT_EQ(loss->size(), 2u);
  EXPECT_EQ(loss->at(0).step, 1);
  EXPECT_DOUBLE_EQ(loss->at(0).value, 0.9);
  EXPECT_EQ(loss->at(1).step, 2);
  EXPECT_DOUBLE_EQ(loss->at(1).value, 0.4);
  StatusOr<std::vector<MetricPoint>> since = store_->Metrics(run, "return", 1, 100);
  ASSERT_OK(since.status());
  ASSERT_EQ(since->size(), 1u);
  EXPECT_EQ(since->at(0).step, 2);
  EXPECT_TRUE(store_->Metrics(run, "nothing", 0, 100)->empty());
  EXPECT_EQ(store_->Metrics(9999, "loss", 0, 100).status().code(), StatusCode::kNotFound);

  StatusOr<std::vector<StoredEvent>> events = store_->EventsSince(run, 1, 100);
  ASSERT_OK(events.status());
  ASSERT_EQ(events->size(), 2u);
  EXPECT_EQ(events->at(0).seq, 2);
  EXPECT_EQ(events->at(0).type, "heartbeat");
  EXPECT_EQ(events->at(0).data_json, "{}");
  EXPECT_GT(events->at(0).t, 1.6e9);  // "now" in unix seconds
  EXPECT_EQ(events->at(1).seq, 3);
  events = store_->EventsSince(run, 0, 0);  // limit clamped to 1
  ASSERT_OK(events.status());
  EXPECT_EQ(events->size(), 1u);
  EXPECT_EQ(store_->EventsSince(9999, 0, 10).status().code(), StatusCode::kNotFound);
}

TEST_F(RunStoreTest, EvaluationEventsFillEpisodesTrajectoriesAndRows) {
  const int64_t run = NewRun("eval", "table");
  std::vector<StoredEvent> batch;
  int64_t seq = 0;
  // Agents in the order the job gives them: "iqn" first, then "dqn"; n_obs not sorted.
  for (const char* agent : {"iqn", "dqn"}) {
    for (int n_obs : {8, 2}) {
      for (int episode = 1; episode <= 2; ++episode) {
        batch.push_back(Event(++seq, "eval_episode",
                              {{"agent", agent},
                               {"n_obs", n_obs},
                               {"episode", episode},
                               {"return", n_obs + 0.5 * episode},
                               {"outcome", "collision"},
                               {"steps", 10 * episode},
                               {"nav_time_s", nullptr},
                               {"mean_alpha", 0.3},
                               {"mean_rtv", 0.01}}));
        batch.push_back(Event(++seq, "trajectory",
                              {{"agent", agent},
                               {"n_obs", n_obs},
                               {"episode", episode},
                               {"steps", json::array({json{{"x", n_obs}, {"y", episode}}})}}));
      }
      batch.push_back(Event(++seq, "eval_row",
                            {{"agent", agent}, {"n_obs", n_obs}, {"success_rate", 0.1 * n_obs}}));
    }
  }
  ASSERT_OK(store_->AppendEvents(run, batch));
  EXPECT_EQ(Count("episodes"), 8);
  EXPECT_EQ(Count("trajectories"), 8);
  EXPECT_EQ(Count("metrics"), 0);  // evaluation episodes are not training curves

  StatusOr<std::vector<std::string>> episodes = store_->Episodes(run, 3, 2);
  ASSERT_OK(episodes.status());
  ASSERT_EQ(episodes->size(), 3u);
  const json third = json::parse(episodes->at(0));  // idx 3: iqn, n_obs 2, episode 1
  EXPECT_EQ(third["idx"], 3);
  EXPECT_EQ(third["agent"], "iqn");
  EXPECT_EQ(third["n_obs"], 2);
  EXPECT_EQ(third["episode"], 1);
  EXPECT_EQ(third["return"], 2.5);
  EXPECT_EQ(third["mean_alpha"], 0.3);
  EXPECT_TRUE(third["nav_time_s"].is_null());
  EXPECT_EQ(third["mean_rtv"], 0.01);

  // The trajectory of idx 6 is dqn, n_obs 8, episode 2.
  StatusOr<std::string> trajectory = store_->Trajectory(run, 6);
  ASSERT_OK(trajectory.status());
  const json t6 = json::parse(*trajectory);
  EXPECT_EQ(t6["agent"], "dqn");
  EXPECT_EQ(t6["n_obs"], 8);
  EXPECT_EQ(t6["episode"], 2);
  EXPECT_EQ(t6["steps"][0]["x"], 8);
  EXPECT_EQ(store_->Trajectory(run, 99).status().code(), StatusCode::kNotFound);

  // A repeated row replaces its data and keeps its place.
  ASSERT_OK(store_->AppendEvents(
      run, {Event(++seq, "eval_row", {{"agent", "iqn"}, {"n_obs", 8}, {"success_rate", 1.0}})}));
  StatusOr<std::vector<std::string>> rows = store_->EvalRows(run);
  ASSERT_OK(rows.status());
  ASSERT_EQ(rows->size(), 4u);
  std::vector<std::pair<std::string, int>> order;
  for (const std::string& row : *rows) {
    const json r = json::parse(row);
    order.emplace_back(r["agent"], r["n_obs"]);
  }
  EXPECT_EQ(order, (std::vector<std::pair<std::string, int>>{
                       {"iqn", 2}, {"iqn", 8}, {"dqn", 2}, {"dqn", 8}}));
  EXPECT_EQ(json::parse(rows->at(1))["success_rate"], 1.0);

  // A repeated evaluation episode (a resumed job) reuses its idx.
  ASSERT_OK(store_->AppendEvents(
      run, {Event(++seq, "eval_episode",
                  {{"agent", "iqn"}, {"n_obs", 8}, {"episode", 1}, {"return", 99.0}})}));
  EXPECT_EQ(Count("episodes"), 8);
  EXPECT_EQ(json::parse(store_->Episodes(run, 1, 0)->at(0))["return"], 99.0);
}

TEST_F(RunStoreTest, OnlyTopLevelNumbersBecomeMetrics) {
  const int64_t run = NewRun();
  const std::string data =
      R"({"episode": 4, "loss": 1.0, "nested": {"loss": 9, "deep": [1, {"x": 2}]},
          "list": [3, 4], "ok": true, "note": "7", "none": null, "big": 18446744073709551615,
          "loss": 2.5})";  // a repeated key: the last one counts
  ASSERT_OK(store_->AppendEvents(run, {EventText(1, "episode", data)}));
  StatusOr<std::vector<std::string>> keys = store_->MetricKeys(run);
  ASSERT_OK(keys.status());
  EXPECT_EQ(*keys, (std::vector<std::string>{"big", "loss"}));
  StatusOr<std::vector<MetricPoint>> loss = store_->Metrics(run, "loss", 0, 10);
  ASSERT_OK(loss.status());
  ASSERT_EQ(loss->size(), 1u);
  EXPECT_EQ(loss->at(0).step, 4);
  EXPECT_EQ(loss->at(0).value, 2.5);
  // The stored texts are the event's own.
  EXPECT_EQ(store_->EventsSince(run, 0, 10)->at(0).data_json, data);
  EXPECT_EQ(json::parse(store_->Episodes(run, 1, 0)->at(0))["nested"]["deep"][1]["x"], 2);
  // After the batch, foreign keys are enforced again.
  EXPECT_EQ(
      db_->Run("INSERT INTO events (run_id, seq, type, t, data) VALUES (999, 1, 'x', 0, '{}')")
          .status()
          .code(),
      StatusCode::kFailedPrecondition);
}

TEST_F(RunStoreTest, RepeatedEpisodesReplaceTheirRows) {
  const int64_t run = NewRun();
  ASSERT_OK(store_->AppendEvents(run, {Event(1, "episode", TrainEpisode(1, 1.0, 0.1)),
                                       Event(2, "episode", TrainEpisode(2, 2.0, 0.2)),
                                       Event(3, "episode", TrainEpisode(3, 3.0, 0.3))}));
  // A resumed job starts again from episode 2; one batch even repeats an episode.
  ASSERT_OK(store_->AppendEvents(run, {Event(4, "episode", TrainEpisode(2, 20.0, 2.0)),
                                       Event(5, "episode", TrainEpisode(3, 30.0, 3.0)),
                                       Event(6, "episode", TrainEpisode(4, 40.0, 4.0)),
                                       Event(7, "episode", TrainEpisode(4, 41.0, 4.1))}));
  EXPECT_EQ(Count("episodes"), 4);
  StatusOr<std::vector<MetricPoint>> loss = store_->Metrics(run, "loss", 0, 100);
  ASSERT_OK(loss.status());
  ASSERT_EQ(loss->size(), 4u);
  EXPECT_DOUBLE_EQ(loss->at(0).value, 0.1);
  EXPECT_DOUBLE_EQ(loss->at(1).value, 2.0);
  EXPECT_DOUBLE_EQ(loss->at(2).value, 3.0);
  EXPECT_DOUBLE_EQ(loss->at(3).value, 4.1);
  EXPECT_EQ(json::parse(store_->Episodes(run, 10, 0)->at(3))["return"], 41.0);
  EXPECT_EQ(Count("events"), 7);
}

TEST_F(RunStoreTest, HeldoutChecksBecomeMetricsAtTheirEpisode) {
  const int64_t run = NewRun();
  const auto check = [](int episode, double success6) {
    return json{{"type", "heldout"},    {"episode", episode},    {"frames", 20000},
                {"agent", "IQN(1.0)"},  {"rows", json::array()}, {"success_n6", success6},
                {"collision_n6", 0.25}, {"timeout_n6", 0.1},     {"success_n12", nullptr}};
  };
  ASSERT_OK(store_->AppendEvents(
      run, {Event(1, "episode", TrainEpisode(1, 1.0, 0.1)), Event(2, "heldout", check(1, 0.5)),
            Event(3, "heldout", check(7, 0.6))}));
  StatusOr<std::vector<MetricPoint>> s6 = store_->Metrics(run, "heldout_success_n6", 0, 100);
  ASSERT_OK(s6.status());
  ASSERT_EQ(s6->size(), 2u);
  EXPECT_EQ(s6->at(0).step, 1);
  EXPECT_DOUBLE_EQ(s6->at(1).value, 0.6);
  EXPECT_EQ(store_->Metrics(run, "heldout_collision_n6", 0, 100)->size(), 2u);
  // Neither the null rate nor the frames, agent or rows become metrics.
  EXPECT_TRUE(store_->Metrics(run, "heldout_success_n12", 0, 100)->empty());
  EXPECT_TRUE(store_->Metrics(run, "heldout_frames", 0, 100)->empty());
  // A resumed job repeats a check: it replaces the point.
  ASSERT_OK(store_->AppendEvents(run, {Event(4, "heldout", check(7, 0.7))}));
  s6 = store_->Metrics(run, "heldout_success_n6", 0, 100);
  ASSERT_EQ(s6->size(), 2u);
  EXPECT_DOUBLE_EQ(s6->at(1).value, 0.7);
}

TEST_F(RunStoreTest, TrainingTrajectoryIsKeyedByEpisode) {
  const int64_t run = NewRun();
  const json steps = json::array({json{{"x", 1.0}, {"y", 2.0}}, json{{"x", 1.5}, {"y", 2.5}}});
  ASSERT_OK(
      store_->AppendEvents(run, {Event(1, "trajectory", {{"episode", 17}, {"steps", steps}})}));
  StatusOr<std::string> t = store_->Trajectory(run, 17);
  ASSERT_OK(t.status());
  EXPECT_EQ(json::parse(*t)["steps"], steps);
}

TEST_F(RunStoreTest, OneBadEventWritesNothingOfItsBatch) {
  const int64_t run = NewRun();
  ASSERT_OK(store_->AppendEvents(run, {Event(1, "episode", TrainEpisode(1, 1.0, 0.5))}));
  const int64_t events = Count("events"), metrics = Count("metrics");

  struct Case {
    StoredEvent bad;
    std::string field;
  };
  // What the store itself checks; the fields of each type are the job protocol's reader's
  // (job_event_test.cc).
  const std::vector<Case> cases = {
      {Raw(3, "episode", "{\"episode\": 2, "), "events[1].data"},  // truncated
      {Raw(3, "episode", "[1, 2]"), "events[1].data"},
      {Raw(3, "episode", "5"), "events[1].data"},
      {Raw(3, "log", "[]"), "events[1].data"},
      {Raw(3, "log", ""), "events[1].data"},
      {Raw(3, "episode", R"({"episode": 2} trailing)"), "events[1].data"},
      {Event(3, "trajectory",
             {{"agent", "iqn"}, {"n_obs", 2}, {"episode", 9}, {"steps", json::array()}}),
       "events[1].data.episode"},  // no such evaluation episode
      {Raw(3, "", "{}"), "events[1].type"},
      {Raw(2, "log", "{}"), "events[1].seq"},  // not above the batch's previous seq
  };
  for (const Case& c : cases) {
    const std::vector<StoredEvent> batch = {Event(2, "episode", TrainEpisode(2, 2.0, 0.4)), c.bad,
                                            Event(4, "episode", TrainEpisode(3, 3.0, 0.3))};
    Status status = store_->AppendEvents(run, batch);
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << c.bad.data_json;
    EXPECT_EQ(status.field(), c.field) << status.ToString();
    EXPECT_EQ(Count("events"), events) << c.bad.data_json;
    EXPECT_EQ(Count("metrics"), metrics);
    EXPECT_EQ(Count("episodes"), 1);
    EXPECT_EQ(Count("trajectories"), 0);
    EXPECT_EQ(Count("eval_rows"), 0);
  }
  EXPECT_EQ(*store_->LastEventSeq(run), 1);
  EXPECT_EQ(store_->AppendEvents(9999, {Event(1, "log", json::object())}).code(),
            StatusCode::kNotFound);
}

TEST_F(RunStoreTest, SeqMustIncrease) {
  const int64_t run = NewRun();
  ASSERT_OK(store_->AppendEvents(run, {Event(5, "log", json::object())}));
  EXPECT_EQ(store_->AppendEvents(run, {Event(5, "log", json::object())}).code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->AppendEvents(run, {Event(4, "log", json::object())}).code(),
            StatusCode::kInvalidArgument);
  EXPECT_OK(store_->AppendEvents(run, {Event(9, "log", json::object())}));  // gaps are fine
  EXPECT_EQ(*store_->LastEventSeq(run), 9);
  EXPECT_OK(store_->AppendEvents(run, {}));
  // Each run has its own sequence.
  const int64_t other = NewRun();
  EXPECT_EQ(*store_->LastEventSeq(other), 0);
  EXPECT_OK(store_->AppendEvents(other, {Event(1, "log", json::object())}));
}

TEST_F(RunStoreTest, MetricsDecimationKeepsExtremesWithinBudget) {
  const int64_t run = NewRun();
  // A smooth curve with two spikes inside buckets, a duplicate-free step axis, some nulls.
  const int n = 5000;
  std::vector<StoredEvent> batch;
  for (int i = 1; i <= n; ++i) {
    double loss = 1.0 + std::sin(i / 300.0);
    if (i == 2345) loss = 50.0;   // the global max
    if (i == 4321) loss = -20.0;  // the global min
    json e = TrainEpisode(i, 0.0, loss);
    batch.push_back(Event(i, "episode", e));
  }
  ASSERT_OK(store_->AppendEvents(run, batch));

  StatusOr<std::vector<MetricPoint>> full = store_->Metrics(run, "loss", 0, 100000);
  ASSERT_OK(full.status());
  ASSERT_EQ(full->size(), static_cast<size_t>(n));

  for (int max_points : {2, 3, 4, 5, 7, 10, 99, 300, 1000, 4999}) {
    StatusOr<std::vector<MetricPoint>> pts = store_->Metrics(run, "loss", 0, max_points);
    ASSERT_OK(pts.status());
    EXPECT_LE(pts->size(), static_cast<size_t>(max_points)) << max_points;
    EXPECT_GE(pts->size(), 2u);
    bool has_max = false, has_min = false;
    for (size_t i = 0; i < pts->size(); ++i) {
      if (i > 0) {
        EXPECT_LT(pts->at(i - 1).step, pts->at(i).step) << max_points;
      }
      has_max |= pts->at(i).step == 2345 && pts->at(i).value == 50.0;
      has_min |= pts->at(i).step == 4321 && pts->at(i).value == -20.0;
    }
    EXPECT_TRUE(has_max) << max_points;
    EXPECT_TRUE(has_min) << max_points;
    if (max_points >= 4) {
      EXPECT_EQ(pts->back().step, n) << max_points;  // the newest value
    }
  }
  // since= and max_points clamping.
  StatusOr<std::vector<MetricPoint>> tail = store_->Metrics(run, "loss", n - 10, 0);
  ASSERT_OK(tail.status());
  EXPECT_LE(tail->size(), 2u);
  StatusOr<std::vector<MetricPoint>> recent = store_->Metrics(run, "loss", n - 10, 1000);
  ASSERT_OK(recent.status());
  ASSERT_EQ(recent->size(), 10u);
  EXPECT_EQ(recent->front().step, n - 9);
}

// ----- checkpoints, models, job events --------------------------------------------------------

TEST_F(RunStoreTest, LatestCheckpointHasTheMostFrames) {
  const int64_t run = NewRun();
  int64_t frames = -1;
  EXPECT_EQ(store_->LatestCheckpoint(run, &frames).status().code(), StatusCode::kNotFound);
  ASSERT_OK(store_->PutCheckpoint(run, 2000, R"({"frames": 2000})", {2, 2}));
  ASSERT_OK(store_->PutCheckpoint(run, 10000, R"({"frames": 10000})", {10, 0, 255}));
  ASSERT_OK(store_->PutCheckpoint(run, 5000, R"({"frames": 5000})", {5}));
  StatusOr<std::vector<uint8_t>> latest = store_->LatestCheckpoint(run, &frames);
  ASSERT_OK(latest.status());
  EXPECT_EQ(frames, 10000);
  EXPECT_EQ(*latest, (std::vector<uint8_t>{10, 0, 255}));
  EXPECT_OK(store_->LatestCheckpoint(run, nullptr).status());
  EXPECT_EQ(store_->PutCheckpoint(run, 1, "{}", {}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->PutCheckpoint(run, 1, "nope", {1}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->PutCheckpoint(9999, 1, "{}", {1}).code(), StatusCode::kNotFound);
}

TEST_F(RunStoreTest, ModelRoundTrip) {
  const int64_t run = NewRun();
  EXPECT_EQ(store_->GetModel(run).status().code(), StatusCode::kNotFound);
  std::vector<uint8_t> bytes(300000);
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<uint8_t>(i * 7919 % 251);
  ASSERT_OK(store_->PutModel(run, R"({"format": 1})", bytes));
  StatusOr<std::vector<uint8_t>> back = store_->GetModel(run);
  ASSERT_OK(back.status());
  EXPECT_EQ(*back, bytes);
  ASSERT_OK(store_->PutModel(run, R"({"format": 1})", {1, 2, 3}));  // replaced
  EXPECT_EQ(*store_->GetModel(run), (std::vector<uint8_t>{1, 2, 3}));
}

TEST_F(RunStoreTest, JobEventsHaveIncreasingSeq) {
  int64_t job = 0;
  const int64_t run = NewRun("train", "j", &job);
  StatusOr<int64_t> a = store_->AppendJobEvent(job, run, "status", R"({"status": "queued"})");
  StatusOr<int64_t> b = store_->AppendJobEvent(job, run, "status", R"({"status": "running"})");
  StatusOr<int64_t> c = store_->AppendJobEvent(0, 0, "server", R"({"started": true})");
  ASSERT_OK(a.status());
  ASSERT_OK(b.status());
  ASSERT_OK(c.status());
  EXPECT_LT(*a, *b);
  EXPECT_LT(*b, *c);
  EXPECT_EQ(store_->AppendJobEvent(job, run, "", "{}").status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(store_->AppendJobEvent(job, run, "status", "{").status().code(),
            StatusCode::kInvalidArgument);

  StatusOr<std::vector<StoredEvent>> since = store_->JobEventsSince(*a, 100);
  ASSERT_OK(since.status());
  ASSERT_EQ(since->size(), 2u);
  EXPECT_EQ(since->at(0).seq, *b);
  EXPECT_EQ(since->at(0).type, "status");
  EXPECT_EQ(json::parse(since->at(0).data_json)["status"], "running");
  EXPECT_EQ(since->at(1).seq, *c);
  EXPECT_EQ(store_->JobEventsSince(0, 1)->size(), 1u);
  // AUTOINCREMENT: a deleted run's events stay and seq never goes back.
  ASSERT_OK(store_->DeleteRun(run));
  StatusOr<int64_t> d = store_->AppendJobEvent(0, 0, "server", "{}");
  ASSERT_OK(d.status());
  EXPECT_GT(*d, *c);
  EXPECT_EQ(store_->JobEventsSince(0, 100)->size(), 4u);
}

// ----- concurrency and the benchmark ----------------------------------------------------------

TEST_F(RunStoreTest, TwoThreadsAppendingToDifferentRunsStoreEverything) {
  const int64_t run_a = NewRun("train", "a"), run_b = NewRun("train", "b");
  constexpr int kBatches = 40, kPerBatch = 25;
  auto writer = [this](int64_t run, Status* result) {
    int64_t seq = 0;
    for (int b = 0; b < kBatches; ++b) {
      std::vector<StoredEvent> batch;
      for (int i = 0; i < kPerBatch; ++i) {
        ++seq;
        batch.push_back(Event(seq, "episode", TrainEpisode(seq, 1.0, 0.5)));
      }
      Status s = store_->AppendEvents(run, batch);
      if (!s.ok()) {
        *result = s;
        return;
      }
      // Interleave reads with the other thread's writes.
      StatusOr<std::vector<MetricPoint>> pts = store_->Metrics(run, "loss", seq - 5, 10);
      if (!pts.ok()) {
        *result = pts.status();
        return;
      }
    }
  };
  Status result_a, result_b;
  std::thread ta(writer, run_a, &result_a);
  std::thread tb(writer, run_b, &result_b);
  ta.join();
  tb.join();
  ASSERT_OK(result_a);
  ASSERT_OK(result_b);
  const int64_t per_run = kBatches * kPerBatch;
  for (int64_t run : {run_a, run_b}) {
    EXPECT_EQ(*store_->LastEventSeq(run), per_run);
    StatusOr<std::vector<StoredEvent>> all = store_->EventsSince(run, 0, 10000);
    ASSERT_OK(all.status());
    EXPECT_EQ(all->size(), static_cast<size_t>(per_run));
    EXPECT_EQ(store_->Metrics(run, "loss", 0, 100000)->size(), static_cast<size_t>(per_run));
  }
  EXPECT_EQ(Count("episodes"), 2 * per_run);
}

TEST(StoreBench, EventIngestRuns) {
  TempDir dir;
  std::string error;
  // The default schema folder is the source tree's, where this test was built.
  EXPECT_GT(bench::BenchEventIngest(dir.File("full.db"), 2000, 500, "episode", "", &error), 0.0)
      << error;
  EXPECT_GT(bench::BenchEventIngest(dir.File("plain.db"), 1000, 300, "log", "", &error), 0.0)
      << error;
  // Its databases hold what it claims.
  auto count = [&dir](const std::string& file, const std::string& table) -> int64_t {
    std::unique_ptr<Db> db = testing_util::OpenMigrated(dir.File(file));
    if (db == nullptr) return -1;
    StatusOr<std::vector<DbRow>> rows = db->Query("SELECT COUNT(*) FROM " + table);
    return rows.ok() ? AsInt(rows->at(0)[0]) : -1;
  };
  EXPECT_EQ(count("full.db", "events"), 2000);
  EXPECT_EQ(count("full.db", "episodes"), 2000);
  EXPECT_EQ(count("plain.db", "events"), 1000);
  EXPECT_EQ(count("plain.db", "episodes"), 0);
  error.clear();
  EXPECT_LT(bench::BenchEventIngest(dir.File("bad.db"), 10, 5, "episode", dir.File("none"), &error),
            0.0);
  EXPECT_FALSE(error.empty());
}

}  // namespace
}  // namespace server
