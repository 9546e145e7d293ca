// The contract between the server's job runner and its children (`artiqn run-job`), in one
// place: how a child's exit code reads, the statuses a job's run goes through, and the types of
// the events a child writes (their fields are described beside run-job, cli/run_job_command.cc;
// server/jobs/job_event.h reads them).
#pragma once

#include <string>
#include <string_view>

namespace server::job_protocol {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;    // the job ran and failed; its last stderr line says why
inline constexpr int kExitBadInput = 2;   // its spec or config was refused (an "error" event)
inline constexpr int kExitCancelled = 3;  // a clean stop after a cancel (checkpoint written)

// A run's status as stored and served. Interrupted: the server stopped while it was queued or
// running (a training can be resumed from its last checkpoint).
enum class JobStatus { kQueued, kRunning, kSucceeded, kFailed, kCancelled, kInterrupted };
inline constexpr JobStatus kAllJobStatuses[] = {JobStatus::kQueued,    JobStatus::kRunning,
                                                JobStatus::kSucceeded, JobStatus::kFailed,
                                                JobStatus::kCancelled, JobStatus::kInterrupted};

inline const char* JobStatusName(JobStatus status) {
  switch (status) {
    case JobStatus::kQueued:
      return "queued";
    case JobStatus::kRunning:
      return "running";
    case JobStatus::kSucceeded:
      return "succeeded";
    case JobStatus::kFailed:
      return "failed";
    case JobStatus::kCancelled:
      return "cancelled";
    case JobStatus::kInterrupted:
      return "interrupted";
  }
  return "failed";
}

inline bool IsTerminal(JobStatus status) {
  return status != JobStatus::kQueued && status != JobStatus::kRunning;
}

// False for a name that is no status.
inline bool ParseJobStatus(const std::string& name, JobStatus* out) {
  for (JobStatus s : kAllJobStatuses) {
    if (name == JobStatusName(s)) {
      *out = s;
      return true;
    }
  }
  return false;
}

inline bool IsTerminalStatusName(const std::string& name) {
  JobStatus s;
  return ParseJobStatus(name, &s) && IsTerminal(s);
}

// The "type" of a job's event line. kUnknown: a type this server does not know; it is stored
// and streamed under its own name, and nothing else is done with it.
enum class EventType {
  kStarted,      // first line: the job's kind and pid
  kHeartbeat,    // liveness only; never stored
  kEpisode,      // a training's (or flight's) episode: a row of episodes, points of metrics
  kHeldout,      // a training's held-out check: points of metrics
  kCheckpoint,   // a checkpoint file in the job's folder
  kModel,        // the trained model file in the job's folder
  kEvalEpisode,  // an evaluation episode: a row of episodes
  kTrajectory,   // the steps of an episode
  kEvalRow,      // a row of an evaluation's Table II
  kWorld,        // a flight's arena
  kFlightState,  // a flight session's state change
  kFrame,        // a flight's 10 Hz telemetry
  kDone,         // the job's last word: its status (and a flight's outcome)
  kWarning,
  kError,  // why the job is about to fail
  kUnknown,
};
inline constexpr EventType kAllEventTypes[] = {
    EventType::kStarted,    EventType::kHeartbeat, EventType::kEpisode,     EventType::kHeldout,
    EventType::kCheckpoint, EventType::kModel,     EventType::kEvalEpisode, EventType::kTrajectory,
    EventType::kEvalRow,    EventType::kWorld,     EventType::kFlightState, EventType::kFrame,
    EventType::kDone,       EventType::kWarning,   EventType::kError};

inline const char* EventTypeName(EventType type) {
  switch (type) {
    case EventType::kStarted:
      return "started";
    case EventType::kHeartbeat:
      return "heartbeat";
    case EventType::kEpisode:
      return "episode";
    case EventType::kHeldout:
      return "heldout";
    case EventType::kCheckpoint:
      return "checkpoint";
    case EventType::kModel:
      return "model";
    case EventType::kEvalEpisode:
      return "eval_episode";
    case EventType::kTrajectory:
      return "trajectory";
    case EventType::kEvalRow:
      return "eval_row";
    case EventType::kWorld:
      return "world";
    case EventType::kFlightState:
      return "flight_state";
    case EventType::kFrame:
      return "frame";
    case EventType::kDone:
      return "done";
    case EventType::kWarning:
      return "warning";
    case EventType::kError:
      return "error";
    case EventType::kUnknown:
      break;
  }
  return "unknown";
}

inline EventType ParseEventType(std::string_view name) {
  for (EventType t : kAllEventTypes) {
    if (name == EventTypeName(t)) return t;
  }
  return EventType::kUnknown;
}

// The kinds of job a server runs.
inline constexpr const char* kJobKinds[] = {"train", "eval", "flight"};

}  // namespace server::job_protocol
