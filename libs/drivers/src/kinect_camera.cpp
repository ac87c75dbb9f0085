#include "trackpick/drivers/kinect_camera.hpp"

#include <libfreenect.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/drivers/kinect_depth.hpp"

namespace trackpick::drivers {

using hal::FrameResult;
using hal::Result;

namespace {
constexpr std::size_t kPixels = static_cast<std::size_t>(kinect::kWidth) * kinect::kHeight;
}

KinectCamera::KinectCamera(std::string name, KinectCameraConfig config)
    : hal::RgbdCamera(std::move(name)), config_(std::move(config)) {
  if (config_.device_index < 0) throw Error("kinect: device_index must be >= 0");
  if (!(config_.frame_timeout_s > 0.0 && config_.frame_timeout_s <= 60.0))
    throw Error("kinect: frame_timeout_s must be in (0, 60]");
  if (config_.intrinsics.width != kinect::kWidth || config_.intrinsics.height != kinect::kHeight)
    throw Error("kinect: intrinsics must be for 640 x 480");
}

KinectCamera::~KinectCamera() {
  stop_thread();
  shutdown();
}

void KinectCamera::on_depth(_freenect_device* dev, void* data, std::uint32_t ticks) {
  auto* self = static_cast<KinectCamera*>(freenect_get_user(dev));
  std::lock_guard lock(self->mutex_);
  std::memcpy(self->depth_back_.data(), data, kPixels * sizeof(std::uint16_t));
  self->depth_ticks_ = ticks;
  self->depth_host_ns_ = monotonic_ns();
  ++self->depth_count_;
}

void KinectCamera::on_video(_freenect_device* dev, void* data, std::uint32_t ticks) {
  auto* self = static_cast<KinectCamera*>(freenect_get_user(dev));
  std::lock_guard lock(self->mutex_);
  std::memcpy(self->rgb_back_.data(), data, kPixels * 3);
  self->rgb_ticks_ = ticks;
  ++self->rgb_count_;
}

void KinectCamera::run() {
  while (!stop_.load(std::memory_order_relaxed)) {
    timeval timeout{0, 100'000};  // the real library returns at least every 0.1 s
    if (freenect_process_events_timeout(ctx_, &timeout) < 0) {
      lost_.store(true, std::memory_order_release);
      return;
    }
  }
}

void KinectCamera::stop_thread() {
  if (!thread_.joinable()) return;
  stop_.store(true, std::memory_order_relaxed);
  thread_.join();
}

void KinectCamera::shutdown() {
  if (dev_ != nullptr) freenect_close_device(dev_);
  if (ctx_ != nullptr) freenect_shutdown(ctx_);
  dev_ = nullptr;
  ctx_ = nullptr;
}

Result KinectCamera::on_configure() {
  // the replay library ends the process when its recording is missing: check first
  if (const char* replay = std::getenv("FAKENECT_PATH"); replay != nullptr) {
    std::error_code ec;
    const std::filesystem::path index = std::filesystem::path(replay) / "INDEX.txt";
    // a file, or the named pipe of a recording written while it plays
    if (!std::filesystem::is_regular_file(index, ec) && !std::filesystem::is_fifo(index, ec))
      return set_fault("kinect: replay recording not found (no INDEX.txt under FAKENECT_PATH)");
  }
  depth_back_.assign(kPixels, kinect::kNoDepth);
  depth_front_.assign(kPixels, kinect::kNoDepth);
  rgb_back_.assign(kPixels * 3, 0);
  if (freenect_init(&ctx_, nullptr) < 0) {
    ctx_ = nullptr;
    return set_fault("kinect: cannot initialise libfreenect");
  }
  freenect_select_subdevices(ctx_, FREENECT_DEVICE_CAMERA);
  if (freenect_num_devices(ctx_) <= config_.device_index) {
    shutdown();
    return set_fault("kinect: no device at that index");
  }
  if (freenect_open_device(ctx_, &dev_, config_.device_index) < 0) {
    dev_ = nullptr;
    shutdown();
    return set_fault("kinect: cannot open the device");
  }
  freenect_set_user(dev_, this);
  freenect_set_depth_callback(dev_, &KinectCamera::on_depth);
  freenect_set_video_callback(dev_, &KinectCamera::on_video);
  if (freenect_set_video_mode(
          dev_, freenect_find_video_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_VIDEO_RGB)) < 0 ||
      freenect_set_depth_mode(
          dev_, freenect_find_depth_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_DEPTH_11BIT)) < 0) {
    shutdown();
    return set_fault("kinect: the device refuses 640 x 480 RGB / 11-bit depth");
  }
  return Result::kOk;
}

Result KinectCamera::on_activate() {
  if (freenect_start_depth(dev_) < 0 || freenect_start_video(dev_) < 0)
    return set_fault("kinect: cannot start the streams");
  lost_.store(false);
  stop_.store(false);
  last_frame_ns_ = monotonic_ns();
  thread_ = std::thread([this] { run(); });
  return Result::kOk;
}

Result KinectCamera::on_deactivate() {
  stop_thread();
  (void)freenect_stop_depth(dev_);
  (void)freenect_stop_video(dev_);
  return Result::kOk;
}

Result KinectCamera::on_reset_fault() {
  stop_thread();
  shutdown();
  return on_configure();
}

FrameResult KinectCamera::grab(hal::RgbdFrame& out) {
  if (state() == hal::State::kFault) return FrameResult::kFault;
  if (!active()) return FrameResult::kInvalidState;
  bool fresh = false;
  {
    std::lock_guard lock(mutex_);
    if (depth_count_ > taken_depth_ && rgb_count_ > taken_rgb_) {
      fresh = true;
      taken_depth_ = depth_count_;
      taken_rgb_ = rgb_count_;
      depth_front_.swap(depth_back_);
      out.rgb.width = kinect::kWidth;
      out.rgb.height = kinect::kHeight;
      out.rgb.data.assign(rgb_back_.begin(), rgb_back_.end());
      out.stamp_ns = depth_host_ns_;
      ticks_ = {rgb_ticks_, depth_ticks_};
    }
  }
  const std::int64_t now = monotonic_ns();
  if (!fresh) {
    if (lost_.load(std::memory_order_acquire)) {
      (void)set_fault("kinect: device lost (the event loop failed or the replay ended)");
      return FrameResult::kFault;
    }
    if (now - last_frame_ns_ > static_cast<std::int64_t>(config_.frame_timeout_s * 1e9)) {
      (void)set_fault("kinect: time-out, no frame within frame_timeout_s");
      return FrameResult::kFault;
    }
    return FrameResult::kNoNewFrame;
  }
  last_frame_ns_ = now;
  if (out.depth.width != kinect::kWidth || out.depth.height != kinect::kHeight ||
      out.depth.data.size() != kPixels)
    out.depth.resize(kinect::kWidth, kinect::kHeight);
  const kinect::DepthResult d = kinect::convert_depth(depth_front_, out.depth.data);
  if (d != kinect::DepthResult::kOk) {
    (void)set_fault(kinect::describe(d));
    return FrameResult::kFault;
  }
  out.sequence = ++sequence_;
  out.frame_id = config_.frame_id;
  out.intrinsics = config_.intrinsics;
  return FrameResult::kNewFrame;
}

}  // namespace trackpick::drivers
