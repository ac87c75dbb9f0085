#pragma once
/// @file The recognition overlay of thesis Fig. 7.4: the Kinect frame with the segmented scene
/// points (blue) and the surface of each recognized model at its pose (red), labelled by type.
#include <string>

#include "trackpick/perception/camera.hpp"
#include "trackpick/perception/model_db.hpp"
#include "trackpick/perception/recognizer.hpp"

namespace trackpick::perception {

/// Write the overlay PNG of `result` (recognized with keep_clusters for the blue layer) on
/// `frame`. @throws Error naming the path when it cannot be written.
void write_recognition_overlay(const std::string& path, const RgbdFrame& frame,
                               const RecognitionResult& result, const ModelDb& db);

}  // namespace trackpick::perception
