# Drone layer: the Drone interface, SimDrone (real-time simulation on the engine's world) and the
# Crazyflie over CRTP (Crazyradio PA through libusb, or UDP for software-in-the-loop).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
file(GLOB hw_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(hw STATIC ${hw_srcs})
target_include_directories(hw PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                              PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hw PUBLIC engine_env Threads::Threads PRIVATE PkgConfig::LIBUSB artiqn_flags)
