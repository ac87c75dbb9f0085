# The cell over the real drivers behind the cell layer's backend interface: DeviceBackend (the
# drivers the cell file's devices: section names, the control core in lockstep with the robot
# controller's states, the devices' stamps on the cell's clock). The application picks it when
# the cell file names real devices.
trackpick_library(devcell
  SOURCES src/cell_clock.cpp src/device_backend.cpp
  PUBLIC_DEPS trackpick::cell trackpick::drivers trackpick::model trackpick::control trackpick::hal
  PRIVATE_DEPS trackpick::robot fmt::fmt spdlog::spdlog)
