#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "trackpick/common/error.hpp"
#include "trackpick/perception/image_io.hpp"

namespace trackpick::perception {

DepthImage read_depth_png_mm(const std::string& path) {
  const cv::Mat m = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw Error(path + ": cannot read depth image");
  if (m.type() != CV_16UC1)
    throw Error(path + ": depth image must be a single-channel 16-bit PNG in millimetres");
  DepthImage d;
  d.resize(m.cols, m.rows);
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u)
      d.at(u, v) = 1e-3f * static_cast<float>(m.at<std::uint16_t>(v, u));
  return d;
}

void write_depth_png_mm(const std::string& path, const DepthImage& depth) {
  cv::Mat m(depth.height, depth.width, CV_16UC1);
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const double mm = std::round(1000.0 * depth.at(u, v));
      m.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(std::clamp(mm, 0.0, 65535.0));
    }
  if (!cv::imwrite(path, m)) throw Error(path + ": cannot write depth image");
}

RgbImage read_rgb(const std::string& path) {
  const cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
  if (m.empty()) throw Error(path + ": cannot read image");
  cv::Mat rgb;
  cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB);
  RgbImage out;
  out.width = rgb.cols;
  out.height = rgb.rows;
  out.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  return out;
}

void write_rgb(const std::string& path, const RgbImage& img) {
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(path, bgr)) throw Error(path + ": cannot write image");
}

void write_overlay(const std::string& path, const DepthImage& depth, const RgbImage* rgb,
                   const Intrinsics& K, const std::vector<OverlayPoints>& layers,
                   const std::vector<std::pair<Eigen::Vector2d, std::string>>& labels) {
  cv::Mat img;
  if (rgb != nullptr && rgb->width == K.width && rgb->height == K.height && !rgb->rgb.empty()) {
    cv::Mat m(rgb->height, rgb->width, CV_8UC3, const_cast<std::uint8_t*>(rgb->rgb.data()));
    cv::cvtColor(m, img, cv::COLOR_RGB2BGR);
    img = img * 0.5;
  } else {
    img = cv::Mat(K.height, K.width, CV_8UC3, cv::Scalar(0, 0, 0));
    float lo = 1e9f, hi = 0;
    for (float z : depth.z_m)
      if (z > 0) {
        lo = std::min(lo, z);
        hi = std::max(hi, z);
      }
    for (int v = 0; v < depth.height && v < K.height; ++v)
      for (int u = 0; u < depth.width && u < K.width; ++u) {
        const float z = depth.at(u, v);
        if (z > 0 && hi > lo) {
          const auto g = static_cast<std::uint8_t>(40 + 160 * (hi - z) / (hi - lo));
          img.at<cv::Vec3b>(v, u) = cv::Vec3b(g, g, g);
        }
      }
  }
  for (const auto& layer : layers) {
    for (const auto& p : layer.points_camera) {
      if (p.z() <= 0) continue;
      const Eigen::Vector2d px = project(K, p.cast<double>());
      cv::circle(
          img,
          cv::Point(static_cast<int>(std::lround(px.x())), static_cast<int>(std::lround(px.y()))),
          layer.radius_px, cv::Scalar(layer.b, layer.g, layer.r), cv::FILLED);
    }
  }
  for (const auto& [px, text] : labels) {
    cv::putText(img, text, cv::Point(static_cast<int>(px.x()), static_cast<int>(px.y())),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
  }
  if (!cv::imwrite(path, img)) throw Error(path + ": cannot write overlay image");
}

}  // namespace trackpick::perception
