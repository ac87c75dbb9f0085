find_package(mujoco REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS EGL)
find_package(Qhull REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
trackpick_library(sim
  SOURCES src/depth_model.cpp src/gl_context.cpp src/mjcf.cpp
          src/world.cpp src/create.cpp src/image_io.cpp src/hold.cpp src/realtime_bench.cpp src/sim_devices.cpp src/grasp_scene.cpp src/grasp_trial.cpp
  PUBLIC_DEPS trackpick::common trackpick::hal trackpick::robot trackpick::model
  PRIVATE_DEPS mujoco::mujoco OpenGL::EGL Qhull::qhull_r opencv_core opencv_imgproc opencv_imgcodecs ${CMAKE_DL_LIBS})
