trackpick_test(common_test SOURCES config_test.cpp spsc_ring_test.cpp mailbox_test.cpp rotation_test.cpp stats_test.cpp seed_test.cpp
  DEPS trackpick::common)
