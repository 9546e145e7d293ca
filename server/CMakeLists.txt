# The artiqn binary: the CLI's subcommands (cli/commands.h lists them) over the engine, and the
# server (`artiqn serve`). Layers: store/ (SQLite), ws/ (Beast), jobs/ (child processes), then the
# server core (http/ with cpp-httplib, api/ routes, app/ wiring), then cli/ and main.cc.
add_subdirectory(store)
add_subdirectory(ws)
add_subdirectory(jobs)

# Live flights: the 10 Hz session with its safety paths, the flight config and its JSON.
file(GLOB flight_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/flight/*.cc)
add_library(artiqn_flight STATIC ${flight_srcs})
target_include_directories(artiqn_flight PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(artiqn_flight PUBLIC engine hw nlohmann_json::nlohmann_json
                                    PRIVATE artiqn_flags)

# SVG figures (trajectories over the arena, RTV and alpha over time) from plain structs.
file(GLOB figures_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/figures/*.cc)
add_library(artiqn_figures STATIC ${figures_srcs})
target_include_directories(artiqn_figures PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(artiqn_figures PUBLIC engine_env PRIVATE artiqn_flags)

# The Table II reproduction report (markdown) from evaluation reports.
file(GLOB report_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cc)
add_library(artiqn_report STATIC ${report_srcs})
target_include_directories(artiqn_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(artiqn_report PUBLIC engine nlohmann_json::nlohmann_json
                                    PRIVATE artiqn_flags)

# Server core. httplib is linked through pkg-config only: its .pc carries the OpenSSL/zlib/brotli
# defines the compiled library was built with (build-notes).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# The OpenAPI document is embedded so the binary serves it wherever it runs.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/api/openapi.json ARTIQN_OPENAPI_JSON)
configure_file(api/openapi_doc.cc.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_doc.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS api/openapi.json)
file(GLOB server_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/api/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/http/*.cc)
add_library(artiqn_server STATIC ${server_srcs} ${CMAKE_CURRENT_BINARY_DIR}/openapi_doc.cc)
target_include_directories(artiqn_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(artiqn_server PRIVATE ARTIQN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(artiqn_server PUBLIC artiqn_store artiqn_ws artiqn_jobs artiqn_flight engine
                                    PRIVATE PkgConfig::HTTPLIB artiqn_flags)

file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cc)
add_library(artiqn_cli STATIC ${cli_srcs})
target_include_directories(artiqn_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(artiqn_cli PUBLIC engine artiqn_bench artiqn_server artiqn_figures
                                        artiqn_report
                                        CLI11::CLI11
                                 PRIVATE artiqn_flags)

add_executable(artiqn main.cc)
target_link_libraries(artiqn PRIVATE artiqn_cli artiqn_flags)
set_target_properties(artiqn PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
