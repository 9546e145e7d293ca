#include "cli/scenario_library.h"

#include <filesystem>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "engine/env/scenario.h"
#include "server/store/scenario_store.h"

namespace cli {
namespace {

engine::StatusOr<std::unique_ptr<server::Db>> OpenLibrary(const LibraryLocation& where) {
  const std::string path = where.Db();
  std::error_code ec;
  // Db::Open would create an empty database; a missing one is a wrong --data, not a new library.
  if (!std::filesystem::is_regular_file(path, ec))
    return engine::Status::NotFound("no database at " + path +
                                    " (give the folder of `artiqn serve --data DIR` with --data, "
                                    "or the file with --db)");
  return server::Db::Open(path);
}

int PrintError(const engine::Status& s) {
  std::cerr << "artiqn scenarios: " << s.ToString() << "\n";
  return s.code() == engine::StatusCode::kNotFound ||
                 s.code() == engine::StatusCode::kInvalidArgument
             ? kExitBadInput
             : kExitFailure;
}

// An Internal "no such table" from a database made before migration 0003.
engine::Status Explain(const engine::Status& s) {
  if (s.code() == engine::StatusCode::kInternal &&
      s.message().find("no such table") != std::string::npos)
    return engine::Status::InvalidArgument(
        "--data", "this database has no scenario library yet (run `artiqn serve` on it once)");
  return s;
}

}  // namespace

void AddLibraryOptions(CLI::App* cmd, LibraryLocation* where) {
  cmd->add_option("--data", where->data_dir,
                  "the server's data folder, for saved scenarios (default: data)");
  cmd->add_option("--db", where->db_path, "the server's database (default: DATA/artiqn.db)");
}

engine::StatusOr<std::string> LoadSavedMap(const LibraryLocation& where, const std::string& name) {
  auto db = OpenLibrary(where);
  if (!db.ok()) return db.status();
  server::ScenarioStore store(db->get());
  engine::StatusOr<server::ScenarioRecord> record = store.Get(name);
  if (!record.ok()) {
    if (record.status().code() == engine::StatusCode::kNotFound)
      return engine::Status::NotFound(record.status().message() + " in " + where.Db());
    return Explain(record.status());
  }
  return record->map_json;
}

engine::StatusOr<std::string> EvalScenarioMap(const LibraryLocation& where,
                                              const std::string& name) {
  engine::StatusOr<engine::World> fixed = engine::NamedFixedWorld(name, engine::EnvConfig{});
  if (fixed.ok()) return engine::WorldToJson(*fixed);
  return LoadSavedMap(where, name);
}

void AddScenariosCommand(CLI::App* app, int* exit_code) {
  auto where = std::make_shared<LibraryLocation>();
  auto name = std::make_shared<std::string>();
  CLI::App* cmd = app->add_subcommand("scenarios", "List or print the saved scenario library");
  cmd->require_subcommand(1);
  CLI::App* list = cmd->add_subcommand("list", "name and obstacle count of every saved scenario");
  CLI::App* show = cmd->add_subcommand("show", "print one saved scenario's map JSON");
  show->add_option("name", *name, "the scenario's name")->required();
  for (CLI::App* sub : {list, show}) AddLibraryOptions(sub, where.get());
  list->callback([where, exit_code] {
    auto db = OpenLibrary(*where);
    if (!db.ok()) {
      *exit_code = PrintError(db.status());
      return;
    }
    server::ScenarioStore store(db->get());
    auto all = store.List();
    if (!all.ok()) {
      *exit_code = PrintError(Explain(all.status()));
      return;
    }
    for (const server::ScenarioRecord& r : *all) {
      const nlohmann::json map = nlohmann::json::parse(r.map_json, nullptr, false);
      const size_t n = map.is_object() && map.contains("obstacles") ? map["obstacles"].size() : 0;
      std::cout << r.name << "\t" << n << " obstacles\tupdated " << r.updated_at << "\n";
    }
    *exit_code = kExitOk;
  });
  show->callback([where, name, exit_code] {
    engine::StatusOr<std::string> map = LoadSavedMap(*where, *name);
    if (!map.ok()) {
      *exit_code = PrintError(map.status());
      return;
    }
    std::cout << nlohmann::json::parse(*map).dump(2) << "\n";
    *exit_code = kExitOk;
  });
}

}  // namespace cli
