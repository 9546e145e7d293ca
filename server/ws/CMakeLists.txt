# WebSocket streaming: WsHub (topics, seqs, bounded per-client queues; no networking) and
# WsServer (Boost.Beast, confined to ws_server.cc, the only Beast translation unit: ~20 s and
# ~0.8 GB to compile). ws_bench.cc is the fan-out benchmark behind `artiqn bench`; it reaches
# Beast only through WsClient, so it compiles fast.
find_package(Boost 1.74 REQUIRED)
add_library(artiqn_ws STATIC ws_hub.cc ws_server.cc ws_bench.cc)
target_include_directories(artiqn_ws PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(artiqn_ws PUBLIC engine_core Boost::headers Threads::Threads
                                       nlohmann_json::nlohmann_json PRIVATE artiqn_flags)
