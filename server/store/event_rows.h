// EventRow: what one event adds to the store's tables besides the events table, already typed.
// The job protocol's reader (server/jobs/job_event.h) fills it; RunStore::AppendEvents writes it
// and never reads an event's JSON.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace server {

// The typed columns of an episodes row (the event's whole data is stored beside them).
struct EpisodeColumns {
  int64_t episode = 0;
  std::string agent;  // "" in trainings
  std::optional<int64_t> n_obs;
  std::optional<double> episode_return;
  std::optional<std::string> outcome;
  std::optional<int64_t> steps;
  std::optional<double> nav_time_s;
  std::optional<double> mean_alpha;
};

struct MetricValue {
  std::string key;
  double value = 0.0;
};

// A training's (or flight's) episode: the episodes row idx = episode, and one metrics point per
// value at step = episode. A repeated episode (a resumed job) replaces its rows.
struct TrainEpisodeRow {
  EpisodeColumns columns;
  std::vector<MetricValue> metrics;
};

// An evaluation episode (agent not empty, n_obs set): the next running idx of the run, or the
// idx it already has when the same (agent, n_obs, episode) comes again.
struct EvalEpisodeRow {
  EpisodeColumns columns;
};

// Metric points at one step that replace any there: a training's held-out check.
struct MetricPointsRow {
  int64_t step = 0;
  std::vector<MetricValue> values;
};

// An episode's trajectory: stored under idx = episode, or, for an evaluation (agent set), under
// the idx of its evaluation episode, which must be stored first.
struct TrajectoryRow {
  int64_t episode = 0;
  std::optional<std::string> agent;  // with n_obs: an evaluation's
  int64_t n_obs = 0;
};

// A row of an evaluation's table, one per (agent, n_obs); a repeat replaces its data.
struct EvalTableRow {
  std::string agent;
  int64_t n_obs = 0;
};

// std::monostate: the event goes to the events table only.
using EventRow = std::variant<std::monostate, TrainEpisodeRow, EvalEpisodeRow, MetricPointsRow,
                              TrajectoryRow, EvalTableRow>;

}  // namespace server
