#pragma once
/// @file Wrist webcam through OpenCV's VideoCapture behind hal::RgbCamera: a V4L2 device
/// (`/dev/videoN`, or its index) or, through the same code path, a recorded video file or an
/// image sequence (`frames/img_%04d.png`), which is how it is tested.
///
/// Lifecycle: configure() opens the source and checks the frame size against the intrinsics;
/// activate() starts the capture thread (device sources deliver at their own rate; recorded
/// sources are paced at playback_hz); grab() (perception thread) returns the newest frame not
/// yet returned, converted to RGB; deactivate() stops the thread. Faults, latched and named: no
/// frame within frame_timeout_s ("time-out"), the source ending or the device going away
/// ("stream ended or device lost"), a frame of another size or type ("malformed frame").
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "trackpick/hal/camera.hpp"

namespace trackpick::drivers {

struct WebcamConfig {
  /// `/dev/videoN`, a bare device index ("0"), a video file or an image-sequence pattern.
  std::string source = "/dev/video0";
  hal::Intrinsics intrinsics{600.0, 600.0, 319.5, 239.5, 640, 480};
  std::string frame_id = "webcam";
  double frame_timeout_s = 1.0;
  /// Pace of recorded sources [Hz] (devices are paced by the device).
  double playback_hz = 30.0;
};

class Webcam final : public hal::RgbCamera {
 public:
  /// @throws Error on bad settings.
  Webcam(std::string name, WebcamConfig config);
  ~Webcam() override;

  hal::Intrinsics intrinsics() const noexcept override { return config_.intrinsics; }
  double rate_hz() const noexcept override { return config_.playback_hz; }
  hal::FrameResult grab(hal::RgbFrame& out) override;

 protected:
  hal::Result on_configure() override;
  hal::Result on_activate() override;
  hal::Result on_deactivate() override;
  hal::Result on_reset_fault() override;

 private:
  struct Capture;  // OpenCV stays out of the header
  void run();
  void stop_thread();

  WebcamConfig config_;
  bool device_ = false;
  std::unique_ptr<Capture> capture_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  enum class StreamFault : std::uint8_t { kNone, kEnded, kMalformed };
  std::atomic<StreamFault> stream_fault_{StreamFault::kNone};

  std::mutex mutex_;  // guards back_, back_count_, back_stamp_ns_
  std::vector<std::uint8_t> back_;
  std::uint64_t back_count_ = 0;
  std::int64_t back_stamp_ns_ = 0;
  std::uint64_t taken_ = 0;
  std::int64_t last_frame_ns_ = 0;
};

}  // namespace trackpick::drivers
