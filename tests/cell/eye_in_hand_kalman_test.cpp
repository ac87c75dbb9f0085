// The eye-in-hand cell's belt filter (issue #8 faults, seed 1): the recognized position off by
// the Kinect's extrinsic error, three webcam updates, then seconds of encoder-only prediction
// through the descent and the close. The correction must land in the position (no drift across
// the belt) and the first update must pass the gate.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include "trackpick/cell/eye_in_hand_cell.hpp"
#include "trackpick/tracking/belt_kalman.hpp"

namespace trackpick::cell {
namespace {

struct Track {
  Eigen::Vector3d end_error = Eigen::Vector3d::Zero();  // estimate − truth at the close
  int fused = 0;
};

// belt along +x at v; truth starts at the origin; the filter at `p0_error` from it
Track track(const tracking::KalmanParams& kp, double sigma_p0, const Eigen::Vector3d& p0_error) {
  const Eigen::Vector3d dir = Eigen::Vector3d::UnitX();
  const double v = 0.05;
  tracking::BeltKalman kf(kp, dir);
  kf.init(0.0, p0_error, Eigen::Vector3d::Zero(), sigma_p0);
  Track out;
  for (int k = 1; k <= 450; ++k) {  // 4.5 s of 10 ms encoder samples
    const double t = 0.01 * k;
    (void)kf.update_encoder(t, v);
    for (double tf : {1.30, 1.34, 1.37})  // three webcam frames of the true position
      if (std::abs(t - tf) < 0.005 &&
          kf.update_position(tf, dir * v * tf, 0.002) == tracking::KalmanStatus::kFused)
        ++out.fused;
  }
  out.end_error = kf.predicted(4.5).p - dir * v * 4.5;
  return out;
}

TEST(EyeInHandKalman, AWebcamCorrectionOfTheRecognizedPositionDoesNotDriftAcrossTheBelt) {
  const EyeInHandConfig eih;
  const tracking::KalmanParams kp = eye_in_hand_kalman(tracking::KalmanParams{}, eih);
  EXPECT_LE(kp.sigma_v0_lateral_mps, eih.sigma_v_lateral_mps);
  EXPECT_LE(kp.q_lateral, eih.sigma_v_lateral_mps * eih.sigma_v_lateral_mps);
  // seed 1 part 8 under the faults: the first webcam innovation (-17, +13) mm
  const Track t = track(kp, eih.sigma_recognized_m, Eigen::Vector3d(0.017, -0.013, 0.0));
  EXPECT_EQ(t.fused, 3);  // none gated
  // 3 s after the last update: within 1 mm across the belt and 2 mm along it
  EXPECT_LT(std::abs(t.end_error.y()), 0.001) << t.end_error.transpose();
  EXPECT_LT(std::abs(t.end_error.x()), 0.002) << t.end_error.transpose();
  EXPECT_LT(std::abs(t.end_error.z()), 0.001) << t.end_error.transpose();
}

TEST(EyeInHandKalman, TheSharedFilterSettingsDriftTheCorrectionAcrossTheBelt) {
  // what the cell ran before (the tracking cell's filter, started at 3 mm): the lateral part of
  // the correction went into a velocity across the belt (seed 1: 10-20 mm at the close)
  const Track t = track(tracking::KalmanParams{}, 0.003, Eigen::Vector3d(0.0, -0.010, 0.0));
  EXPECT_GT(std::abs(t.end_error.y()), 0.005) << t.end_error.transpose();
}

}  // namespace
}  // namespace trackpick::cell
