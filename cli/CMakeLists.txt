# The artiqn binary: `artiqn serve` (server/), `artiqn sweep` (a client of a running server) and
# the subcommands that run without a server (cli/commands.h lists them all) over engine/, lab/
# and bench/.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM cli_srcs ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(artiqn_cli STATIC ${cli_srcs})
target_include_directories(artiqn_cli PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_cli PUBLIC engine artiqn_json artiqn_bench artiqn_server
                                        artiqn_figures artiqn_report CLI11::CLI11
                                 PRIVATE PkgConfig::HTTPLIB artiqn_flags)

add_executable(artiqn main.cc)
target_link_libraries(artiqn PRIVATE artiqn_cli artiqn_flags)
set_target_properties(artiqn PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
