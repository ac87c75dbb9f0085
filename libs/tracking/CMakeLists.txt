# Tracking layer (thesis ch. 6, §7.2-7.3.1): eye-to-hand background/contour segmentation and
# localization, belt Kalman filter, part queue, interception targets, eye-in-hand webcam
# tracking, Hough belt edge, aim-off and the revision database. No MuJoCo/sim/control here.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
trackpick_library(tracking
  SOURCES src/types.cpp src/segmentation.cpp src/localization.cpp src/belt_kalman.cpp
          src/part_queue.cpp src/interception.cpp src/webcam_tracker.cpp src/belt_edge.cpp
          src/pose_modification.cpp src/revision_db.cpp src/image_io.cpp
  PUBLIC_DEPS trackpick::common trackpick::hal Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json fmt::fmt)
target_include_directories(trackpick_tracking SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
