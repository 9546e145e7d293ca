# The SQLite store: Db (the only includer of sqlite3.h), migrations, RunStore, ScenarioStore and
# SweepStore.
find_package(SQLite3 REQUIRED)  # SQLite::SQLite3

add_library(artiqn_store STATIC db.cc migrate.cc run_store.cc run_store_annotations.cc
                               run_store_events.cc run_store_remote.cc scenario_store.cc
                               sweep_store.cc)
target_include_directories(artiqn_store PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_store PUBLIC engine_core SQLite::SQLite3 nlohmann_json::nlohmann_json
                                   PRIVATE artiqn_flags)
