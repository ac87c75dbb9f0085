# The plant server and the job through the real drivers: `trackpick plant` and `trackpick run`
# in two processes on 127.0.0.1 (the ports and pipes of data/plant_cell.yaml: one at a time).
if(TARGET trackpick)
  pkg_get_variable(TRACKPICK_PLANT_FREENECT_LIBDIR libfreenect libdir)
  add_executable(plant_run_test plant_run_test.cpp)
  target_link_libraries(plant_run_test PRIVATE trackpick_warnings trackpick_test_support
    GTest::gtest_main trackpick::cell nlohmann_json::nlohmann_json)
  target_compile_definitions(plant_run_test PRIVATE
    TRACKPICK_BIN="$<TARGET_FILE:trackpick>"
    TRACKPICK_FAKENECT_LIBDIR="${TRACKPICK_PLANT_FREENECT_LIBDIR}/fakenect")
  add_dependencies(plant_run_test trackpick)
  gtest_discover_tests(plant_run_test DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE LABELS integration
               ENVIRONMENT "TRACKPICK_DATA=${CMAKE_SOURCE_DIR}/data")
endif()
