#include "bench/store_bench.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/jobs/job_event.h"
#include "server/store/db.h"
#include "server/store/migrate.h"
#include "server/store/run_store.h"

namespace bench {

using server::Db;
using server::LoadMigrations;
using server::Migrate;
using server::Migration;
using server::RunStore;
using server::StoredEvent;

double BenchEventIngest(const std::string& db_path, int events, int batch,
                        const std::string& event_type, const std::string& migrations_dir,
                        std::string* error) {
  auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return -1.0;
  };
  if (events < 1 || batch < 1) return fail("events and batch must be >= 1");
  if (event_type.empty()) return fail("event_type must not be empty");
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((db_path + suffix).c_str());
  engine::StatusOr<std::unique_ptr<Db>> db = Db::Open(db_path);
  if (!db.ok()) return fail(db.status().ToString());
  engine::StatusOr<std::vector<Migration>> migrations =
      LoadMigrations(migrations_dir.empty() ? ARTIQN_MIGRATIONS_DIR : migrations_dir);
  if (!migrations.ok()) return fail(migrations.status().ToString());
  engine::StatusOr<int> version = Migrate(db->get(), *migrations);
  if (!version.ok()) return fail(version.status().ToString());
  RunStore store(db->get());
  engine::StatusOr<std::pair<int64_t, int64_t>> run =
      store.CreateRun("train", "bench", "{}", std::nullopt);
  if (!run.ok()) return fail(run.status().ToString());

  // The job's side (formatting its lines) is not timed; the server's is: each line read once
  // (ParseJobEvent) and stored in batches.
  std::vector<std::string> lines(static_cast<size_t>(events));
  for (int i = 0; i < events; ++i) {
    const double x = static_cast<double>(i);
    nlohmann::json data = {{"type", event_type},
                           {"episode", i + 1},
                           {"frames", 200 * (i + 1)},
                           {"return", -1.5 + 0.001 * x},
                           {"outcome", i % 3 == 0 ? "collision" : "reached"},
                           {"steps", 150 + i % 50},
                           {"alpha", 0.25 + 0.5 * (i % 7) / 7.0},
                           {"epsilon", std::max(0.05, 1.0 - x / events)},
                           {"loss", 0.5 / (1.0 + x)},
                           {"stage", 1 + i / 10000},
                           {"success_rate", (i % 100) / 100.0},
                           {"frames_per_s", 20000.0 + i % 1000},
                           {"elapsed_s", 0.01 * x},
                           {"eta_s", 0.01 * (events - x)}};
    lines[static_cast<size_t>(i)] = data.dump();
  }
  const auto start = std::chrono::steady_clock::now();
  std::vector<StoredEvent> chunk;
  for (int begin = 0; begin < events; begin += batch) {
    const int end = std::min(events, begin + batch);
    chunk.clear();
    for (int i = begin; i < end; ++i) {
      engine::StatusOr<server::JobEvent> event =
          server::ParseJobEvent(lines[static_cast<size_t>(i)]);
      if (!event.ok()) return fail(event.status().ToString());
      chunk.push_back(
          {i + 1, event->type_name, 1.7e9 + i, event->data.dump(), std::move(event->row)});
    }
    engine::Status status = store.AppendEvents(run->first, chunk);
    if (!status.ok()) return fail(status.ToString());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return seconds > 0.0 ? events / seconds : 0.0;
}

}  // namespace bench
