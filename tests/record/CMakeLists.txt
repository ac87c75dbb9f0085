trackpick_test(record_mcap_test SOURCES mcap_test.cpp DEPS trackpick::record TIMEOUT 120)
