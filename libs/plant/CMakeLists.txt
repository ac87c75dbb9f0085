# The plant server: the simulated cell in its own process behind the real devices' protocols
# (UDP arm streaming, Modbus TCP gripper and conveyor PLC, a live fakenect recording for the
# Kinect, a YUV4MPEG2 pipe for the webcam), so the cell runs through the real drivers.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
trackpick_library(plant
  SOURCES src/modbus_server.cpp src/frame_streams.cpp src/plant_server.cpp
  PUBLIC_DEPS trackpick::sim trackpick::drivers trackpick::model trackpick::robot trackpick::hal Threads::Threads
  PRIVATE_DEPS PkgConfig::MODBUS nlohmann_json::nlohmann_json fmt::fmt spdlog::spdlog)
