# WebSocket streaming: WsHub (topics, seqs, bounded per-client queues; no networking), the
# upgrade's query string (ws_query: no Beast, so the fuzz build takes it alone) and WsServer
# (Boost.Beast, confined to ws_server.cc: the one translation unit that pays Beast's heavy
# compile).
find_package(Boost 1.74 REQUIRED)
add_library(artiqn_ws_query STATIC ws_query.cc)
target_include_directories(artiqn_ws_query PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_ws_query PRIVATE artiqn_flags)

add_library(artiqn_ws STATIC ws_hub.cc ws_server.cc)
target_include_directories(artiqn_ws PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_ws PUBLIC artiqn_ws_query engine_core Boost::headers Threads::Threads
                                       nlohmann_json::nlohmann_json PRIVATE artiqn_flags)
