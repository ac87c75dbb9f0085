find_package(PkgConfig REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc videoio)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
pkg_check_modules(FREENECT REQUIRED IMPORTED_TARGET GLOBAL libfreenect)
trackpick_library(drivers
  SOURCES src/register_bytes.cpp src/modbus_link.cpp src/robotiq_3f_registers.cpp src/robotiq_gripper.cpp src/conveyor_registers.cpp src/modbus_conveyor.cpp src/arm_stream.cpp src/udp_joint_group.cpp
          src/kinect_depth.cpp src/fakenect_recording.cpp src/kinect_camera.cpp src/webcam.cpp src/devices.cpp
  PUBLIC_DEPS trackpick::common trackpick::hal Threads::Threads
  PRIVATE_DEPS PkgConfig::MODBUS PkgConfig::FREENECT opencv_core opencv_imgproc opencv_videoio)
# OpenCV stays private (only src/webcam.cpp src/devices.cpp includes it)
target_include_directories(trackpick_drivers SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
