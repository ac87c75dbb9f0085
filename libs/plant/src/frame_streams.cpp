#include "trackpick/plant/frame_streams.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "trackpick/common/error.hpp"
#include "trackpick/drivers/fakenect_recording.hpp"

namespace trackpick::plant {

namespace {

void make_fifo(const std::string& path) {
  std::error_code ec;
  std::filesystem::remove(path, ec);
  if (::mkfifo(path.c_str(), 0644) != 0)
    throw Error("plant: cannot create the pipe " + path + ": " + std::strerror(errno));
}

// a reader of our own end unblocks a writer still waiting in open() for one
void unblock_open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd >= 0) ::close(fd);
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

bool write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

std::uint8_t clamp_byte(double v) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
}

}  // namespace

void rgb_to_yuv444(const hal::RgbImage& rgb, std::string& out) {
  const std::size_t n = static_cast<std::size_t>(rgb.width) * static_cast<std::size_t>(rgb.height);
  out.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = rgb.data[3 * i], g = rgb.data[3 * i + 1], b = rgb.data[3 * i + 2];
    out[i] = static_cast<char>(clamp_byte(16.0 + (65.481 * r + 128.553 * g + 24.966 * b) / 255.0));
    out[n + i] =
        static_cast<char>(clamp_byte(128.0 + (-37.797 * r - 74.203 * g + 112.0 * b) / 255.0));
    out[2 * n + i] =
        static_cast<char>(clamp_byte(128.0 + (112.0 * r - 93.786 * g - 18.214 * b) / 255.0));
  }
}

// ---- Kinect

KinectStream::KinectStream(std::string directory) : dir_(std::move(directory)) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw Error("plant: cannot create " + dir_ + ": " + ec.message());
  make_fifo(dir_ + "/INDEX.txt");
  thread_ = std::thread([this] { run(); });
}

KinectStream::~KinectStream() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  // (repeatedly: the thread may reach its open() only after one of these)
  while (!done_.load()) unblock_open(dir_ + "/INDEX.txt");
  thread_.join();
  std::error_code ec;  // no pipe without its writer: a replay started later finds no recording
  std::filesystem::remove(dir_ + "/INDEX.txt", ec);
}

void KinectStream::post(const hal::RgbdFrame& frame, double t_s) {
  {
    std::lock_guard lock(mutex_);
    slot_ = frame;
    slot_t_s_ = t_s;
    fresh_ = true;
  }
  cv_.notify_one();
}

bool KinectStream::stopping() {
  std::lock_guard lock(mutex_);
  return stop_;
}

void KinectStream::run() {
  while (!stopping()) {
    try {
      serve();
    } catch (const std::exception& e) {  // the replay went away: wait for the next one
      spdlog::info("plant: Kinect replay ended ({})", e.what());
    }
  }
  done_.store(true);
}

void KinectStream::serve() {
  // the frames of an earlier replay (the next one starts afresh)
  std::error_code ec;
  for (const auto& f : std::filesystem::directory_iterator(dir_, ec)) {
    const std::string n = f.path().filename().string();
    if (n.rfind("d-", 0) == 0 || n.rfind("r-", 0) == 0) std::filesystem::remove(f.path(), ec);
  }
  // the replay opens the pipe when the client's Kinect starts streaming
  drivers::FakenectRecorder rec = drivers::FakenectRecorder::live(dir_, 64);
  if (stopping()) return;
  spdlog::info("plant: Kinect replay connected ({})", dir_);
  // a reader this many index lines behind loses frames (two lines a frame, ~30 bytes each).
  // The replay's stdio buffer may hold what the pipe held at its last read besides: the 64
  // frames kept on disk cover both.
  constexpr std::size_t kMaxUnreadBytes = 8 * 2 * 32;
  hal::RgbdFrame frame;
  for (;;) {
    double t = 0;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [this] { return fresh_ || stop_; });
      if (stop_) return;
      std::swap(frame, slot_);
      t = slot_t_s_;
      fresh_ = false;
    }
    if (rec.unread_index_bytes() > kMaxUnreadBytes) continue;
    // recording time 0 for every frame: the replay sleeps the recording's gaps between frames
    // (none here), so it hands each frame on as soon as its index line arrives, and a reader
    // that fell behind catches up; the device timestamp: plant time [us] (wraps after 71 min)
    rec.add(frame, 0.0, static_cast<std::uint32_t>(std::llround(t * 1e6)));
    written_.fetch_add(1);
  }
}

// ---- webcam

WebcamStream::WebcamStream(std::string path, int width, int height, double rate_hz)
    : path_(std::move(path)), width_(width), height_(height), rate_hz_(rate_hz) {
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(path_).parent_path(), ec);
  make_fifo(path_);
  thread_ = std::thread([this] { run(); });
}

WebcamStream::~WebcamStream() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  while (!done_.load()) unblock_open(path_);
  thread_.join();
  std::error_code ec;  // a reader opening it later would wait for a writer forever
  std::filesystem::remove(path_, ec);
}

void WebcamStream::post(const hal::RgbImage& image) {
  {
    std::lock_guard lock(mutex_);
    slot_ = image;
    fresh_ = true;
  }
  cv_.notify_one();
}

bool WebcamStream::stopping() {
  std::lock_guard lock(mutex_);
  return stop_;
}

void WebcamStream::run() {
  while (!stopping()) serve();
  done_.store(true);
}

void WebcamStream::serve() {
  const int fd = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC);  // waits for the reader
  if (fd < 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    return;
  }
  if (stopping()) {
    ::close(fd);
    return;
  }
  spdlog::info("plant: webcam reader connected ({})", path_);
  (void)::fcntl(fd, F_SETPIPE_SZ, 1 << 20);  // room for one 4:4:4 frame
  const std::string header = fmt::format("YUV4MPEG2 W{} H{} F{}:1 Ip A1:1 C444\n", width_, height_,
                                         static_cast<int>(std::lround(rate_hz_)));
  bool ok = write_all(fd, header.data(), header.size());
  hal::RgbImage image;
  std::string planes;
  while (ok) {
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [this] { return fresh_ || stop_; });
      if (stop_) break;
      std::swap(image, slot_);
      fresh_ = false;
    }
    if (image.width != width_ || image.height != height_) continue;
    rgb_to_yuv444(image, planes);
    ok = write_all(fd, "FRAME\n", 6) && write_all(fd, planes.data(), planes.size());
    if (ok) written_.fetch_add(1);
  }
  if (!ok) spdlog::info("plant: webcam reader went away");
  ::close(fd);
}

}  // namespace trackpick::plant
