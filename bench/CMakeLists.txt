# Hot-path benchmarks behind `artiqn bench`: each prints its figure and a ratio against a
# baseline measured in the same run. Speed targets live here, never in timed tests.
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(artiqn_bench STATIC ${bench_srcs})
target_include_directories(artiqn_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(artiqn_bench PUBLIC engine PRIVATE artiqn_flags)
