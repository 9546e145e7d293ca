// The artiqn binary end to end: real processes, real files, the JSON shapes later tools rely on,
// and clear refusals of bad input.
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "engine/blob.h"
#include "engine/rl/model.h"
#include "engine/rl/trainer.h"
#include "tests/testutil/read_file.h"
#include "tests/testutil/temp_dir.h"
#include "tests/testutil/wait_until.h"

namespace {

using nlohmann::json;

struct Result {
  int exit_code = -1;
  std::string out, err;
};

using testutil::ReadFile;

std::string Dir() {
  static const std::string dir = testutil::MakeTempDir("artiqn_cli_test");
  return dir;
}

Result RunArtiqn(const std::string& args) {
  const std::string out = Dir() + "/stdout", err = Dir() + "/stderr";
  const std::string cmd = std::string(ARTIQN_BINARY) + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  Result r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  return r;
}

std::string TinyConfig() {
  const std::string path = Dir() + "/tiny.json";
  std::ofstream(path) << R"({"net": {"hidden": 16, "n_cos": 8}, "n_taus": 4, "n_target_taus": 4,
    "k_policy": 8, "batch_size": 8, "replay_capacity": 1000, "threads": 1,
    "checkpoint_every_frames": 200})";
  return path;
}

const std::string& TrainedModel() {
  static const std::string model = [] {
    const std::string m = Dir() + "/tiny.model";
    const Result r =
        RunArtiqn("train --config " + TinyConfig() + " --frames 400 --seed 2 --quiet --out " + m +
                  " --events " + Dir() + "/events.jsonl");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return m;
  }();
  return model;
}

TEST(Cli, HelpListsTheSubcommands) {
  const Result r = RunArtiqn("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* sub : {"train", "eval", "decide", "bench"})
    EXPECT_NE(r.out.find(sub), std::string::npos) << sub;
}

TEST(Cli, TrainRefusesAnUnknownPresetNamingTheEngineList) {
  // The engine owns the list of presets; the CLI must report it, the lab preset included.
  const Result r = RunArtiqn("train --preset labs --frames 10 --quiet --out /dev/null");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("preset: must be \"paper\", \"reference\" or \"lab\""), std::string::npos)
      << r.err;
}

TEST(Cli, TrainWritesAModelAndJsonLinesEvents) {
  TrainedModel();
  std::ifstream in(Dir() + "/events.jsonl");
  std::string line;
  int episodes = 0;
  bool done = false;
  while (std::getline(in, line)) {
    const json e = json::parse(line);
    if (e["type"] == "episode") {
      ++episodes;
      for (const char* key : {"episode", "return", "outcome", "steps", "alpha", "epsilon", "loss",
                              "stage", "frames_per_s"})
        EXPECT_TRUE(e.contains(key)) << key;
    }
    if (e["type"] == "done") done = e["status"] == "succeeded" && e["frames"] == 400;
  }
  EXPECT_GT(episodes, 0);
  EXPECT_TRUE(done);
}

