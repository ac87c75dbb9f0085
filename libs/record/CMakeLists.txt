find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

# the Foxglove WebSocket server: websocketpp (Debian libwebsocketpp-dev, standalone asio from
# libasio-dev) does not compile as C++20, so its one translation unit is built as C++17 behind
# a header that does not include it
add_library(trackpick_record_ws OBJECT src/live_server.cpp)
set_target_properties(trackpick_record_ws PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_compile_definitions(trackpick_record_ws PRIVATE ASIO_STANDALONE)
target_include_directories(trackpick_record_ws PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_SOURCE_DIR}/libs/common/include)
target_link_libraries(trackpick_record_ws PRIVATE trackpick_warnings nlohmann_json::nlohmann_json
  fmt::fmt Threads::Threads)

# camera frames: JPEG through OpenCV (private: no public header includes it)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)

trackpick_library(record
  SOURCES src/mcap.cpp src/recorder.cpp src/schemas.cpp src/control_channels.cpp src/run_recording.cpp
          src/image_encode.cpp
          $<TARGET_OBJECTS:trackpick_record_ws>
  PUBLIC_DEPS trackpick::common trackpick::control Threads::Threads
  PRIVATE_DEPS PkgConfig::ZSTD nlohmann_json::nlohmann_json fmt::fmt opencv_core opencv_imgproc
               opencv_imgcodecs)
target_include_directories(trackpick_record SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
