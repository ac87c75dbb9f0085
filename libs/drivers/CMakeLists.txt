find_package(PkgConfig REQUIRED)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
pkg_check_modules(FREENECT REQUIRED IMPORTED_TARGET GLOBAL libfreenect)
trackpick_library(drivers
  SOURCES src/register_bytes.cpp src/modbus_link.cpp src/robotiq_3f_registers.cpp src/robotiq_gripper.cpp src/conveyor_registers.cpp src/modbus_conveyor.cpp src/arm_stream.cpp src/udp_joint_group.cpp
          src/kinect_depth.cpp src/fakenect_recording.cpp src/kinect_camera.cpp
  PUBLIC_DEPS trackpick::common trackpick::hal Threads::Threads
  PRIVATE_DEPS PkgConfig::MODBUS PkgConfig::FREENECT)
