# End-to-end runs of the cell on the simulated cell (slow: minutes of simulated time).
trackpick_test(integration_static_cell_test SOURCES static_cell_test.cpp DEPS trackpick::simcell nlohmann_json::nlohmann_json
               TIMEOUT 1500 LABELS integration)
trackpick_test(integration_tracking_cell_test SOURCES tracking_cell_test.cpp DEPS trackpick::simcell nlohmann_json::nlohmann_json
               TIMEOUT 1500 LABELS integration)
trackpick_test(integration_eye_in_hand_cell_test SOURCES eye_in_hand_cell_test.cpp DEPS trackpick::simcell nlohmann_json::nlohmann_json
               TIMEOUT 600 LABELS integration)
trackpick_test(integration_faults_cell_test SOURCES faults_cell_test.cpp DEPS trackpick::simcell nlohmann_json::nlohmann_json
               TIMEOUT 600 LABELS integration)
