// The scenario library from the command line: maps saved from the dashboard or the API, read by
// name from the server's database (the one `artiqn serve --data DIR` keeps, read-only here), so
// `artiqn eval --scenario NAME` and `artiqn fly --scenario NAME` fly what the browser drew.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "engine/status.h"

namespace cli {

struct LibraryLocation {
  std::string data_dir = "data";  // as `artiqn serve --data`
  std::string db_path;            // default: <data_dir>/artiqn.db
  std::string Db() const { return db_path.empty() ? data_dir + "/artiqn.db" : db_path; }
};

// Adds --data and --db to `cmd`, filling `where`.
void AddLibraryOptions(CLI::App* cmd, LibraryLocation* where);

// The map JSON of saved scenario `name`. NotFound (naming the database) when there is no such
// database or scenario; InvalidArgument when the database has no library yet.
engine::StatusOr<std::string> LoadSavedMap(const LibraryLocation& where, const std::string& name);

// The map JSON an evaluation flies for `name`: the engine's fixed worlds (representative,
// ushape, room1..3) or a saved scenario.
engine::StatusOr<std::string> EvalScenarioMap(const LibraryLocation& where,
                                              const std::string& name);

// artiqn scenarios [list | show NAME] [--data DIR | --db FILE].
void AddScenariosCommand(CLI::App* app, int* exit_code);

}  // namespace cli
