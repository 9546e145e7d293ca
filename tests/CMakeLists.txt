# One test executable per *_test.cc; each folder links the layer it tests.
find_package(GTest REQUIRED)
include(GoogleTest)

function(artiqn_add_tests dir)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cc)
  foreach(src ${tests})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main GTest::gmock artiqn_flags)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE ARTIQN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${dir})
  endforeach()
endfunction()

artiqn_add_tests(engine/core engine_core)
artiqn_add_tests(engine/env engine_env)
artiqn_add_tests(engine/nn engine_nn)
artiqn_add_tests(engine/rl engine_rl)
artiqn_add_tests(server/store artiqn_store)
artiqn_add_tests(server/ws artiqn_ws)

# The artiqn binary driven as a process.
add_executable(cli_test cli/cli_test.cc)
target_link_libraries(cli_test PRIVATE engine GTest::gtest_main artiqn_flags)
target_compile_definitions(cli_test PRIVATE ARTIQN_BINARY="$<TARGET_FILE:artiqn>")
add_dependencies(cli_test artiqn)
gtest_discover_tests(cli_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli)

# The job runner against real `artiqn run-job` children (and small shell scripts posing as one).
artiqn_add_tests(server/jobs artiqn_jobs)
foreach(t job_runner_test run_job_test)
  if(TARGET ${t})
    target_compile_definitions(${t} PRIVATE ARTIQN_BINARY="$<TARGET_FILE:artiqn>")
    add_dependencies(${t} artiqn)
  endif()
endforeach()

# Server routes and specs without sockets, and the whole server as a process.
artiqn_add_tests(server/api artiqn_server)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Boost 1.74 REQUIRED)
add_executable(server_e2e_test server/e2e/server_e2e_test.cc)
target_link_libraries(server_e2e_test PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                      Boost::headers Threads::Threads GTest::gtest_main artiqn_flags)
target_include_directories(server_e2e_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(server_e2e_test PRIVATE ARTIQN_BINARY="$<TARGET_FILE:artiqn>")
add_dependencies(server_e2e_test artiqn)
gtest_discover_tests(server_e2e_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS server/e2e)
