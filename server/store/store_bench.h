// Store benchmarks behind `artiqn bench`. Not thread-safe with other users of the same file.
#pragma once

#include <string>

namespace server {

// Ingest speed of RunStore::AppendEvents: `events` training "episode" events (the shape `artiqn
// train --events` prints: each fills events, episodes and a dozen metric points) appended in
// batches of `batch` events (one transaction each) to a fresh database at db_path (the file and
// its -wal/-shm are replaced), WAL mode, schema from migrations_dir (empty: the source tree's
// migrations/ folder). Returns events per second of wall time, or a value <= 0 on failure with
// the reason in *error when error is not null.
double BenchEventIngest(const std::string& db_path, int events, int batch,
                        const std::string& migrations_dir = "", std::string* error = nullptr);

}  // namespace server
