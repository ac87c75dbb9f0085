# DDS layer: the cell on DDS with ROS 2 conventions through Eclipse Cyclone DDS (Debian
# cyclonedds-dev; idlc from cyclonedds-tools). The IDL's C types are generated into the build
# tree and compiled into this library (docs/dds.md).
enable_language(C)
find_package(CycloneDDS REQUIRED)
set(TRACKPICK_DDS_IDL ${CMAKE_CURRENT_SOURCE_DIR}/idl/trackpick_dds.idl)
set(TRACKPICK_DDS_GEN ${CMAKE_CURRENT_BINARY_DIR}/generated)
find_program(TRACKPICK_IDLC idlc HINTS /usr/bin REQUIRED)
add_custom_command(
  OUTPUT ${TRACKPICK_DDS_GEN}/trackpick_dds.c ${TRACKPICK_DDS_GEN}/trackpick_dds.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${TRACKPICK_DDS_GEN}
  COMMAND ${TRACKPICK_IDLC} -o ${TRACKPICK_DDS_GEN} ${TRACKPICK_DDS_IDL}
  DEPENDS ${TRACKPICK_DDS_IDL}
  COMMENT "idlc: the DDS types of trackpick_dds.idl")
trackpick_library(dds
  SOURCES src/cell_bridge.cpp src/line_bus.cpp ${TRACKPICK_DDS_GEN}/trackpick_dds.c
  PUBLIC_DEPS trackpick::common trackpick::robot trackpick::control trackpick::record
  PRIVATE_DEPS CycloneDDS::ddsc fmt::fmt)
target_include_directories(trackpick_dds PRIVATE ${TRACKPICK_DDS_GEN})
# the generated C is not ours: no warnings flags of the C++ code
set_source_files_properties(${TRACKPICK_DDS_GEN}/trackpick_dds.c PROPERTIES COMPILE_OPTIONS "-w")
