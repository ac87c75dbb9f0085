#include "trackpick/record/image_encode.hpp"

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "trackpick/common/error.hpp"
#include "trackpick/record/schemas.hpp"

namespace trackpick::record {

std::string compressed_image_message(std::string head, const std::vector<std::uint8_t>& rgb,
                                     int width, int height, int jpeg_quality) {
  if (width <= 0 || height <= 0 ||
      rgb.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3)
    throw Error("recording: an RGB frame of " + std::to_string(rgb.size()) + " bytes is not " +
                std::to_string(width) + "x" + std::to_string(height) + " RGB");
  const cv::Mat view(height, width, CV_8UC3, const_cast<std::uint8_t*>(rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(view, bgr, cv::COLOR_RGB2BGR);  // OpenCV writes BGR
  std::vector<std::uint8_t> jpeg;
  if (!cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality}))
    throw Error("recording: JPEG encoding of a camera frame failed");
  head.append(",\"format\":\"jpeg\",\"data\":\"");
  head.append(base64(jpeg));
  head.append("\"}");
  return head;
}

std::vector<std::uint8_t> depth_to_16uc1_mm(const std::vector<float>& depth_m) {
  std::vector<std::uint8_t> px(depth_m.size() * 2);
  for (std::size_t i = 0; i < depth_m.size(); ++i) {
    const float d = depth_m[i];
    const float mm = std::isfinite(d) && d > 0 ? std::round(d * 1000.f) : 0.f;
    const auto v = static_cast<std::uint16_t>(mm > 65535.f ? 0.f : mm);
    px[2 * i] = static_cast<std::uint8_t>(v & 0xFF);  // little-endian
    px[2 * i + 1] = static_cast<std::uint8_t>(v >> 8);
  }
  return px;
}

std::string depth_image_message(std::string head, const std::vector<float>& depth_m, int width,
                                int height) {
  if (width <= 0 || height <= 0 ||
      depth_m.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
    throw Error("recording: a depth frame of " + std::to_string(depth_m.size()) +
                " pixels is not " + std::to_string(width) + "x" + std::to_string(height));
  head.append(",\"width\":" + std::to_string(width) + ",\"height\":" + std::to_string(height) +
              ",\"encoding\":\"16UC1\",\"step\":" + std::to_string(2 * width) + ",\"data\":\"");
  head.append(base64(depth_to_16uc1_mm(depth_m)));
  head.append("\"}");
  return head;
}

}  // namespace trackpick::record
