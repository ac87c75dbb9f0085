#pragma once
/// @file Camera frames as JSON image messages (the recording's writer thread runs these):
/// RGB as a foxglove.CompressedImage (JPEG through OpenCV), depth as a foxglove.RawImage
/// `16UC1` (millimetres, little-endian, 0 = no depth). Bytes are base64, as JSON carries them.
#include <cstdint>
#include <string>
#include <vector>

namespace trackpick::record {

/// `head` (`{"timestamp":...,"frame_id":"..."`, no closing brace) completed with
/// `"format":"jpeg","data":"<base64>"}`. @throws Error when the image cannot be encoded.
std::string compressed_image_message(std::string head, const std::vector<std::uint8_t>& rgb,
                                     int width, int height, int jpeg_quality);
/// `head` completed with the RawImage fields of `depth_m` [m] as 16UC1 in mm (rounded; beyond
/// 65.535 m and non-finite values are 0).
std::string depth_image_message(std::string head, const std::vector<float>& depth_m, int width,
                                int height);
/// The 16UC1 millimetre image of `depth_m` (the pixels of depth_image_message).
std::vector<std::uint8_t> depth_to_16uc1_mm(const std::vector<float>& depth_m);

}  // namespace trackpick::record
