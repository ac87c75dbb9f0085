#include "trackpick/sim/image_io.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fmt/format.h>

#include "trackpick/common/error.hpp"

namespace trackpick::sim {

void write_png(const std::string& path, const hal::RgbImage& img) {
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(path, bgr)) throw Error("cannot write image " + path);
}

void write_depth_png_mm(const std::string& path, const hal::DepthImage& depth) {
  cv::Mat mm(depth.height, depth.width, CV_16UC1);
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const double z = depth.at(u, v);
      mm.at<std::uint16_t>(v, u) =
          static_cast<std::uint16_t>(z > 0 && z < 65.0 ? std::lround(z * 1000.0) : 0);
    }
  if (!cv::imwrite(path, mm)) throw Error("cannot write depth image " + path);
}

hal::DepthImage read_depth_png_mm(const std::string& path) {
  const cv::Mat mm = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (mm.empty() || mm.type() != CV_16UC1) throw Error("not a 16-bit depth PNG: " + path);
  hal::DepthImage d;
  d.resize(mm.cols, mm.rows);
  for (int v = 0; v < mm.rows; ++v)
    for (int u = 0; u < mm.cols; ++u)
      d.data[static_cast<std::size_t>(v) * mm.cols + u] = mm.at<std::uint16_t>(v, u) * 0.001f;
  return d;
}

namespace {

// single-quoted for /bin/sh
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps)
    : path_(path), part_path_(path + ".part"), width_(width), height_(height) {
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw Error(fmt::format("video {}: frame size {}x{} must be positive and even (H.264 4:2:0)",
                            path, width, height));
  if (!(std::isfinite(fps) && fps > 0 && fps <= 240))
    throw Error(fmt::format("video {}: frame rate {} Hz outside (0, 240]", path, fps));
  if (std::system("command -v ffmpeg >/dev/null 2>&1") != 0)
    throw Error("video " + path +
                ": ffmpeg not found on PATH (Debian package ffmpeg; scripts/setup installs it)");
  // encoded under "<path>.part" and renamed by close(): a half-written video never has the final
  // name
  const std::string cmd = fmt::format(
      "ffmpeg -loglevel error -y -f rawvideo -pix_fmt rgb24 -s {}x{} -r {:.6g} -i - -c:v libx264 "
      "-preset veryfast -crf 23 -pix_fmt yuv420p "
      "-movflags +faststart -f mp4 {}",
      width, height, fps, shell_quote(part_path_));
  pipe_ = popen(cmd.c_str(), "w");
  if (!pipe_) throw Error("cannot start ffmpeg for " + path);
}

VideoWriter::~VideoWriter() {
  if (pipe_) pclose(pipe_);  // an unfinished video stays under .part
}

void VideoWriter::write(const hal::RgbImage& img) {
  if (!pipe_) throw Error("video " + path_ + ": already closed");
  if (img.width != width_ || img.height != height_)
    throw Error("video frame size mismatch for " + path_);
  if (std::fwrite(img.data.data(), 1, img.data.size(), pipe_) != img.data.size())
    throw Error("ffmpeg stopped accepting frames for " + path_);
  ++frames_;
}

void VideoWriter::close() {
  if (!pipe_) return;
  const int rc = pclose(pipe_);
  pipe_ = nullptr;
  if (rc != 0) throw Error("ffmpeg failed writing " + path_);
  std::error_code ec;
  std::filesystem::rename(part_path_, path_, ec);
  if (ec)
    throw Error("video " + path_ + ": cannot move the finished file into place: " + ec.message());
}

}  // namespace trackpick::sim
