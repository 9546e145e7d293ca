cmake_minimum_required(VERSION 3.20)
project(artiqn VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Local builds tune for the building CPU; portable builds (the container image) turn it off.
option(ARTIQN_NATIVE "Compile with -march=native" ON)
option(ARTIQN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ARTIQN_WERROR "Treat warnings as errors" OFF)
# The libFuzzer targets of tests/fuzz under ASan and UBSan, in a build of their own (scripts/fuzz
# makes build-fuzz/ with clang): every library is compiled for fuzzing there, so nothing else
# should be built in it.
option(ARTIQN_FUZZ "Build the libFuzzer targets (clang only)" OFF)
if(ARTIQN_FUZZ)
  include(tests/fuzz/fuzz_flags.cmake)
endif()

find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)  # the learning step splits its products' rows over OpenMP threads
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)

set(ARTIQN_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align
    -Wunused -Woverloaded-virtual -Wdouble-promotion -Wformat=2)
# GCC 12 reports false "may be used uninitialized" inside avx512fintrin.h when Eigen's
# AVX-512 kernels are inlined into our code; the warning points at the system header.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  list(APPEND ARTIQN_WARNINGS -Wno-maybe-uninitialized)
endif()
if(ARTIQN_WERROR)
  list(APPEND ARTIQN_WARNINGS -Werror)
endif()
add_library(artiqn_flags INTERFACE)
target_compile_options(artiqn_flags INTERFACE ${ARTIQN_WARNINGS})
if(ARTIQN_NATIVE)
  target_compile_options(artiqn_flags INTERFACE -march=native)
endif()
# Build revision stamped into model files.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE ARTIQN_GIT_REV OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
# A build without .git (the container image's context) is told the revision from outside.
if(NOT ARTIQN_GIT_REV AND DEFINED ENV{ARTIQN_GIT_REV})
  set(ARTIQN_GIT_REV "$ENV{ARTIQN_GIT_REV}")
endif()
if(NOT ARTIQN_GIT_REV)
  set(ARTIQN_GIT_REV "unknown")
endif()

# Layers, each over the ones above it: engine/ (the paper's environment and learners), hw/ (the
# Crazyflie link), server/ (the daemon: store, WebSocket, jobs, HTTP API), lab/ (flight sessions,
# figures, Table II reports and the JSON records the CLI, the server and Python share), bench/
# (the hot-path benchmarks behind `artiqn bench`), cli/ (the artiqn binary and its subcommands).
# Every project include is rooted at the top folder: "server/store/db.h", "lab/flight/...".
add_subdirectory(engine)
add_subdirectory(hw)
add_subdirectory(server)
add_subdirectory(lab)
add_subdirectory(bench)
add_subdirectory(cli)
if(ARTIQN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ARTIQN_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
