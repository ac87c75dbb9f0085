# parts: a user's part from its mesh file (STL, PLY, OBJ): the closed-solid check, mass
# properties, stable poses with their drop probability, symmetry, and a collision model of convex
# pieces (HACD, Debian's libbullet-extras-dev, for a non-convex part). `trackpick parts add` writes
# the result into the cell's data through model::add_part. HACD stays private. Grasp generation
# (grasp_gen.cpp) scores candidate grasps from the geometry; the simulated check is the caller's.
find_path(HACD_INCLUDE_DIR hacdHACD.h PATH_SUFFIXES bullet/HACD REQUIRED)
find_library(HACD_LIBRARY NAMES HACD REQUIRED)
trackpick_library(parts
  SOURCES src/import.cpp src/decompose.cpp src/grasp_gen.cpp
  PUBLIC_DEPS trackpick::common trackpick::model trackpick::perception trackpick::grasp
  PRIVATE_DEPS ${HACD_LIBRARY} fmt::fmt)
target_include_directories(trackpick_parts SYSTEM PRIVATE ${HACD_INCLUDE_DIR})
