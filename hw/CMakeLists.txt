# Drone layer (simulated drone, Crazyflie over CRTP). Filled by the live-flight issue.
add_library(hw INTERFACE)
target_include_directories(hw INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