// --best-out keeps the network of the best held-out check (the later one on ties), with the
// check's score in its header; --out stays the run's last network.
TEST(Cli, BestOutKeepsTheNetworkOfTheBestHeldoutCheck) {
  const std::string config = Dir() + "/heldout.json";
  std::ofstream(config) << R"({"preset": "reference", "net": {"hidden": 16, "n_cos": 8},
    "n_taus": 4, "n_target_taus": 4, "k_policy": 8, "batch_size": 8, "replay_capacity": 1000,
    "threads": 1, "heldout_every_frames": 300, "heldout_episodes": 4, "obs_history": 2})";
  const std::string last = Dir() + "/last.model", best = Dir() + "/best.model";
  const std::string events = Dir() + "/best-events.jsonl";
  const Result r = RunArtiqn("train --config " + config + " --frames 1200 --seed 4 --quiet --out " +
                             last + " --best-out " + best + " --events " + events);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(events);
  std::string line;
  double best_score = -1.0;
  int64_t best_frames = -1;
  int checks = 0;
  while (std::getline(in, line)) {
    const json e = json::parse(line);
    if (e["type"] != "heldout") continue;
    ++checks;
    const double score = (e["success_n6"].get<double>() + e["success_n12"].get<double>()) / 2.0;
    if (score >= best_score) {
      best_score = score;
      best_frames = e["frames"].get<int64_t>();
    }
  }
  ASSERT_GE(checks, 3);
  engine::StatusOr<engine::Model> kept = engine::LoadModel(best);
  ASSERT_TRUE(kept.ok()) << kept.status().ToString();
  ASSERT_TRUE(kept->info.selection.has_value());
  EXPECT_EQ(kept->info.frames, best_frames);
  EXPECT_NEAR(kept->info.selection->heldout_success, best_score, 1e-9);
  EXPECT_EQ(kept->info.selection->heldout_seed, 4242u);
  EXPECT_EQ(kept->info.selection->final_frames, 1200);
  EXPECT_EQ(kept->info.net.obs_dim, 2 * engine::kObsDim);
  engine::StatusOr<engine::Model> final_model = engine::LoadModel(last);
  ASSERT_TRUE(final_model.ok());
  EXPECT_EQ(final_model->info.frames, 1200);
  EXPECT_FALSE(final_model->info.selection.has_value());
  // A memory model evaluates like any other.
  const Result ev = RunArtiqn("eval --iqn " + best +
                              " --agents 'IQN(1.0),ART-IQN' --n-obs 2 --episodes 3 --quiet --json");
  ASSERT_EQ(ev.exit_code, 0) << ev.err;
  EXPECT_EQ(json::parse(ev.out)["rows"].size(), 2u);
}

TEST(Cli, EvalPrintsTheTableRows) {
  const Result r =
      RunArtiqn("eval --iqn " + TrainedModel() + " --n-obs 2,6 --episodes 3 --json --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json report = json::parse(r.out);
  // 5 fixed alphas, ART, Oracle and Reactive, x 2 n_obs.
  ASSERT_EQ(report["rows"].size(), 8u * 2u);
  const json& row = report["rows"][0];
  EXPECT_EQ(row["agent"], "IQN(0.1)");
  EXPECT_EQ(row["n_obs"], 2);
  EXPECT_EQ(row["episodes"], 3);
  for (const char* key : {"return_mean", "return_sd", "success_rate", "collision_rate",
                          "timeout_rate", "success_ci", "collision_ci", "nav_time_s", "nav_time_sd",
                          "successes", "detours", "detour_share", "line_blocked", "line_free"})
    EXPECT_TRUE(row.contains(key)) << key;
  EXPECT_EQ(report["rows"][11]["agent"], "ART-IQN");
  EXPECT_EQ(report["rows"][12]["agent"], "Oracle");
  EXPECT_EQ(report["rows"].back()["agent"], "Reactive");
  // Oracle and Reactive need no model: the preset's world alone.
  const Result scripted =
      RunArtiqn("eval --preset reference --n-obs 6 --episodes 5 --json --quiet");
  ASSERT_EQ(scripted.exit_code, 0) << scripted.err;
  const json only = json::parse(scripted.out);
  ASSERT_EQ(only["rows"].size(), 2u);
  EXPECT_EQ(only["rows"][0]["agent"], "Oracle");
  EXPECT_EQ(RunArtiqn("eval --n-obs 6 --episodes 5 --json --quiet").exit_code, 2);
}

TEST(Cli, EvalTraceHasOneLinePerStep) {
  const std::string trace = Dir() + "/trace.jsonl";
  const Result r = RunArtiqn("eval --iqn " + TrainedModel() +
                             " --n-obs 2 --episodes 1 --quiet --trace " + trace);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(trace);
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) {
    const json s = json::parse(line);
    for (const char* key :
         {"agent", "n_obs", "episode", "t", "x", "y", "lasers", "action", "alpha", "rtv"})
      ASSERT_TRUE(s.contains(key)) << key;
    EXPECT_EQ(s["lasers"].size(), 4u);
    ++lines;
  }
  EXPECT_GT(lines, 6);  // at least one step for each of the 6 agents
}

