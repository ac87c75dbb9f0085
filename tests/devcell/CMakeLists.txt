trackpick_test(devcell_cell_clock_test SOURCES cell_clock_test.cpp DEPS trackpick::devcell TIMEOUT 60)
