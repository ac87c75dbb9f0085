trackpick_test(robot_test SOURCES model_test.cpp kinematics_test.cpp dynamics_test.cpp ik_test.cpp
  DEPS trackpick::robot TIMEOUT 180)
trackpick_test(robot_data_path_test SOURCES data_path_test.cpp DEPS trackpick::robot TIMEOUT 60)
