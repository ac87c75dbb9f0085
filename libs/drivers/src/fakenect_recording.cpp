#include "trackpick/drivers/fakenect_recording.hpp"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <filesystem>
#include <vector>

#include "trackpick/common/error.hpp"
#include "trackpick/drivers/kinect_depth.hpp"

namespace trackpick::drivers {

FakenectRecorder::FakenectRecorder(std::string directory) : dir_(std::move(directory)) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw Error("fakenect recording: cannot create " + dir_ + ": " + ec.message());
  index_ = std::fopen((dir_ + "/INDEX.txt").c_str(), "wb");
  if (index_ == nullptr) throw Error("fakenect recording: cannot write " + dir_ + "/INDEX.txt");
}

FakenectRecorder::FakenectRecorder(std::string directory, Live, int keep_frames)
    : dir_(std::move(directory)), live_(true), keep_frames_(keep_frames) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw Error("fakenect recording: cannot create " + dir_ + ": " + ec.message());
  const std::string index = dir_ + "/INDEX.txt";
  if (!std::filesystem::is_fifo(index, ec)) {  // (the owner may have made it already)
    std::filesystem::remove(index, ec);
    if (::mkfifo(index.c_str(), 0644) != 0)
      throw Error("fakenect recording: cannot create the pipe " + index);
  }
  const int fd = ::open(index.c_str(), O_WRONLY | O_CLOEXEC);  // waits for the replay
  if (fd < 0) throw Error("fakenect recording: cannot open the pipe " + index);
  index_ = ::fdopen(fd, "wb");
  if (index_ == nullptr) {
    ::close(fd);
    throw Error("fakenect recording: cannot open the pipe " + index);
  }
}

FakenectRecorder FakenectRecorder::live(std::string directory, int keep_frames) {
  return FakenectRecorder(std::move(directory), Live{}, keep_frames);
}

FakenectRecorder::FakenectRecorder(FakenectRecorder&& o) noexcept
    : dir_(std::move(o.dir_)),
      index_(o.index_),
      live_(o.live_),
      keep_frames_(o.keep_frames_),
      files_(std::move(o.files_)) {
  o.index_ = nullptr;
}

FakenectRecorder::~FakenectRecorder() {
  try {
    close();
  } catch (...) {  // a destructor must not throw
  }
}

std::size_t FakenectRecorder::unread_index_bytes() const noexcept {
  int n = 0;
  if (!live_ || index_ == nullptr || ::ioctl(::fileno(index_), FIONREAD, &n) != 0) return 0;
  return static_cast<std::size_t>(std::max(0, n));
}

void FakenectRecorder::close() {
  if (index_ != nullptr) std::fclose(index_);
  index_ = nullptr;
}

void FakenectRecorder::write_file(const std::string& name, const std::string& header,
                                  const void* data, std::size_t bytes) {
  if (index_ == nullptr) throw Error("fakenect recording: already closed");
  std::FILE* f = std::fopen((dir_ + "/" + name).c_str(), "wb");
  if (f == nullptr) throw Error("fakenect recording: cannot write " + dir_ + "/" + name);
  const bool ok = std::fwrite(header.data(), 1, header.size(), f) == header.size() &&
                  std::fwrite(data, 1, bytes, f) == bytes;
  if (std::fclose(f) != 0 || !ok) throw Error("fakenect recording: short write on " + name);
  if (std::fprintf(index_, "%s\n", name.c_str()) < 0 || (live_ && std::fflush(index_) != 0))
    throw Error("fakenect recording: cannot append to INDEX.txt");
  if (keep_frames_ <= 0) return;
  files_.push_back(name);
  while (files_.size() > 2 * static_cast<std::size_t>(keep_frames_)) {  // depth + RGB per frame
    std::error_code ec;
    std::filesystem::remove(dir_ + "/" + files_.front(), ec);
    files_.pop_front();
  }
}

void FakenectRecorder::add_raw(const hal::RgbImage& rgb, std::span<const std::uint16_t> raw,
                               double t, std::uint32_t ticks) {
  constexpr std::size_t n = static_cast<std::size_t>(kinect::kWidth) * kinect::kHeight;
  if (rgb.width != kinect::kWidth || rgb.height != kinect::kHeight || rgb.data.size() != 3 * n ||
      raw.size() != n)
    throw Error("fakenect recording: frames must be 640 x 480");
  std::vector<std::uint8_t> le(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    le[2 * i] = static_cast<std::uint8_t>(raw[i] & 0xFF);
    le[2 * i + 1] = static_cast<std::uint8_t>(raw[i] >> 8);
  }
  char stem[64];
  std::snprintf(stem, sizeof stem, "%.6f-%u", t, static_cast<unsigned>(ticks));
  write_file(std::string("d-") + stem + ".pgm", "P5 640 480 65535\n", le.data(), le.size());
  write_file(std::string("r-") + stem + ".ppm", "P6 640 480 255\n", rgb.data.data(),
             rgb.data.size());
}

void FakenectRecorder::add(const hal::RgbdFrame& frame, double t, std::uint32_t ticks) {
  constexpr std::size_t n = static_cast<std::size_t>(kinect::kWidth) * kinect::kHeight;
  if (frame.depth.width != kinect::kWidth || frame.depth.height != kinect::kHeight ||
      frame.depth.data.size() != n)
    throw Error("fakenect recording: frames must be 640 x 480");
  std::vector<std::uint16_t> raw(n);
  for (std::size_t i = 0; i < n; ++i) raw[i] = kinect::metres_to_raw(frame.depth.data[i]);
  add_raw(frame.rgb, raw, t, ticks);
}

}  // namespace trackpick::drivers