TEST(Cli, DecideGivesQuantilesAtTheRtvTaus) {
  const Result r =
      RunArtiqn("decide --model " + TrainedModel() + " --obs 0,-3,5.5,4,4,4,1 --alpha 0.5 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json d = json::parse(r.out);
  EXPECT_EQ(d["taus"].size(), 8u);
  EXPECT_EQ(d["quantiles"].size(), 12u);
  EXPECT_EQ(d["quantiles"][0].size(), 8u);
  EXPECT_EQ(d["q"].size(), 12u);
  EXPECT_FLOAT_EQ(d["alpha"].get<float>(), 0.5f);
  EXPECT_GE(d["action"].get<int>(), 0);
  EXPECT_LT(d["action"].get<int>(), 12);
  EXPECT_GE(d["rtv"].get<float>(), 0.0f);
}

TEST(Cli, FlyFliesTheSimulatorAndReportsTheOutcome) {
  // Five steps (at most 0.5 m) from room 1's start cannot reach an obstacle: a timeout landing.
  const std::string events = Dir() + "/fly.jsonl";
  Result r = RunArtiqn("fly --model " + TrainedModel() +
                       " --scenario room1 --time-scale 4 --max-steps 5 --json --events " + events);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json result = json::parse(r.out);
  EXPECT_EQ(result["outcome"], "timeout");
  EXPECT_EQ(result["final_state"], "landed");
  EXPECT_EQ(result["steps"], 5);
  int frames = 0;
  std::istringstream lines(ReadFile(events));
  for (std::string line; std::getline(lines, line);)
    frames += json::parse(line)["type"] == "frame" ? 1 : 0;
  EXPECT_EQ(frames, 5);
  r = RunArtiqn("fly --model " + TrainedModel() + " --drone tcp://nowhere --json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("config.drone"), std::string::npos) << r.err;
}

TEST(Cli, BadInputIsRefusedWithTheFieldNamed) {
  Result r = RunArtiqn("decide --model " + TrainedModel() + " --obs 1,2,3 --json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--obs"), std::string::npos) << r.err;

  const std::string bad = Dir() + "/bad.json";
  std::ofstream(bad) << R"({"n_taus": 4, "gama": 0.9})";
  r = RunArtiqn("train --config " + bad + " --out " + Dir() + "/x.model --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("gama"), std::string::npos) << r.err;

  r = RunArtiqn("train --frames -3 --out " + Dir() + "/x.model");
  EXPECT_EQ(r.exit_code, 2);

  // A corrupted model file is refused, naming the failed check.
  std::string bytes = ReadFile(TrainedModel());
  bytes[bytes.size() / 2] ^= 0x10;
  const std::string corrupt = Dir() + "/corrupt.model";
  std::ofstream(corrupt, std::ios::binary) << bytes;
  r = RunArtiqn("eval --iqn " + corrupt + " --episodes 1 --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("checksum"), std::string::npos) << r.err;
  EXPECT_EQ(std::ifstream(Dir() + "/x.model").good(), false);  // nothing half-written
}

TEST(Cli, TuneEwafApplyWritesTheRulesOutcomeIntoTheModels) {
  const std::string model = Dir() + "/tuned.model";
  std::ofstream(model, std::ios::binary) << ReadFile(TrainedModel());
  const std::string common = "tune-ewaf --iqn " + model + " --n-obs 2 --episodes 4 --seed 7 ";

  Result r = RunArtiqn(common + "--eta 0.5,4 --b 9 --check-seed 11 --apply --json --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json report = json::parse(r.out);
  ASSERT_TRUE(report.contains("check"));
  EXPECT_EQ(report["check"]["seed"], 11);
  EXPECT_EQ(report["check"]["default"]["eta"], 0.5);  // the paper preset's published eta
  const bool helps = report["check"]["helps"].get<bool>();
  EXPECT_EQ(helps, report["check"]["chosen"]["success_rate"].get<double>() >
                           report["check"]["default"]["success_rate"].get<double>() &&
                       report["best"]["eta"] != 0.5);
  engine::StatusOr<engine::Model> m = engine::LoadModel(model);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  ASSERT_EQ(m->info.tuned_ewaf.has_value(), helps);
  if (helps) {
    EXPECT_FLOAT_EQ(m->info.tuned_ewaf->eta, report["best"]["eta"].get<float>());
    EXPECT_NE(m->info.tuned_ewaf->chosen_on.find("suite seed 11"), std::string::npos);
  }

  // A grid of only the default cannot help: the model goes back to the published setting.
  r = RunArtiqn(common + "--eta 0.5,0.5 --b 9 --check-seed 11 --apply --json --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  report = json::parse(r.out);
  EXPECT_EQ(report["scores"].size(), 1u);  // the repeated 0.5 is one candidate
  EXPECT_FALSE(report["check"]["helps"].get<bool>());
  m = engine::LoadModel(model);
  ASSERT_TRUE(m.ok());
  EXPECT_FALSE(m->info.tuned_ewaf.has_value());

  // A trained model, on which (today) eta 0.1 wins suite 7 and also solves more of suite 11:
  // the chosen setting is written, the published one stays the baseline of the next run.
  const std::string shipped = std::string(ARTIQN_SOURCE_DIR) + "/models/iqn-s1.model";
  if (std::ifstream(shipped).good()) {
    const std::string copy = Dir() + "/shipped-tuned.model";
    std::ofstream(copy, std::ios::binary) << ReadFile(shipped);
    r = RunArtiqn("tune-ewaf --iqn " + copy + " --n-obs 6 --episodes 30 --seed 7 --eta 0.1,2 " +
                  "--b 9 --check-seed 11 --apply --json --quiet");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    report = json::parse(r.out);
    EXPECT_EQ(report["default"]["eta"], 2.0);  // the reference's published step, not a tuned one
    m = engine::LoadModel(copy);
    ASSERT_TRUE(m.ok());
    ASSERT_EQ(m->info.tuned_ewaf.has_value(), report["check"]["helps"].get<bool>());
    if (m->info.tuned_ewaf) {
      EXPECT_FLOAT_EQ(m->info.tuned_ewaf->eta, report["best"]["eta"].get<float>());
      EXPECT_NE(m->info.tuned_ewaf->chosen_on.find("suite seed 11"), std::string::npos);
    }
  }

  // model-info shows the header, tuned setting included once there is one.
  r = RunArtiqn("model-info " + model);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json header = json::parse(r.out);
  EXPECT_EQ(header["algo"], "iqn");
  EXPECT_FALSE(header.contains("tuned_ewaf"));
  r = RunArtiqn("model-info " + Dir() + "/no-such.model");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no-such.model"), std::string::npos) << r.err;

  r = RunArtiqn(common + "--apply --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--apply"), std::string::npos) << r.err;
  r = RunArtiqn(common + "--check-seed 7 --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--check-seed"), std::string::npos) << r.err;
}

TEST(Cli, SigtermStopsTrainingWithACheckpointThatResumes) {
  const std::string model = Dir() + "/stopped.model";
  const std::string events = Dir() + "/stopped_events.jsonl";
  const std::string cmd = std::string(ARTIQN_BINARY) + " train --config " + TinyConfig() +
                          " --frames 200000 --quiet --out " + model + " --events " + events;
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(), nullptr);
    _exit(127);
  }
  // The signal must arrive mid-training: once an episode has ended, the loop is running.
  const double training_s = testutil::WaitUntil(
      [&] { return ReadFile(events).find(R"("type":"episode")") != std::string::npos; }, 60.0, 20);
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_GE(training_s, 0.0) << "no episode in 60 s";
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3);  // cancelled
  ASSERT_TRUE(std::ifstream(model + ".ckpt").good());
  ASSERT_TRUE(std::ifstream(model).good());  // the model so far is written too
  engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(model + ".ckpt");
  ASSERT_TRUE(bytes.ok());
  engine::StatusOr<std::unique_ptr<engine::Trainer>> resumed = engine::Trainer::Resume(*bytes);
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  EXPECT_GT((*resumed)->frames(), 0);
  EXPECT_LT((*resumed)->frames(), 200000);
  EXPECT_EQ((*resumed)->config().frames, 200000);
}

}  // namespace
