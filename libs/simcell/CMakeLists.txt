# The simulated cell behind the cell layer's backend interface: SimBackend (the MuJoCo world,
# the sim devices and the control core in lockstep) and the simulated grasp-image renderer. The
# application wires it in where a real cell's backend would go.
trackpick_library(simcell
  SOURCES src/sim_backend.cpp src/sim_grasp_renderer.cpp
  PUBLIC_DEPS trackpick::cell trackpick::sim trackpick::model
  PRIVATE_DEPS fmt::fmt spdlog::spdlog)
