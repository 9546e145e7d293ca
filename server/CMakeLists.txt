# The daemon behind `artiqn serve`. Layers: store/ (SQLite), ws/ (Beast), jobs/ (child
# processes), then the server core: http/ (cpp-httplib), api/ (the routes), app/ (the wiring).
add_subdirectory(store)
add_subdirectory(ws)
add_subdirectory(jobs)

# httplib is linked through pkg-config only: its .pc carries the OpenSSL/zlib/brotli defines the
# compiled library was built with; without them the header's types differ from the library's.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# The OpenAPI document is embedded so the binary serves it wherever it runs.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/api/openapi.json ARTIQN_OPENAPI_JSON)
configure_file(api/openapi_doc.cc.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_doc.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS api/openapi.json)
file(GLOB server_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/api/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/http/*.cc)
# The POST /jobs and /sweeps body readers are a library of their own, so the fuzz build
# (tests/fuzz) takes them without httplib and the rest of the server.
list(REMOVE_ITEM server_srcs ${CMAKE_CURRENT_SOURCE_DIR}/api/job_spec.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/api/sweep_spec.cc)
add_library(artiqn_job_spec STATIC api/job_spec.cc api/sweep_spec.cc)
target_include_directories(artiqn_job_spec PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_job_spec PUBLIC artiqn_flight artiqn_jobs engine nlohmann_json::nlohmann_json
                                      PRIVATE artiqn_flags)
add_library(artiqn_server STATIC ${server_srcs} ${CMAKE_CURRENT_BINARY_DIR}/openapi_doc.cc)
target_include_directories(artiqn_server PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(artiqn_server PRIVATE ARTIQN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(artiqn_server PUBLIC artiqn_job_spec artiqn_store artiqn_ws artiqn_jobs
                                           artiqn_flight engine nlohmann_json::nlohmann_json
                                    PRIVATE PkgConfig::HTTPLIB artiqn_flags)
