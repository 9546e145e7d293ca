add_subdirectory(store)
add_subdirectory(ws)
# The artiqn binary: CLI subcommands over the engine (train, eval, decide, bench) and, later,
# the server. Each subcommand lives in its own file under cli/.
add_subdirectory(jobs)
file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cc)
add_library(artiqn_cli STATIC ${cli_srcs})
target_include_directories(artiqn_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(artiqn_cli PUBLIC engine artiqn_bench CLI11::CLI11 PRIVATE artiqn_flags)

add_executable(artiqn main.cc)
target_link_libraries(artiqn PRIVATE artiqn_cli artiqn_flags)
set_target_properties(artiqn PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
