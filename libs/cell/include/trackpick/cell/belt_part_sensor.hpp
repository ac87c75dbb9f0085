#pragma once
/// @file The part sensor of an eye-to-hand interception (the Kinect tracking pipeline).
#include <vector>

#include "trackpick/tracking/detection.hpp"

namespace trackpick::cell {

/// The Kinect side of an eye-to-hand interception: segmentation and localization of new frames
/// (the tracking cell's pipeline; a test scripts it).
class BeltPartSensor {
 public:
  virtual ~BeltPartSensor() = default;
  /// Switch the camera on (false when it cannot be) or off.
  virtual bool activate_sensor() = 0;
  virtual void deactivate_sensor() = 0;
  /// The next new frame captured at `t_min` or later: its capture time [s] and the parts
  /// located in it (base frame). False when there is none.
  virtual bool next_frame(double t_min, double& t_frame,
                          std::vector<tracking::Detection>& detections) = 0;
};

}  // namespace trackpick::cell
