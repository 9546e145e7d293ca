// The contract between the server's job runner and its children (`artiqn run-job`), in one
// place: how a child's exit code reads. The events a child writes are described beside
// run-job itself (cli/run_job_command.cc).
#pragma once

namespace server::job_protocol {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;    // the job ran and failed; its last stderr line says why
inline constexpr int kExitBadInput = 2;   // its spec or config was refused (an "error" event)
inline constexpr int kExitCancelled = 3;  // a clean stop after a cancel (checkpoint written)

}  // namespace server::job_protocol
