# The ART-IQN engine: env (2D world), nn (Eigen MLP, Adam), rl (IQN/DQN, CVaR, RTV, EWAF,
# trainer, evaluator, pilot). Split in layers so each can be built and tested on its own.
# include/ is the public face; src/ is private.
function(artiqn_engine_layer name dir)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${dir}/*.cc)
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE artiqn_flags)
endfunction()

artiqn_engine_layer(engine_core core)
# JSON stays at the edges: only the readers and writers (src/) use it, and the one header that
# describes them (json/field_table.h) is for readers outside the engine that link it themselves.
target_link_libraries(engine_core PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(engine_core PRIVATE ARTIQN_GIT_REV="${ARTIQN_GIT_REV}")

artiqn_engine_layer(engine_env env)
target_link_libraries(engine_env PUBLIC engine_core PRIVATE nlohmann_json::nlohmann_json)

artiqn_engine_layer(engine_nn nn)
target_link_libraries(engine_nn PUBLIC engine_core OpenMP::OpenMP_CXX)

artiqn_engine_layer(engine_rl rl)
target_link_libraries(engine_rl PUBLIC engine_env engine_nn Threads::Threads
                                PRIVATE nlohmann_json::nlohmann_json)

add_library(engine INTERFACE)
target_link_libraries(engine INTERFACE engine_rl)

# The Python module (engine/python): built when pybind11 is found.
add_subdirectory(python)
