# one CLI, one source file per subcommand group (cmd_*.cpp), each registering itself. The commands
# are an object library so the CLI conventions test (tests/app) builds the same command tree.
file(GLOB TRACKPICK_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_library(trackpick_cli OBJECT command.cpp sim_scenes.cpp run_dds.cpp ${TRACKPICK_CMD_SOURCES})
target_include_directories(trackpick_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trackpick_cli PRIVATE trackpick_warnings
  PUBLIC CLI11::CLI11 nlohmann_json::nlohmann_json)
foreach(layer IN LISTS TRACKPICK_LAYERS)
  if(TARGET trackpick_${layer})
    target_link_libraries(trackpick_cli PUBLIC trackpick::${layer})
  endif()
endforeach()
add_executable(trackpick main.cpp)
target_link_libraries(trackpick PRIVATE trackpick_warnings trackpick_cli)
set_target_properties(trackpick PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS trackpick RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
