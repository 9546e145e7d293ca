// Store benchmarks behind `artiqn bench`. Not thread-safe with other users of the same file.
#pragma once

#include <string>

namespace bench {

// Ingest speed of the server's event path: `events` job lines with the data of a training
// episode (the shape `artiqn train --events` prints, ~330 bytes), each read by ParseJobEvent and
// appended by RunStore::AppendEvents in batches of `batch` (one transaction each) to a fresh
// database at db_path (the file and its -wal/-shm are replaced), WAL mode, schema from
// migrations_dir (empty: the source tree's migrations/ folder). With event_type "episode" every
// event also fills episodes and a dozen metric points (the server's real training load); any other
// type stores the events only. Returns events per second of wall time, or a value <= 0 on failure
// with the reason in *error when error is not null.
double BenchEventIngest(const std::string& db_path, int events, int batch,
                        const std::string& event_type = "episode",
                        const std::string& migrations_dir = "", std::string* error = nullptr);

}  // namespace bench
