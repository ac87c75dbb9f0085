find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
add_library(trackpick_tracking_synth STATIC synthetic_scene.cpp)
target_include_directories(trackpick_tracking_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trackpick_tracking_synth PUBLIC trackpick::tracking opencv_core PRIVATE trackpick_warnings)

trackpick_test(tracking_test
  SOURCES segmentation_test.cpp belt_kalman_test.cpp part_queue_test.cpp interception_test.cpp belt_edge_test.cpp webcam_test.cpp revision_db_test.cpp
  DEPS trackpick::tracking trackpick_tracking_synth opencv_imgproc
  TIMEOUT 120)
trackpick_test(tracking_distortion_test SOURCES distortion_ray_test.cpp
  DEPS trackpick::tracking TIMEOUT 60)
