# Driver tests: each driver against a protocol peer in its own process on 127.0.0.1 (the peer
# picks a free port and prints it), so ctest may run them in parallel.
set(TRACKPICK_PEER_PYTHON /usr/bin/python3 CACHE FILEPATH
    "Interpreter of the driver test peers (Debian's, which has python3-pymodbus)")
add_library(trackpick_peer_process STATIC peer_process.cpp)
target_include_directories(trackpick_peer_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(trackpick_peer_process PRIVATE
  TRACKPICK_PEER_PYTHON="${TRACKPICK_PEER_PYTHON}" TRACKPICK_PEERS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/peers")
target_link_libraries(trackpick_peer_process PRIVATE trackpick_warnings)

trackpick_test(drivers_robotiq_gripper_test SOURCES robotiq_gripper_test.cpp
  DEPS trackpick::drivers trackpick_peer_process TIMEOUT 120)
trackpick_test(drivers_modbus_conveyor_test SOURCES modbus_conveyor_test.cpp
  DEPS trackpick::drivers trackpick_peer_process TIMEOUT 120)
trackpick_test(drivers_udp_joint_group_test SOURCES udp_joint_group_test.cpp
  DEPS trackpick::drivers trackpick::control trackpick::robot trackpick_peer_process TIMEOUT 120)

# Kinect: played back by libfreenect's replay library (Debian libfreenect-bin installs it in
# <libdir>/fakenect); the test re-runs itself with that directory on the library path
pkg_get_variable(TRACKPICK_FREENECT_LIBDIR libfreenect libdir)
trackpick_test(drivers_kinect_camera_test SOURCES kinect_camera_test.cpp
  DEPS trackpick::drivers PkgConfig::FREENECT TIMEOUT 120)
target_compile_definitions(drivers_kinect_camera_test PRIVATE
  TRACKPICK_FAKENECT_LIBDIR="${TRACKPICK_FREENECT_LIBDIR}/fakenect")

find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
trackpick_test(drivers_webcam_test SOURCES webcam_test.cpp
  DEPS trackpick::drivers opencv_core opencv_imgcodecs TIMEOUT 120)
target_include_directories(drivers_webcam_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
trackpick_test(drivers_devices_test SOURCES devices_test.cpp
  DEPS trackpick::drivers trackpick_peer_process TIMEOUT 120)

# the CLI's probe on devices that are not there (port 1 refuses; no peer needed)
if(TARGET trackpick)
  add_test(NAME cli_devices_check_unreachable
    COMMAND $<TARGET_FILE:trackpick> devices check --config ${CMAKE_CURRENT_SOURCE_DIR}/data/devices_unreachable.yaml)
  set_tests_properties(cli_devices_check_unreachable PROPERTIES TIMEOUT 60
    PASS_REGULAR_EXPRESSION "gripper +robotiq_modbus +fault +link: cannot connect.*conveyor +modbus_plc +fault +link: cannot connect.*webcam +v4l2 +fault +webcam: cannot open")
endif()
