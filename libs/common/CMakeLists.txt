trackpick_library(common
  SOURCES src/config.cpp src/error.cpp src/log.cpp src/stats.cpp src/rotation.cpp src/install_dirs.cpp
  PUBLIC_DEPS Eigen3::Eigen yaml-cpp spdlog::spdlog fmt::fmt Threads::Threads)
