#include "trackpick/drivers/webcam.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <chrono>
#include <cmath>
#include <cstring>

#include "trackpick/common/clock.hpp"
#include "trackpick/common/error.hpp"

namespace trackpick::drivers {

using hal::FrameResult;
using hal::Result;

struct Webcam::Capture {
  cv::VideoCapture cap;
  cv::Mat bgr, rgb;
};

namespace {

// A named pipe as the source (a stream another process writes, e.g. the plant server's): OpenCV
// opens it blocking, so a pipe nobody writes to (left behind by a writer that died) would hang
// configure. Its reader end is opened here first without blocking and waited on for data at most
// the time-out; it stays open until OpenCV has its own, so the writer never sees no reader.
class PipeProbe {
 public:
  PipeProbe(const std::string& path, double timeout_s) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0 || !S_ISFIFO(st.st_mode)) return;  // not a pipe
    pipe_ = true;
    fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) return;
    pollfd pf{fd_, POLLIN, 0};
    written_ = ::poll(&pf, 1, static_cast<int>(std::lround(timeout_s * 1000))) > 0 &&
               (pf.revents & POLLIN) != 0;
  }
  ~PipeProbe() {
    if (fd_ >= 0) ::close(fd_);
  }
  PipeProbe(const PipeProbe&) = delete;
  PipeProbe& operator=(const PipeProbe&) = delete;
  /// Not a pipe, or a pipe with a writer that wrote within the time-out.
  bool ready() const noexcept { return !pipe_ || written_; }

 private:
  int fd_ = -1;
  bool pipe_ = false, written_ = false;
};

// "/dev/videoN" or "N" -> N; -1 for anything else (a file or a pattern)
int device_index(const std::string& s) {
  std::string digits = s.rfind("/dev/video", 0) == 0 ? s.substr(10) : s;
  if (digits.empty() || digits.size() > 3) return -1;
  for (char c : digits)
    if (c < '0' || c > '9') return -1;
  return std::stoi(digits);
}
}  // namespace

Webcam::Webcam(std::string name, WebcamConfig config)
    : hal::RgbCamera(std::move(name)), config_(std::move(config)) {
  if (config_.source.empty()) throw Error("webcam: empty source");
  if (config_.intrinsics.width <= 0 || config_.intrinsics.height <= 0)
    throw Error("webcam: intrinsics need the image size");
  if (!(config_.frame_timeout_s > 0.0 && config_.frame_timeout_s <= 60.0))
    throw Error("webcam: frame_timeout_s must be in (0, 60]");
  if (!(config_.playback_hz > 0.0 && config_.playback_hz <= 1000.0))
    throw Error("webcam: playback_hz must be in (0, 1000]");
}

Webcam::~Webcam() { stop_thread(); }

Result Webcam::on_configure() {
  capture_ = std::make_unique<Capture>();
  const int index = device_index(config_.source);
  device_ = index >= 0;
  // image sequences through OpenCV's own image reader (each image as it is, no rescaling)
  const int api = config_.source.find('%') != std::string::npos ? cv::CAP_IMAGES : cv::CAP_ANY;
  const PipeProbe probe(config_.source, config_.frame_timeout_s);
  if (!probe.ready())
    return set_fault("webcam: time-out, nothing written to the pipe within frame_timeout_s");
  const bool opened =
      device_ ? capture_->cap.open(index, cv::CAP_V4L2) : capture_->cap.open(config_.source, api);
  if (!opened) return set_fault("webcam: cannot open the source");
  if (device_) {
    (void)capture_->cap.set(cv::CAP_PROP_FRAME_WIDTH, config_.intrinsics.width);
    (void)capture_->cap.set(cv::CAP_PROP_FRAME_HEIGHT, config_.intrinsics.height);
  }
  back_.assign(static_cast<std::size_t>(config_.intrinsics.width) * config_.intrinsics.height * 3,
               0);
  return Result::kOk;
}

Result Webcam::on_activate() {
  stream_fault_.store(StreamFault::kNone);
  stop_.store(false);
  last_frame_ns_ = monotonic_ns();
  thread_ = std::thread([this] { run(); });
  return Result::kOk;
}

Result Webcam::on_deactivate() {
  stop_thread();
  return Result::kOk;
}

Result Webcam::on_reset_fault() {
  stop_thread();
  capture_.reset();
  return on_configure();
}

void Webcam::stop_thread() {
  if (!thread_.joinable()) return;
  stop_.store(true, std::memory_order_relaxed);
  thread_.join();
}

void Webcam::run() {
  using Clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / config_.playback_hz));
  auto next = Clock::now();
  const int w = config_.intrinsics.width, h = config_.intrinsics.height;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (!capture_->cap.read(capture_->bgr) || capture_->bgr.empty()) {
      stream_fault_.store(StreamFault::kEnded, std::memory_order_release);
      return;
    }
    const std::int64_t stamp = monotonic_ns();
    const cv::Mat& f = capture_->bgr;
    if (f.cols != w || f.rows != h || f.type() != CV_8UC3) {
      stream_fault_.store(StreamFault::kMalformed, std::memory_order_release);
      return;
    }
    cv::cvtColor(f, capture_->rgb, cv::COLOR_BGR2RGB);
    {
      std::lock_guard lock(mutex_);
      const cv::Mat& rgb = capture_->rgb;
      for (int v = 0; v < h; ++v)
        std::memcpy(back_.data() + static_cast<std::size_t>(v) * w * 3, rgb.ptr(v),
                    static_cast<std::size_t>(w) * 3);
      back_stamp_ns_ = stamp;
      ++back_count_;
    }
    if (!device_) {  // recorded sources: keep the recording's pace
      next += period;
      std::this_thread::sleep_until(next);
    }
  }
}

FrameResult Webcam::grab(hal::RgbFrame& out) {
  if (state() == hal::State::kFault) return FrameResult::kFault;
  if (!active()) return FrameResult::kInvalidState;
  const int w = config_.intrinsics.width, h = config_.intrinsics.height;
  bool fresh = false;
  {
    std::lock_guard lock(mutex_);
    if (back_count_ > taken_) {
      fresh = true;
      taken_ = back_count_;
      out.rgb.width = w;
      out.rgb.height = h;
      out.rgb.data.assign(back_.begin(), back_.end());
      out.stamp_ns = back_stamp_ns_;
    }
  }
  const std::int64_t now = monotonic_ns();
  if (fresh) {
    last_frame_ns_ = now;
    out.sequence = taken_;
    out.frame_id = config_.frame_id;
    out.intrinsics = config_.intrinsics;
    return FrameResult::kNewFrame;
  }
  switch (stream_fault_.load(std::memory_order_acquire)) {
    case StreamFault::kEnded:
      (void)set_fault("webcam: stream ended or device lost");
      return FrameResult::kFault;
    case StreamFault::kMalformed:
      (void)set_fault("webcam: malformed frame (size or pixel type differs from the intrinsics)");
      return FrameResult::kFault;
    case StreamFault::kNone:
      break;
  }
  if (now - last_frame_ns_ > static_cast<std::int64_t>(config_.frame_timeout_s * 1e9)) {
    (void)set_fault("webcam: time-out, no frame within frame_timeout_s");
    return FrameResult::kFault;
  }
  return FrameResult::kNoNewFrame;
}

}  // namespace trackpick::drivers
