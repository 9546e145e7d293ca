// JobRunner driving the real `artiqn run-job`: a tiny training to the end, an evaluation of its
// model, cancel by signal and by command (each with a final checkpoint), a job killed from
// outside beside one that keeps running, and refused specs.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <signal.h>

#include <nlohmann/json.hpp>

#include "server/jobs/job_event.h"
#include "server/jobs/job_runner.h"
#include "tests/server/jobs/job_test_util.h"

namespace server {
namespace {

using nlohmann::json;
using testing_util::Recorder;
using testing_util::TempDir;

json TinyTrainConfig(int64_t frames) {
  json config = json::parse(R"({"net": {"hidden": 16, "n_cos": 8}, "n_taus": 4, "n_target_taus": 4,
    "k_policy": 8, "batch_size": 8, "replay_capacity": 1000, "threads": 1,
    "checkpoint_every_frames": 200})");
  config["frames"] = frames;
  return config;
}

// The lines of a job as the server reads them, heartbeats left out. Every line a real child
// writes must pass the server's reader with a type it knows.
std::vector<json> Events(Recorder* rec, int64_t job) {
  std::vector<json> out;
  for (const std::string& line : rec->lines(job)) {
    engine::StatusOr<JobEvent> event = ParseJobEvent(line);
    EXPECT_TRUE(event.ok()) << event.status().ToString() << ": " << line.substr(0, 200);
    if (!event.ok()) continue;
    EXPECT_NE(event->type, job_protocol::EventType::kUnknown) << line.substr(0, 200);
    if (event->type != job_protocol::EventType::kHeartbeat) out.push_back(std::move(event->data));
  }
  return out;
}

std::vector<std::string> Types(const std::vector<json>& events) {
  std::vector<std::string> out;
  for (const json& e : events) out.push_back(e.value("type", "?"));
  return out;
}

// A stopped training's last checkpoint holds the frame it stopped at. It is the stop's own, or,
// when the stop came right after a periodic checkpoint at that frame, that one (no second
// checkpoint of the same frame is written).
void ExpectCheckpointAtTheStop(const std::vector<json>& events) {
  const json* last = nullptr;
  for (const json& e : events) {
    if (e["type"] == "checkpoint") last = &e;
  }
  ASSERT_NE(last, nullptr);
  EXPECT_EQ((*last)["frames"], events.back()["frames"]);
  EXPECT_TRUE(std::filesystem::exists((*last)["path"].get<std::string>()));
}

int Count(const std::vector<std::string>& types, const std::string& type) {
  return static_cast<int>(std::count(types.begin(), types.end(), type));
}

class RunJobTest : public ::testing::Test {
 protected:
  void TearDown() override { EXPECT_TRUE(rec_.errors().empty()) << rec_.errors().front(); }

  JobRunnerOptions Options(int max_jobs = 2) {
    JobRunnerOptions o;
    o.binary = ARTIQN_BINARY;
    o.work_dir = dir_.path() + "/work";
    o.max_jobs = max_jobs;
    o.heartbeat_timeout_s = 30.0;
    o.cancel_grace_s = 30.0;
    return o;
  }
  std::string OutDir(int64_t id) { return dir_.path() + "/out-" + std::to_string(id); }
  JobLaunch Train(int64_t id, int64_t frames) {
    return Launch(id, {{"job_id", id},
                       {"run_id", id},
                       {"kind", "train"},
                       {"config", TinyTrainConfig(frames)},
                       {"out_dir", OutDir(id)},
                       {"heartbeat_s", 0.5}});
  }
  static JobLaunch Launch(int64_t id, const json& spec) {
    JobLaunch l;
    l.job_id = id;
    l.run_id = id;
    l.spec_json = spec.dump();
    return l;
  }
  // Trains a tiny model in job `id` and returns its path.
  std::string TrainTinyModel(JobRunner* runner, int64_t id) {
    runner->Submit(Train(id, 600));
    EXPECT_TRUE(rec_.WaitFinished(id));
    EXPECT_EQ(rec_.finished(id).status, "succeeded") << rec_.finished(id).error;
    return OutDir(id) + "/model.model";
  }

