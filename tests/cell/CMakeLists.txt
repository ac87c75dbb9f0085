# The cell layer on the simulated cell (lockstep MuJoCo + control core). Each test binary runs a
# few seconds to a minute of simulated time; pick/place cases are separate ctest tests so they
# run in parallel.
trackpick_test(cell_motion_test SOURCES motion_test.cpp DEPS trackpick::simcell TIMEOUT 300)
trackpick_test(cell_pick_place_test SOURCES pick_place_test.cpp DEPS trackpick::simcell TIMEOUT 300)
trackpick_test(cell_part_contact_test SOURCES part_contact_test.cpp DEPS trackpick::simcell TIMEOUT 120)
trackpick_test(cell_report_test SOURCES run_summary_test.cpp report_test.cpp DEPS trackpick::cell nlohmann_json::nlohmann_json)
trackpick_test(cell_belt_transport_test SOURCES belt_transport_test.cpp DEPS trackpick::simcell TIMEOUT 300)
trackpick_test(cell_hand_guide_test SOURCES hand_guide_test.cpp DEPS trackpick::simcell TIMEOUT 120)
trackpick_test(cell_track_target_test SOURCES track_target_test.cpp DEPS trackpick::simcell TIMEOUT 120)
trackpick_test(cell_tools_test SOURCES tools_test.cpp DEPS trackpick::simcell TIMEOUT 120)
trackpick_test(cell_grasp_check_test SOURCES grasp_check_test.cpp DEPS trackpick::simcell TIMEOUT 300)
trackpick_test(cell_calibration_session_test SOURCES calibration_session_test.cpp DEPS trackpick::simcell TIMEOUT 300)
trackpick_test(cell_belt_plane_test SOURCES belt_plane_test.cpp DEPS trackpick::cell)
trackpick_test(cell_eye_in_hand_kalman_test SOURCES eye_in_hand_kalman_test.cpp DEPS trackpick::cell)
trackpick_test(cell_encoder_speed_test SOURCES encoder_speed_test.cpp DEPS trackpick::cell)
trackpick_test(cell_line_test SOURCES line_test.cpp DEPS trackpick::cell)
trackpick_test(cell_eye_in_hand_lifetime_test SOURCES eye_in_hand_lifetime_test.cpp DEPS trackpick::simcell TIMEOUT 300)
# the cell's tasks and planners on a scripted fake backend (no MuJoCo; fake_backend.hpp)
trackpick_test(cell_task_test SOURCES intercept_task_test.cpp eye_in_hand_task_test.cpp cell_task_test.cpp
               part_flow_test.cpp stop_recovery_test.cpp grasp_check_task_test.cpp
               static_fetch_test.cpp line_flow_test.cpp run_control_test.cpp DEPS trackpick::cell
               TIMEOUT 120)
target_include_directories(cell_task_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/control)
trackpick_test(cell_settings_test SOURCES cell_settings_test.cpp DEPS trackpick::cell)
# the arm's reach of a grasp where the static job picks (planning only, no MuJoCo)
trackpick_test(cell_grasp_reach_test SOURCES grasp_reach_test.cpp DEPS trackpick::cell TIMEOUT 60)
