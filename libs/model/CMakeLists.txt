# Cell model: the description of a cell that every layer above reads and none writes — the cell
# file (belt, light sensor, stations, platforms, gripper, cameras, feeder), the part types (their
# meshes, mass properties and stable poses), the gripper's finger geometry, and the fault spec a
# cell is qualified under. The simulator builds its world from it; the cell plans with it.
find_package(Qhull REQUIRED)
trackpick_library(model
  SOURCES src/cell_config.cpp src/gripper_geometry.cpp src/parts.cpp src/part_check.cpp src/faults.cpp
  PUBLIC_DEPS trackpick::common trackpick::hal trackpick::robot
  PRIVATE_DEPS Qhull::qhull_r fmt::fmt)
