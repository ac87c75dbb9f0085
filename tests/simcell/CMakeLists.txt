trackpick_test(simcell_sim_backend_test SOURCES sim_backend_test.cpp DEPS trackpick::simcell TIMEOUT 300)
trackpick_test(simcell_sim_grasp_renderer_test SOURCES sim_grasp_renderer_test.cpp DEPS trackpick::simcell TIMEOUT 300)
