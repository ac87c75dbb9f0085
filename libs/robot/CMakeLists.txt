find_package(urdfdom REQUIRED)
trackpick_library(robot
  SOURCES src/model.cpp src/load_yaml.cpp src/load_urdf.cpp src/data_path.cpp src/chain.cpp src/ik.cpp src/ik_eval.cpp
  PUBLIC_DEPS trackpick::common Eigen3::Eigen
  PRIVATE_DEPS urdfdom::urdfdom_model console_bridge::console_bridge fmt::fmt)