  TempDir dir_;
  Recorder rec_;
};

TEST_F(RunJobTest, TrainingRunsToSucceededWithEventsInOrder) {
  JobRunner runner(Options(), rec_.Callbacks());
  runner.Submit(Train(1, 600));
  ASSERT_TRUE(rec_.WaitFinished(1));
  EXPECT_EQ(rec_.finished(1).status, "succeeded") << rec_.finished(1).error;
  EXPECT_EQ(rec_.finished(1).exit_code, 0);

  const std::vector<json> events = Events(&rec_, 1);
  const std::vector<std::string> types = Types(events);
  ASSERT_GE(types.size(), 5u);
  EXPECT_EQ(types.front(), "started");
  EXPECT_EQ(events.front()["kind"], "train");
  EXPECT_EQ(events.front()["pid"], rec_.pid(1));
  EXPECT_EQ(types[1], "episode");
  // started, then episodes and checkpoints, then model, then done.
  const size_t n = types.size();
  for (size_t i = 1; i + 2 < n; ++i)
    EXPECT_TRUE(types[i] == "episode" || types[i] == "checkpoint") << i << ": " << types[i];
  EXPECT_EQ(types[n - 2], "model");
  EXPECT_EQ(types[n - 1], "done");
  EXPECT_GE(Count(types, "checkpoint"), 2);

  int64_t last_frames = 0;
  for (const json& e : events) {
    if (e["type"] == "episode") {
      EXPECT_GT(e["frames"].get<int64_t>(), last_frames);
      last_frames = e["frames"].get<int64_t>();
    }
    if (e["type"] == "checkpoint") {
      EXPECT_TRUE(std::filesystem::exists(e["path"].get<std::string>())) << e.dump();
      EXPECT_EQ(e["path"],
                OutDir(1) + "/checkpoint-" + std::to_string(e["frames"].get<int64_t>()) + ".ckpt");
    }
  }
  const json& model = events[n - 2];
  EXPECT_EQ(model["path"], OutDir(1) + "/model.model");
  EXPECT_TRUE(std::filesystem::exists(OutDir(1) + "/model.model"));
  EXPECT_EQ(model["header"]["frames"], 600);
  const json& done = events[n - 1];
  EXPECT_EQ(done["status"], "succeeded");
  EXPECT_EQ(done["frames"], 600);
  EXPECT_GE(done["episodes"].get<int64_t>(), 1);
  EXPECT_TRUE(done["wall_time_s"].is_number());
}

TEST_F(RunJobTest, TrainingResumesFromACheckpoint) {
  JobRunner runner(Options(), rec_.Callbacks());
  TrainTinyModel(&runner, 1);
  std::string first_checkpoint;
  int64_t first_frames = 0;
  for (const json& e : Events(&rec_, 1)) {
    if (e["type"] == "checkpoint" && first_checkpoint.empty()) {
      first_checkpoint = e["path"].get<std::string>();
      first_frames = e["frames"].get<int64_t>();
    }
  }
  ASSERT_FALSE(first_checkpoint.empty());
  ASSERT_LT(first_frames, 600);
  runner.Submit(Launch(
      2, {{"kind", "train"}, {"resume_checkpoint", first_checkpoint}, {"out_dir", OutDir(2)}}));
  ASSERT_TRUE(rec_.WaitFinished(2));
  EXPECT_EQ(rec_.finished(2).status, "succeeded") << rec_.finished(2).error;
  const std::vector<json> events = Events(&rec_, 2);
  ASSERT_GE(events.size(), 3u);
  EXPECT_GT(events[1]["frames"].get<int64_t>(), first_frames);  // continues, not from zero
  EXPECT_EQ(events.back()["type"], "done");
  EXPECT_EQ(events.back()["frames"], 600);
  EXPECT_TRUE(std::filesystem::exists(OutDir(2) + "/model.model"));
}

TEST_F(RunJobTest, EvaluationOfTheTrainedModel) {
  JobRunner runner(Options(), rec_.Callbacks());
  const std::string model = TrainTinyModel(&runner, 1);
  runner.Submit(Launch(2, {{"kind", "eval"},
                           {"config",
                            {{"iqn_model", model},
                             {"n_obs", json::array({2})},
                             {"episodes", 2},
                             {"seed", 5},
                             {"threads", 1}}}}));
  ASSERT_TRUE(rec_.WaitFinished(2));
  EXPECT_EQ(rec_.finished(2).status, "succeeded") << rec_.finished(2).error;

  const std::vector<json> events = Events(&rec_, 2);
  const std::vector<std::string> types = Types(events);
  // No DQN model: IQN at five alphas, ART-IQN, Oracle and Reactive, 1 n_obs x 2 episodes each.
  EXPECT_EQ(types.front(), "started");
  EXPECT_EQ(Count(types, "eval_episode"), 16);
  EXPECT_EQ(Count(types, "trajectory"), 16);
  EXPECT_EQ(Count(types, "eval_row"), 8);
  EXPECT_EQ(types.back(), "done");
  EXPECT_EQ(events.back()["status"], "succeeded");
  // Each episode is followed at once by its trajectory (same agent and episode); rows last.
  for (size_t i = 0; i + 1 < events.size(); ++i) {
    if (events[i]["type"] != "eval_episode") continue;
    ASSERT_EQ(events[i + 1]["type"], "trajectory") << i;
    EXPECT_EQ(events[i + 1]["agent"], events[i]["agent"]);
    EXPECT_EQ(events[i + 1]["episode"], events[i]["episode"]);
    EXPECT_TRUE(events[i + 1]["world"]["obstacles"].is_array());
  }
  std::vector<std::string> phases;
  for (const std::string& t : types)
    if (t != "heartbeat" && (phases.empty() || phases.back() != t)) phases.push_back(t);
  EXPECT_EQ(phases.back(), "done");
  EXPECT_EQ(phases[phases.size() - 2], "eval_row");
  for (const json& e : events) {
    if (e["type"] == "trajectory") {
      EXPECT_EQ(e["n_obs"], 2);
      ASSERT_FALSE(e["steps"].empty());
      const json& step = e["steps"][0];
      for (const char* key : {"t", "x", "y", "lasers", "action", "alpha", "rtv"})
        EXPECT_TRUE(step.contains(key)) << key;
    }
    if (e["type"] == "eval_row") {
      EXPECT_EQ(e["episodes"], 2);
      for (const char* key : {"success_rate", "detour_share", "line_blocked", "line_free"})
        EXPECT_TRUE(e.contains(key)) << key;
      EXPECT_EQ(e["line_blocked"]["episodes"].get<int>() + e["line_free"]["episodes"].get<int>(),
                2);
    }
    if (e["type"] == "eval_episode") {
      EXPECT_TRUE(e.contains("outcome"));
    }
  }
}

TEST_F(RunJobTest, EvaluationTracesCanCarryTheReturnDistribution) {
  JobRunner runner(Options(), rec_.Callbacks());
  const std::string model = TrainTinyModel(&runner, 1);
  runner.Submit(Launch(2, {{"kind", "eval"},
                           {"config",
                            {{"iqn_model", model},
                             {"n_obs", json::array({2})},
                             {"episodes", 1},
                             {"threads", 1},
                             {"trace_quantiles", true}}}}));
  ASSERT_TRUE(rec_.WaitFinished(2));
  EXPECT_EQ(rec_.finished(2).status, "succeeded") << rec_.finished(2).error;
  int trajectories = 0;
  for (const json& e : Events(&rec_, 2)) {
    if (e["type"] != "trajectory") continue;
    ++trajectories;
    const json& step = e["steps"][0];
    // The agents that do not learn have no return distribution to show.
    if (e["agent"] == "Oracle" || e["agent"] == "Reactive") {
      EXPECT_FALSE(step.contains("quantiles")) << step.dump();
      continue;
    }
    ASSERT_TRUE(step.contains("quantiles")) << step.dump();
    EXPECT_EQ(step["q"].size(), 12u);
    EXPECT_EQ(step["quantiles"].size(), 12u * step["taus"].size());
    EXPECT_FALSE(step["taus"].empty());
  }
  EXPECT_EQ(trajectories, 8);  // IQN at five alphas, ART-IQN, Oracle and Reactive
}

TEST_F(RunJobTest, CancelStopsATrainingWithAFinalCheckpoint) {
  JobRunner runner(Options(), rec_.Callbacks());
  runner.Submit(Train(1, 10000000));
  ASSERT_TRUE(rec_.WaitLineType(1, "episode"));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(runner.Cancel(1));
  ASSERT_TRUE(rec_.WaitFinished(1));
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(rec_.finished(1).status, "cancelled");
  EXPECT_EQ(rec_.finished(1).exit_code, 3);
  EXPECT_EQ(rec_.finished(1).error, "cancelled by request");  // not killed after the grace
  EXPECT_LT(elapsed, 30.0);

  const std::vector<json> events = Events(&rec_, 1);
  const std::vector<std::string> types = Types(events);
  ASSERT_GE(types.size(), 4u);
  EXPECT_EQ(types.back(), "done");
  EXPECT_EQ(events.back()["status"], "cancelled");
  EXPECT_EQ(types[types.size() - 2], "model");
  ExpectCheckpointAtTheStop(events);
}

TEST_F(RunJobTest, CancelCommandStopsATrainingLikeCancel) {
  JobRunner runner(Options(), rec_.Callbacks());
  runner.Submit(Train(1, 10000000));
  ASSERT_TRUE(rec_.WaitLineType(1, "episode"));
  EXPECT_TRUE(runner.SendCommand(1, R"({"op":"fly-to-the-moon"})"));
  ASSERT_TRUE(rec_.WaitLineType(1, "warning"));
  EXPECT_TRUE(runner.SendCommand(1, R"({"op":"cancel"})"));
  ASSERT_TRUE(rec_.WaitFinished(1));
  EXPECT_EQ(rec_.finished(1).status, "cancelled");
  EXPECT_EQ(rec_.finished(1).exit_code, 3);

  const std::vector<json> events = Events(&rec_, 1);
  const std::vector<std::string> types = Types(events);
  EXPECT_EQ(types.back(), "done");
  EXPECT_EQ(events.back()["status"], "cancelled");
  ExpectCheckpointAtTheStop(events);
  for (const json& e : events) {
    if (e["type"] == "warning") {
      EXPECT_NE(e["message"].get<std::string>().find("unknown op"), std::string::npos) << e.dump();
    }
  }
}

TEST_F(RunJobTest, CancelDuringAnEvaluation) {
  JobRunner runner(Options(), rec_.Callbacks());
  const std::string model = TrainTinyModel(&runner, 1);
  runner.Submit(Launch(2, {{"kind", "eval"},
                           {"config",
                            {{"iqn_model", model},
                             {"n_obs", json::array({2, 6, 12})},
                             {"episodes", 100000},
                             {"threads", 1},
                             {"trace", false}}}}));
  ASSERT_TRUE(rec_.WaitLineType(2, "eval_episode"));
  EXPECT_TRUE(runner.Cancel(2));
  ASSERT_TRUE(rec_.WaitFinished(2));
  EXPECT_EQ(rec_.finished(2).status, "cancelled");
  EXPECT_EQ(rec_.finished(2).exit_code, 3);
  EXPECT_EQ(rec_.finished(2).error, "cancelled by request");
  const std::vector<json> events = Events(&rec_, 2);
  EXPECT_EQ(events.back()["type"], "done");
  EXPECT_EQ(events.back()["status"], "cancelled");
}

TEST_F(RunJobTest, JobKilledFromOutsideFailsAndOthersKeepRunning) {
  JobRunner runner(Options(/*max_jobs=*/2), rec_.Callbacks());
  runner.Submit(Train(1, 10000000));
  runner.Submit(Train(2, 10000000));
  ASSERT_TRUE(rec_.WaitLineType(1, "episode"));
  ASSERT_TRUE(rec_.WaitLineType(2, "episode"));
  ASSERT_EQ(kill(static_cast<pid_t>(rec_.pid(1)), SIGKILL), 0);
  ASSERT_TRUE(rec_.WaitFinished(1));
  EXPECT_EQ(rec_.finished(1).status, "failed");
  EXPECT_EQ(rec_.finished(1).exit_code, 128 + 9);
  EXPECT_EQ(rec_.finished(1).error, "killed by signal 9 (SIGKILL)");

  // Job 2 goes on: more episodes arrive after job 1 ended, and a new job runs beside it.
  const size_t lines_then = rec_.lines(2).size();
  EXPECT_TRUE(testing_util::PollUntil([&] { return rec_.lines(2).size() > lines_then + 5; }));
  EXPECT_FALSE(rec_.has_finished(2));
  runner.Submit(Train(3, 600));
  ASSERT_TRUE(rec_.WaitFinished(3));
  EXPECT_EQ(rec_.finished(3).status, "succeeded") << rec_.finished(3).error;
  EXPECT_TRUE(runner.Cancel(2));
  ASSERT_TRUE(rec_.WaitFinished(2));
  EXPECT_EQ(rec_.finished(2).status, "cancelled");
  EXPECT_EQ(rec_.finished(2).exit_code, 3);
}

TEST_F(RunJobTest, BadSpecsExitTwoWithAnErrorEvent) {
  JobRunner runner(Options(/*max_jobs=*/4), rec_.Callbacks());
  runner.Submit(Launch(1, {{"kind", "nope"}}));
  runner.Submit(Launch(2, {{"kind", "train"}, {"config", {{"frames", "many"}}}}));
  runner.Submit(
      Launch(3, {{"kind", "eval"}, {"config", {{"n_obs", json::array({2})}, {"episodes", 2}}}}));
  JobLaunch not_json;
  not_json.job_id = 4;
  not_json.spec_json = "{kind: train";
  runner.Submit(not_json);
  const std::vector<std::pair<int64_t, std::string>> want = {
      {1, "kind"}, {2, "config.frames"}, {3, "config.iqn_model"}, {4, "--spec"}};
  for (const auto& [id, field] : want) {
    ASSERT_TRUE(rec_.WaitFinished(id)) << id;
    EXPECT_EQ(rec_.finished(id).status, "failed") << id;
    EXPECT_EQ(rec_.finished(id).exit_code, 2) << id;
    EXPECT_NE(
        rec_.finished(id).error.find("exit code 2: artiqn run-job: invalid_argument: " + field),
        std::string::npos)
        << rec_.finished(id).error;
    const std::vector<json> events = Events(&rec_, id);
    ASSERT_EQ(events.size(), 2u) << id;
    EXPECT_EQ(events[0]["type"], "started");
    EXPECT_EQ(events[1]["type"], "error");
    EXPECT_EQ(events[1]["field"], field);
  }
}

}  // namespace
}  // namespace server
