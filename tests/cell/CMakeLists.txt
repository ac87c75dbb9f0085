trackpick_test(cell_report_test SOURCES run_summary_test.cpp report_test.cpp DEPS trackpick::cell nlohmann_json::nlohmann_json)
trackpick_test(cell_sim_grasp_renderer_test SOURCES sim_grasp_renderer_test.cpp DEPS trackpick::cell TIMEOUT 300)
