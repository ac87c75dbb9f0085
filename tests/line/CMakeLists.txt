# The line of several robots: its pieces in one process (line_unit_test), and `trackpick line`
# with its robot processes over DDS on the loopback (line_run_test).
trackpick_test(line_unit_test SOURCES line_unit_test.cpp DEPS trackpick::line trackpick::sim
  TIMEOUT 300)
if(TARGET trackpick)
  add_executable(line_run_test line_run_test.cpp)
  target_link_libraries(line_run_test PRIVATE trackpick_warnings trackpick_test_support
    GTest::gtest_main nlohmann_json::nlohmann_json fmt::fmt)
  target_compile_definitions(line_run_test PRIVATE TRACKPICK_BIN="$<TARGET_FILE:trackpick>")
  add_dependencies(line_run_test trackpick)
  gtest_discover_tests(line_run_test DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE LABELS integration
               ENVIRONMENT "TRACKPICK_DATA=${CMAKE_SOURCE_DIR}/data")
endif()
