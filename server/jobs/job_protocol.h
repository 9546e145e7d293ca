// The contract between the server's job runner and its children (`artiqn run-job`), in one
// place: how a child's exit code reads, and the statuses a job's run goes through. The events a
// child writes are described beside run-job itself (cli/run_job_command.cc).
#pragma once

#include <string>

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

// The kinds of job a server runs.
inline constexpr const char* kJobKinds[] = {"train", "eval", "flight"};

}  // namespace server::job_protocol
