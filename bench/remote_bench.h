// Remote-job ingest benchmark (behind `artiqn bench --only remote`): how fast the server takes
// the lines of jobs that run elsewhere (Slurm) over HTTP.
#pragma once

#include <nlohmann/json.hpp>

namespace bench {

// A ServerApp on 127.0.0.1 port 0 with a stand-in Slurm (shell scripts in a temporary bin_dir:
// sbatch keeps its script, squeue reports every job running) and `jobs` Slurm trainings. Each
// job's thread posts `batches` numbered batches of `lines_per_batch` training-episode lines to
// POST /api/v1/jobs/{id}/lines with its own token, all jobs at once. The baseline, in the same
// run: the same batches for as many other jobs handed to ServerApp::IngestRemoteLines in-process
// (the server's ingest without the HTTP hop). Returns remote_ingest_{jobs, events,
// events_per_s, batch_p50_ms, batch_p99_ms, inprocess_events_per_s, http_share} (http_share =
// events_per_s / inprocess_events_per_s); remote_ingest_error when it cannot run.
nlohmann::json BenchRemoteIngest(int jobs, int batches, int lines_per_batch);

}  // namespace bench
