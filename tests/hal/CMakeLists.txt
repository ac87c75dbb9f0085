trackpick_test(hal_device_test SOURCES device_test.cpp DEPS trackpick::hal TIMEOUT 60)
trackpick_test(hal_fake_joint_group_test SOURCES fake_joint_group_test.cpp DEPS trackpick::hal TIMEOUT 60)
trackpick_test(hal_conveyor_gripper_test SOURCES conveyor_gripper_test.cpp DEPS trackpick::hal TIMEOUT 60)
trackpick_test(hal_camera_faults_test SOURCES camera_faults_test.cpp DEPS trackpick::hal TIMEOUT 60)
trackpick_test(hal_belt_speed_profile_test SOURCES belt_speed_profile_test.cpp DEPS trackpick::hal TIMEOUT 60)
# distortion against OpenCV's own projectPoints / undistortPoints
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d)
trackpick_test(hal_distortion_test SOURCES distortion_test.cpp
  DEPS trackpick::hal opencv_core opencv_calib3d TIMEOUT 60)
target_include_directories(hal_distortion_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
trackpick_test(hal_device_faults_test SOURCES device_faults_test.cpp DEPS trackpick::hal TIMEOUT 60)
