# The line of several robots: its pieces in one process (line_unit_test), and `trackpick line`
# with its robot processes over DDS on the loopback (line_run_test), paused by a Fast DDS peer.
trackpick_test(line_unit_test SOURCES line_unit_test.cpp DEPS trackpick::line trackpick::sim
  TIMEOUT 300)
if(TARGET trackpick AND TARGET fastdds_peer AND TARGET trackpick_peer_process)
  add_executable(line_run_test line_run_test.cpp)
  target_link_libraries(line_run_test PRIVATE trackpick_warnings trackpick_test_support
    trackpick_peer_process GTest::gtest_main nlohmann_json::nlohmann_json fmt::fmt)
  # the plant's node: the Fast DDS peer of tests/dds
  target_compile_definitions(line_run_test PRIVATE TRACKPICK_BIN="$<TARGET_FILE:trackpick>"
    TRACKPICK_FASTDDS_PEER="$<TARGET_FILE:fastdds_peer>")
  add_dependencies(line_run_test trackpick fastdds_peer)
  gtest_discover_tests(line_run_test DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE LABELS integration
               ENVIRONMENT "TRACKPICK_DATA=${CMAKE_SOURCE_DIR}/data")
endif()
