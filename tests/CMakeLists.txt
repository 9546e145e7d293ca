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
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${dir})
  endforeach()
endfunction()

artiqn_add_tests(engine/core engine_core)
artiqn_add_tests(engine/env engine_env)
artiqn_add_tests(engine/nn engine_nn)
artiqn_add_tests(engine/rl engine_rl)
