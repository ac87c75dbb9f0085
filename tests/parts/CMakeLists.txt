trackpick_test(parts_import_test SOURCES import_test.cpp DEPS trackpick::parts trackpick::sim TIMEOUT 120)
