trackpick_library(hal
  SOURCES src/device.cpp src/distortion.cpp src/fake_joint_group.cpp src/gripper.cpp src/conveyor.cpp src/kinect_depth_model.cpp src/camera_faults.cpp src/belt_speed_profile.cpp src/device_faults.cpp
  PUBLIC_DEPS trackpick::common)
