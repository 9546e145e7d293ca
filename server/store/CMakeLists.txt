# The SQLite store: Db (the only includer of sqlite3.h), migrations and RunStore, plus its
# ingest benchmark for `artiqn bench`.
find_package(SQLite3 REQUIRED)  # SQLite::SQLite3

add_library(artiqn_store STATIC db.cc migrate.cc run_store.cc run_store_annotations.cc
                               run_store_events.cc scenario_store.cc store_bench.cc)
target_include_directories(artiqn_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(artiqn_store PUBLIC engine_core SQLite::SQLite3 nlohmann_json::nlohmann_json
                                   PRIVATE artiqn_flags)
# The benchmark's default schema: the source tree's migrations.
set_source_files_properties(store_bench.cc PROPERTIES COMPILE_DEFINITIONS
                            ARTIQN_MIGRATIONS_DIR="${CMAKE_SOURCE_DIR}/migrations")
