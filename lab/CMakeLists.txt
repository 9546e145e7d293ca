# Libraries over engine/ and hw/ that both the CLI and the server use.

# The JSON records of training, evaluation and decisions: one writer, so `artiqn train
# --events`, `artiqn eval --json`, the server's stored events and the Python module agree field
# for field. Position-independent because the Python module links it into a shared object.
add_library(artiqn_json STATIC json/json_out.cc)
target_include_directories(artiqn_json PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_json PUBLIC engine nlohmann_json::nlohmann_json PRIVATE artiqn_flags)
set_target_properties(artiqn_json PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Live flights: the 10 Hz session with its safety paths, the flight config and its JSON.
file(GLOB flight_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/flight/*.cc)
add_library(artiqn_flight STATIC ${flight_srcs})
target_include_directories(artiqn_flight PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_flight PUBLIC engine hw nlohmann_json::nlohmann_json
                                    PRIVATE artiqn_flags)

# SVG figures (trajectories over the arena, RTV and alpha over time) from plain structs.
file(GLOB figures_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/figures/*.cc)
add_library(artiqn_figures STATIC ${figures_srcs})
target_include_directories(artiqn_figures PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_figures PUBLIC engine_env PRIVATE artiqn_flags)

# The Table II reproduction report (markdown) from evaluation reports.
file(GLOB report_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cc)
add_library(artiqn_report STATIC ${report_srcs})
target_include_directories(artiqn_report PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(artiqn_report PUBLIC engine nlohmann_json::nlohmann_json
                                    PRIVATE artiqn_flags)
