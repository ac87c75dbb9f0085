#pragma once
/// @file Kinect v1 through libfreenect behind hal::RgbdCamera: 640 x 480 RGB and 11-bit depth
/// converted to metres (kinect_depth.hpp), paired newest with newest, with the device's frame
/// timestamps. Runs unchanged on libfreenect's replay library ("fakenect", FAKENECT_PATH set to
/// a recording, see fakenect_recording.hpp), which is how it is tested.
///
/// Lifecycle: configure() initialises libfreenect, opens the device (a replay without its
/// recording fails here) and sets the modes; activate() starts both streams and the event
/// thread; grab() (perception thread, not the 1 kHz cycle) returns the newest pair once both
/// images are newer than the last one returned; deactivate() stops the thread and the streams.
/// Faults, latched and named: no frame within frame_timeout_s ("time-out"), the event loop
/// failing (device unplugged, or the end of a replay: "device lost"), a depth frame that is not
/// 11-bit ("malformed depth frame").
#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "trackpick/hal/camera.hpp"

struct _freenect_context;
struct _freenect_device;

namespace trackpick::drivers {

struct KinectCameraConfig {
  int device_index = 0;
  /// Kinect v1 nominal RGB intrinsics (a calibration replaces them).
  hal::Intrinsics intrinsics{525.0, 525.0, 319.5, 239.5, 640, 480};
  std::string frame_id = "kinect";
  double frame_timeout_s = 1.0;
};

/// The device's timestamps of the last frame pair returned by grab().
struct KinectTicks {
  std::uint32_t rgb = 0;
  std::uint32_t depth = 0;
};

class KinectCamera final : public hal::RgbdCamera {
 public:
  /// @throws Error on bad settings.
  KinectCamera(std::string name, KinectCameraConfig config);
  ~KinectCamera() override;

  hal::Intrinsics intrinsics() const noexcept override { return config_.intrinsics; }
  double rate_hz() const noexcept override { return 30.0; }
  hal::FrameResult grab(hal::RgbdFrame& out) override;
  KinectTicks device_ticks() const noexcept { return ticks_; }

 protected:
  hal::Result on_configure() override;
  hal::Result on_activate() override;
  hal::Result on_deactivate() override;
  hal::Result on_reset_fault() override;

 private:
  static void on_depth(_freenect_device* dev, void* data, std::uint32_t ticks);
  static void on_video(_freenect_device* dev, void* data, std::uint32_t ticks);
  void run();
  void stop_thread();
  void shutdown();

  KinectCameraConfig config_;
  _freenect_context* ctx_ = nullptr;
  _freenect_device* dev_ = nullptr;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> lost_{false};

  std::mutex mutex_;  // guards the back buffers below (event thread <-> grab)
  std::vector<std::uint16_t> depth_back_;
  std::vector<std::uint8_t> rgb_back_;
  std::uint64_t depth_count_ = 0, rgb_count_ = 0;
  std::uint32_t depth_ticks_ = 0, rgb_ticks_ = 0;
  std::int64_t depth_host_ns_ = 0;

  std::vector<std::uint16_t> depth_front_;
  std::uint64_t taken_depth_ = 0, taken_rgb_ = 0, sequence_ = 0;
  std::int64_t last_frame_ns_ = 0;
  KinectTicks ticks_;
};

}  // namespace trackpick::drivers
