find_package(urdfdom REQUIRED)
# tinyxml2 checks a URDF before urdfdom (TinyXML 2.6.2) parses it (src/load_urdf.cpp)
find_package(tinyxml2 REQUIRED)
trackpick_library(robot
  SOURCES src/model.cpp src/load_yaml.cpp src/load_urdf.cpp src/data_path.cpp src/chain.cpp src/ik.cpp src/ik_eval.cpp
  PUBLIC_DEPS trackpick::common Eigen3::Eigen
  PRIVATE_DEPS urdfdom::urdfdom_model console_bridge::console_bridge tinyxml2::tinyxml2 fmt::fmt)
