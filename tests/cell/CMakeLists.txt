trackpick_test(cell_sim_grasp_renderer_test SOURCES sim_grasp_renderer_test.cpp DEPS trackpick::cell TIMEOUT 300)
