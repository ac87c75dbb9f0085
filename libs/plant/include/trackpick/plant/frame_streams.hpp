#pragma once
/// @file The plant's camera outputs, each fed by the plant loop and written by a thread of its
/// own so that file and pipe I/O never holds the physics:
/// - KinectStream: a live fakenect recording (drivers::FakenectRecorder::live): the client's
///   KinectCamera plays it through libfreenect's replay library (FAKENECT_PATH = the
///   directory), frame by frame as the plant renders them.
/// - WebcamStream: a YUV4MPEG2 stream (4:4:4, BT.601 studio range) into a named pipe, which the
///   client's Webcam driver opens as a video source (OpenCV's FFmpeg reader).
/// Each keeps only the newest frame posted: a reader that falls behind loses frames, as a
/// camera's own buffer does. Both pipes are created by the constructor; the threads open them
/// when a reader comes, and wait for the next one when it goes.
/// The destructors remove the pipes (a pipe left by a plant killed outright makes a reader wait
/// in its open() until a plant serves it again).
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "trackpick/hal/camera.hpp"

namespace trackpick::plant {

class KinectStream {
 public:
  /// Creates `directory` and its INDEX.txt pipe. @throws Error on I/O errors.
  explicit KinectStream(std::string directory);
  ~KinectStream();
  KinectStream(const KinectStream&) = delete;
  KinectStream& operator=(const KinectStream&) = delete;
  /// The newest frame, taken at plant time `t_s` [s].
  void post(const hal::RgbdFrame& frame, double t_s);
  std::uint64_t written() const noexcept { return written_.load(); }
  const std::string& directory() const noexcept { return dir_; }

 private:
  void run();
  void serve();  // one replay, until it goes away
  bool stopping();
  std::string dir_;
  std::mutex mutex_;
  std::condition_variable cv_;
  hal::RgbdFrame slot_;
  double slot_t_s_ = 0;
  bool fresh_ = false, stop_ = false;
  std::atomic<std::uint64_t> written_{0};
  std::atomic<bool> done_{false};  // the thread left run()
  std::thread thread_;
};

class WebcamStream {
 public:
  /// Creates the named pipe `path` (replacing a file there). @throws Error on I/O errors.
  WebcamStream(std::string path, int width, int height, double rate_hz);
  ~WebcamStream();
  WebcamStream(const WebcamStream&) = delete;
  WebcamStream& operator=(const WebcamStream&) = delete;
  void post(const hal::RgbImage& image);
  std::uint64_t written() const noexcept { return written_.load(); }

 private:
  void run();
  void serve();  // one reader, until it goes away
  bool stopping();
  std::string path_;
  int width_, height_;
  double rate_hz_;
  std::mutex mutex_;
  std::condition_variable cv_;
  hal::RgbImage slot_;
  bool fresh_ = false, stop_ = false;
  std::atomic<std::uint64_t> written_{0};
  std::atomic<bool> done_{false};  // the thread left run()
  std::thread thread_;
};

/// RGB (8 bit) -> planar Y, Cb, Cr (4:4:4, BT.601 studio range 16-235 / 16-240), what the
/// YUV4MPEG2 stream carries. `out` gets 3 x width x height bytes.
void rgb_to_yuv444(const hal::RgbImage& rgb, std::string& out);

}  // namespace trackpick::plant
