#pragma once
/// @file Cameras: RgbdCamera (Kinect, eye to hand) with registered 640x480 RGB and depth in
/// metres, and RgbCamera (webcam, eye in hand). Frames carry intrinsics, timestamp, frame id.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "trackpick/hal/device.hpp"

namespace trackpick::hal {

/// Pinhole intrinsics in pixels; pixel (0,0) is the centre of the top-left pixel (OpenCV
/// convention). u = fx * x / z + cx, v = fy * y / z + cy in the optical frame (x right, y down,
/// z forward). All zero until a device or a calibration fills them. The one intrinsics type of
/// the stack: devices report it, calibration produces it, perception uses it (as
/// perception::Intrinsics).
struct Intrinsics {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  int width = 0, height = 0;
  /// Lens distortion, OpenCV's five coefficients (k1, k2, p1, p2, k3) on normalized coordinates:
  /// r^2 = x^2 + y^2, x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2),
  /// y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y, then
  /// u = fx x_d + cx, v = fy y_d + cy. All zero (the default) is the ideal pinhole, and every
  /// pixel <-> ray conversion is then exactly the pinhole formula (distortion.hpp).
  std::array<double, 5> dist{};
  bool distorted() const noexcept {
    return dist[0] != 0.0 || dist[1] != 0.0 || dist[2] != 0.0 || dist[3] != 0.0 || dist[4] != 0.0;
  }
  bool operator==(const Intrinsics&) const = default;
};

/// An 8-bit RGB image, row-major, top row first, 3 bytes per pixel.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;
  void resize(int w, int h) {
    width = w;
    height = h;
    data.assign(static_cast<std::size_t>(w) * h * 3, 0);
  }
};

/// A depth image [m] registered to the RGB image; 0 = invalid (out of range, grazing, hole).
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> data;
  void resize(int w, int h) {
    width = w;
    height = h;
    data.assign(static_cast<std::size_t>(w) * h, 0.f);
  }
  float at(int u, int v) const { return data[static_cast<std::size_t>(v) * width + u]; }
};

/// One RGB-D frame.
struct RgbdFrame {
  TimeNs stamp_ns = 0;         ///< capture (exposure) time on the common clock
  std::uint64_t sequence = 0;  ///< frame counter of the device
  std::string frame_id;        ///< optical frame name, e.g. "kinect"
  Intrinsics intrinsics;
  RgbImage rgb;
  DepthImage depth;
};

/// One RGB frame.
struct RgbFrame {
  TimeNs stamp_ns = 0;
  std::uint64_t sequence = 0;
  std::string frame_id;  ///< e.g. "webcam"
  Intrinsics intrinsics;
  RgbImage rgb;
};

/// Result of polling a camera.
enum class [[nodiscard]] FrameResult : std::uint8_t{kNewFrame, kNoNewFrame, kInvalidState, kFault};

/// RGB-D camera. grab() is called by a perception thread, not by the 1 kHz core.
class RgbdCamera : public Device {
 public:
  using Device::Device;
  virtual Intrinsics intrinsics() const noexcept = 0;
  /// Frame rate [Hz].
  virtual double rate_hz() const noexcept = 0;
  /// Copy the newest frame not yet returned into `out` (buffers reused; no allocation once
  /// `out` has the right size).
  virtual FrameResult grab(RgbdFrame& out) = 0;
};

/// RGB camera.
class RgbCamera : public Device {
 public:
  using Device::Device;
  virtual Intrinsics intrinsics() const noexcept = 0;
  virtual double rate_hz() const noexcept = 0;
  virtual FrameResult grab(RgbFrame& out) = 0;
};

}  // namespace trackpick::hal
