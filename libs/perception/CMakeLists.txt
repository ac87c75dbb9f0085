# perception: camera model & calibration, depth -> cloud, CPU depth rendering, model DB from CAD,
# recognizer, evaluation. PCL and OpenCV stay private (only src/*.cpp include them).
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search features filters segmentation sample_consensus surface registration)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(assimp REQUIRED)
trackpick_library(perception
  SOURCES src/camera.cpp src/mesh.cpp src/raster_renderer.cpp src/kinect_noise.cpp
          src/geometry_pcl.cpp src/descriptors_pcl.cpp src/model_db.cpp src/model_db_io.cpp
          src/recognizer_pcl.cpp src/plane_fit_pcl.cpp src/synthetic_scene.cpp src/evaluation.cpp src/calibration_cv.cpp src/hand_eye_refine.cpp
          src/image_io_cv.cpp src/overlay.cpp src/snapshot.cpp
  PUBLIC_DEPS trackpick::common trackpick::hal
  PRIVATE_DEPS ${PCL_LIBRARIES} ${OpenCV_LIBS} assimp::assimp nlohmann_json::nlohmann_json)
target_include_directories(trackpick_perception SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(trackpick_perception PRIVATE ${PCL_DEFINITIONS})
