trackpick_test(model_parts_test SOURCES parts_test.cpp DEPS trackpick::model TIMEOUT 60)
trackpick_test(model_cell_config_test SOURCES cell_config_test.cpp DEPS trackpick::model TIMEOUT 60)
trackpick_test(model_faults_test SOURCES faults_test.cpp DEPS trackpick::model TIMEOUT 60)
trackpick_test(model_part_mesh_test SOURCES part_mesh_test.cpp DEPS trackpick::model TIMEOUT 60)
