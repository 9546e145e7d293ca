# Hot-path benchmarks behind `artiqn bench`: each prints its figure and a ratio against a
# baseline measured in the same run. Speed targets live here, never in timed tests.
# env, nn and loop time the engine; store, ws and flight the server's store, its WebSocket
# fan-out and the 10 Hz flight loop; http the HTTP server against clients that hold
# connections; remote the lines of Slurm jobs over HTTP. ws_bench reaches Beast only through WsClient, so it
# compiles fast.
find_package(Boost 1.74 REQUIRED)
add_library(artiqn_bench STATIC env_bench.cc nn_bench.cc loop_bench.cc store_bench.cc
                                ws_bench.cc flight_bench.cc http_bench.cc remote_bench.cc
                                loopback.cc)
target_include_directories(artiqn_bench PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_bench PUBLIC engine artiqn_store artiqn_jobs artiqn_ws artiqn_flight
                                   artiqn_server
                                   PRIVATE artiqn_flags)
# The store benchmark's default schema: the source tree's migrations.
set_source_files_properties(store_bench.cc remote_bench.cc PROPERTIES COMPILE_DEFINITIONS
                            ARTIQN_MIGRATIONS_DIR="${CMAKE_SOURCE_DIR}/migrations")
