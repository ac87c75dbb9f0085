# A line of several robots on one belt (docs/line.md): the sections of the simulated belt that
# hand parts on to each other (SectionLink), a robot cell as one robot of the line
# (RobotMember), the infeed and the coordinator that assigns the parts (Coordinator), all over
# DDS (libs/dds's LineBus).
trackpick_library(line
  SOURCES src/assign.cpp src/section_link.cpp src/robot_member.cpp src/coordinator.cpp
  PUBLIC_DEPS trackpick::cell trackpick::dds trackpick::sim trackpick::model trackpick::common
  PRIVATE_DEPS fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json)
