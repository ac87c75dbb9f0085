#pragma once
/// @file Image files: 16-bit depth PNG in millimetres, RGB PNG, overlays (OpenCV inside).
#include <string>
#include <vector>

#include "trackpick/perception/camera.hpp"

namespace trackpick::perception {

/// Read a 16-bit PNG depth image in millimetres (0 = invalid). @throws Error naming the file.
DepthImage read_depth_png_mm(const std::string& path);
/// Write a depth image as 16-bit PNG in millimetres.
void write_depth_png_mm(const std::string& path, const DepthImage& depth);
/// Read an RGB image (any format OpenCV reads). @throws Error naming the file.
RgbImage read_rgb(const std::string& path);
void write_rgb(const std::string& path, const RgbImage& img);

/// Coloured points to draw over an image.
struct OverlayPoints {
  std::vector<Eigen::Vector3f> points_camera;
  std::uint8_t r = 255, g = 0, b = 0;
  int radius_px = 1;
};
/// Draw the scene (depth as grey, or the RGB image when given) and the point sets projected
/// through `K`, plus text labels at given pixels. Writes a PNG.
void write_overlay(const std::string& path, const DepthImage& depth, const RgbImage* rgb,
                   const Intrinsics& K, const std::vector<OverlayPoints>& layers,
                   const std::vector<std::pair<Eigen::Vector2d, std::string>>& labels);

}  // namespace trackpick::perception
