#pragma once
/// @file Writing simulated images (PNG through OpenCV) and videos (H.264 MP4 through an ffmpeg
/// pipe). Tool-side only, never on the real-time path.
#include <cstdio>
#include <string>

#include "trackpick/hal/camera.hpp"

namespace trackpick::sim {

/// 8-bit RGB PNG. @throws Error naming the file.
void write_png(const std::string& path, const hal::RgbImage& img);
/// 16-bit PNG of depth in millimetres (0 = invalid). @throws Error naming the file.
void write_depth_png_mm(const std::string& path, const hal::DepthImage& depth);
/// Read a 16-bit depth PNG [mm] back into metres (tests, tools).
hal::DepthImage read_depth_png_mm(const std::string& path);

/// Streams RGB frames into an MP4 file with ffmpeg (libx264, yuv420p).
class VideoWriter {
 public:
  /// Encodes H.264 through Debian's ffmpeg into "<path>.part", renamed to `path` by close().
  /// @throws Error when the size/rate is invalid or ffmpeg cannot be started.
  VideoWriter(const std::string& path, int width, int height, double fps);
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;
  void write(const hal::RgbImage& img);
  /// Finish the file. @throws Error when ffmpeg failed.
  void close();
  int frames() const { return frames_; }

 private:
  std::FILE* pipe_ = nullptr;
  std::string path_, part_path_;
  int width_, height_;
  int frames_ = 0;
};

}  // namespace trackpick::sim
