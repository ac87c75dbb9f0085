trackpick_test(record_mcap_test SOURCES mcap_test.cpp DEPS trackpick::record nlohmann_json::nlohmann_json
               TIMEOUT 120)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
trackpick_test(record_camera_test SOURCES camera_record_test.cpp
               DEPS trackpick::record nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs
               TIMEOUT 120)
target_include_directories(record_camera_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# independent peers (npm, pinned in node/package-lock.json): @mcap/core reads a 2-part run's
# recording, @foxglove/ws-protocol subscribes to the live view of a run
if(NOT TRACKPICK_ONLY_LAYERS)
  find_program(NODE node)
  find_program(NPM npm)
  if(NODE AND NPM)
    add_test(NAME record_node_peers
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/node/run-peers.sh $<TARGET_FILE:trackpick>
              ${CMAKE_CURRENT_BINARY_DIR}/peers)
    set_tests_properties(record_node_peers PROPERTIES TIMEOUT 600 LABELS "record;node"
      ENVIRONMENT "TRACKPICK_DATA=${CMAKE_SOURCE_DIR}/data")
  else()
    message(WARNING "node/npm not found: the recording and live-view peer tests are not run")
  endif()
endif()
