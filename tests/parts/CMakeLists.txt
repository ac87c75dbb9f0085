trackpick_test(parts_import_test SOURCES import_test.cpp DEPS trackpick::parts trackpick::sim TIMEOUT 120)
trackpick_test(parts_grasp_gen_test SOURCES grasp_gen_test.cpp DEPS trackpick::parts trackpick::sim TIMEOUT 300)
