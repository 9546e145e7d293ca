# One test executable per *_test.cc; each folder links the layer it tests.
find_package(GTest REQUIRED)
include(GoogleTest)

function(artiqn_add_tests dir)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cc)
  foreach(src ${tests})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main GTest::gmock artiqn_flags)
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE ARTIQN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${dir})
  endforeach()
endfunction()

artiqn_add_tests(engine/core engine_core)
artiqn_add_tests(engine/env engine_env)
artiqn_add_tests(engine/nn engine_nn)
artiqn_add_tests(engine/rl engine_rl)
artiqn_add_tests(hw hw)
artiqn_add_tests(server/store artiqn_store artiqn_bench)
artiqn_add_tests(server/ws artiqn_ws)
artiqn_add_tests(bench artiqn_bench)

# The artiqn binary driven as a process.
add_executable(cli_test cli/cli_test.cc)
target_link_libraries(cli_test PRIVATE engine GTest::gtest_main artiqn_flags)
target_include_directories(cli_test PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(cli_test PRIVATE ARTIQN_BINARY="$<TARGET_FILE:artiqn>"
                                            ARTIQN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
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
artiqn_add_tests(server/http artiqn_server)
artiqn_add_tests(server/app artiqn_server)
artiqn_add_tests(lab/flight artiqn_flight)
artiqn_add_tests(lab/figures artiqn_figures)
artiqn_add_tests(lab/report artiqn_report)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Boost 1.74 REQUIRED)
# The dashboard's static files are checked over a real socket, with httplib's client.
target_link_libraries(static_files_test PRIVATE PkgConfig::HTTPLIB)
foreach(t server_e2e_test flight_e2e_test library_e2e_test connections_e2e_test)
  add_executable(${t} server/e2e/${t}.cc)
  target_link_libraries(${t} PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                        Boost::headers Threads::Threads GTest::gtest_main artiqn_flags)
  target_include_directories(${t} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(${t} PRIVATE ARTIQN_BINARY="$<TARGET_FILE:artiqn>")
  add_dependencies(${t} artiqn)
  gtest_discover_tests(${t} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS server/e2e)
endforeach()
target_link_libraries(flight_e2e_test PRIVATE hw)  # the CRTP emulator runs in the test

# The README's headless-CI blocks, verbatim, against a real server on the port they name.
add_test(NAME readme_ci COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme/readme_ci_test.sh
                                $<TARGET_FILE:artiqn> ${CMAKE_SOURCE_DIR})
set_tests_properties(readme_ci PROPERTIES LABELS readme TIMEOUT 600 RUN_SERIAL TRUE)

# The web dashboard in a real browser (tests/web): a real server, Debian's /usr/bin/chromium and
# the npm packages of web/ (scripts/setup installs all three). It trains, evaluates and flies a
# simulated drone in real time, so it runs alone: a flight aborts when its 10 Hz policy step
# overruns on a machine loaded by parallel tests. Screenshots land in build/tests/web/.
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE)
  add_test(NAME web_dashboard
           COMMAND ${NODE_EXECUTABLE} --test-reporter=spec
                   ${CMAKE_CURRENT_SOURCE_DIR}/web/dashboard.test.mjs
                   $<TARGET_FILE:artiqn> ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/web)
else()
  add_test(NAME web_dashboard
           COMMAND sh -c "echo 'web_dashboard: node is missing (scripts/setup with ARTIQN_SETUP_TEST=1 installs it)'; exit 1")
endif()
set_tests_properties(web_dashboard PROPERTIES LABELS web TIMEOUT 300 RUN_SERIAL TRUE)
# The launch forms' own checks, without a browser.
if(NODE_EXECUTABLE)
  add_test(NAME web_validate COMMAND ${NODE_EXECUTABLE} --test
                                     ${CMAKE_CURRENT_SOURCE_DIR}/web/validate.test.mjs)
  set_tests_properties(web_validate PROPERTIES LABELS web TIMEOUT 60
                       ENVIRONMENT "ARTIQN_BINARY=$<TARGET_FILE:artiqn>")
endif()

# The Python module (engine/python) from Debian's python3 with pytest: Gymnasium's own
# check_env, bit-for-bit agreement with the CLI, the vector environment against single ones.
# Gymnasium comes unmodified from ../shared/vendor (ARTIQN_VENDOR overrides), a test dependency.
if(TARGET artiqn_python_core)
  add_test(NAME python_module
           COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_module PROPERTIES LABELS python TIMEOUT 300 ENVIRONMENT
    "ARTIQN_PYTHON_DIR=${CMAKE_BINARY_DIR}/python;ARTIQN_BINARY=$<TARGET_FILE:artiqn>;ARTIQN_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
else()
  add_test(NAME python_module
           COMMAND sh -c "echo 'python_module: pybind11-dev and python3-dev are missing (scripts/setup installs them)'; exit 1")
endif()

# Bitcraze's cflib, unmodified, as the ground station of the Crazyflie emulator (tests/cflib).
# cflib is not part of the project: ../shared/vendor beside the source tree, or
# $ARTIQN_CFLIB_VENDOR; when it is missing the test FAILS naming it. Debian's python3 has the
# packages it needs (scripts/setup).
add_test(NAME cflib_client
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/cflib)
set_tests_properties(cflib_client PROPERTIES LABELS hw TIMEOUT 240
                     ENVIRONMENT "ARTIQN_BIN=$<TARGET_FILE:artiqn>")

# A real one-node Slurm cluster (tests/slurm/cluster: munged, slurmctld and slurmd from
# Debian's slurm-wlm and munge, on free loopback ports, all in a temporary directory) and the
# job states, reasons and exit codes the server's Slurm executor relies on (docs/slurm.md).
# Skipped (77) without Slurm's binaries or root; about 100 s, mostly waiting for a time limit.
add_test(NAME slurm_cluster COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/cluster_test.sh)
set_tests_properties(slurm_cluster PROPERTIES LABELS slurm TIMEOUT 300 SKIP_RETURN_CODE 77)
# The server's Slurm executor through that cluster: sweeps, cancel, kill -9 on the node, lost
# heartbeats, a server restarted mid-sweep, a wrong token (tests/slurm/slurm_e2e_test.cc). One
# cluster for the whole binary (one ctest test), so it starts once.
add_executable(slurm_e2e_test slurm/slurm_e2e_test.cc)
target_link_libraries(slurm_e2e_test PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                      Boost::headers Threads::Threads GTest::gtest_main artiqn_flags)
target_include_directories(slurm_e2e_test PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(slurm_e2e_test PRIVATE ARTIQN_BINARY="$<TARGET_FILE:artiqn>"
                                                  ARTIQN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(slurm_e2e_test artiqn)
add_test(NAME slurm_e2e COMMAND slurm_e2e_test)
set_tests_properties(slurm_e2e PROPERTIES LABELS slurm TIMEOUT 900)
# The three longest tests mostly wait (on Slurm's scheduler, a time limit, a radio link's
# timeouts): started first, they overlap the unit tests instead of ending the run in a tail of
# their own (a fresh build has no timing history for ctest to order by).
set_tests_properties(cflib_client slurm_cluster slurm_e2e PROPERTIES COST 1000)
