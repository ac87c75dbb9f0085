# Cell layer: the application: the backend interface the scenarios run on (simulated cell or
# real devices), the scenario runners, metrics and reports. It reads the cell model and never the
# simulator: the simulated backend is the simcell adapter library, chosen by the application.
file(GLOB TRACKPICK_CELL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
trackpick_library(cell
  SOURCES ${TRACKPICK_CELL_SOURCES}
  PUBLIC_DEPS trackpick::common trackpick::robot trackpick::motion trackpick::hal trackpick::control
              trackpick::model trackpick::perception trackpick::tracking trackpick::grasp trackpick::record
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json fmt::fmt spdlog::spdlog)
target_include_directories(trackpick_cell SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
