// Rendering tests need an OpenGL context (EGL surfaceless or OSMesa). Without one, World's
// constructor throws and the tests FAIL with the reason (they never skip).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "sim_test_util.hpp"
#include "trackpick/sim/depth_model.hpp"
#include "trackpick/sim/hold.hpp"
#include "trackpick/sim/sim_devices.hpp"
#include "trackpick/sim/world.hpp"

namespace trackpick::sim {
namespace {

std::unique_ptr<World> make_world(const model::CellConfig& c) {
  try {
    return std::make_unique<World>(c, std::nullopt, true);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "no offscreen rendering: " << e.what();
    return nullptr;
  }
}

TEST(Render, KinectDepthOfTheBeltPlaneMatchesGeometry) {
  const model::CellConfig cfg = test::quiet_cell();
  auto w = make_world(cfg);
  ASSERT_TRUE(w);
  Eigen::VectorXd away(4);
  away << 0.0, -0.9, 0.3, 0.0;  // carrier out of the Kinect's view of the belt
  w->set_arm_configuration(away);
  hal::DepthImage raw, sensor;
  w->render(CameraId::kKinect, nullptr, &raw, &sensor);
  const auto K = w->intrinsics(CameraId::kKinect);
  const Pose T = w->T_world_camera(CameraId::kKinect);
  const auto& cv = cfg.conveyor;
  int n = 0;
  double max_err = 0.0, s2 = 0.0, pred2 = 0.0;
  int n_valid = 0, occluded = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const Eigen::Vector3d ray_c((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      const Eigen::Vector3d ray_w = T.rotation() * ray_c;
      const double t = (cv.top_height_m - T.translation().z()) / ray_w.z();
      if (t <= 0) continue;
      const Eigen::Vector3d p = T.translation() + t * ray_w;
      if (std::abs(p.x() - cv.center_xy.x()) > cv.length_m / 2 - 0.02 ||
          std::abs(p.y() - cv.center_xy.y()) > cv.width_m / 2 - 0.02)
        continue;
      ++n;
      // t is the depth along the optical axis (ray z = 1); nearer pixels see something in front of
      // the belt (rails, light-sensor heads) and are counted, not compared
      if (raw.at(u, v) < t - 0.005) {
        ++occluded;
        continue;
      }
      max_err = std::max(max_err, std::abs(raw.at(u, v) - t));
      if (sensor.at(u, v) > 0) {
        ++n_valid;
        s2 += std::pow(sensor.at(u, v) - raw.at(u, v), 2);
        const auto& kc = cfg.camera("kinect");
        const double q = t * t / (K.fx * kc.baseline_m) * kc.disparity_step_px;
        pred2 += std::pow(kinect_sigma_m(kc, t), 2) + q * q / 12.0;
      }
    }
  ASSERT_GT(n, 20000);
  EXPECT_LT(occluded, 0.03 * n);
  EXPECT_LT(max_err, 0.002);  // before noise, within 2 mm everywhere the belt is seen
  EXPECT_GT(n_valid, 0.95 * n);
  // the sensor model's spread matches its prediction (noise + quantization)
  EXPECT_NEAR(std::sqrt(s2 / n_valid), std::sqrt(pred2 / n_valid),
              0.25 * std::sqrt(pred2 / n_valid));
}

TEST(Render, AnUntexturedFloorKeepsTheDepthTheRestOfTheImageAndTheCheckerMeanBrightness) {
  model::CellConfig cfg = test::quiet_cell();
  Pose T = Pose::Identity();
  hal::Intrinsics K;
  auto kinect = [&](bool floor_texture, hal::RgbImage& rgb, hal::DepthImage& raw) {
    for (auto& c : cfg.cameras)
      if (c.name == "kinect") c.floor_texture = floor_texture;
    auto w = make_world(cfg);
    if (!w) return;
    w->render(CameraId::kKinect, &rgb, &raw, nullptr);
    T = w->T_world_camera(CameraId::kKinect);
    K = w->intrinsics(CameraId::kKinect);
  };
  hal::RgbImage tex, plain;
  hal::DepthImage z_tex, z_plain;
  kinect(true, tex, z_tex);
  kinect(false, plain, z_plain);
  ASSERT_EQ(tex.data.size(), plain.data.size());
  ASSERT_EQ(tex.data.size(), static_cast<std::size_t>(K.width) * K.height * 3);
  EXPECT_EQ(z_tex.data, z_plain.data);  // the same geometry
  int floor_px = 0, other_differ = 0;
  double sum_tex = 0, sum_plain = 0, sum2_tex = 0, sum2_plain = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * K.width + u;
      const double z = z_tex.data[i];
      const Eigen::Vector3d p = z > 0
                                    ? Eigen::Vector3d(T * Eigen::Vector3d((u - K.cx) / K.fx * z,
                                                                          (v - K.cy) / K.fy * z, z))
                                    : Eigen::Vector3d::Zero();
      const bool on_floor = z > 0 && std::abs(p.z()) < 0.003;
      for (int k = 0; k < 3; ++k) {
        const double a = tex.data[3 * i + k], b = plain.data[3 * i + k];
        if (!on_floor) {
          other_differ += a != b;
          continue;
        }
        sum_tex += a, sum_plain += b, sum2_tex += a * a, sum2_plain += b * b;
      }
      floor_px += on_floor;
    }
  ASSERT_GT(floor_px, 20000);  // the floor fills a good part of the Kinect's image
  EXPECT_EQ(other_differ, 0);  // belt, rails, parts, arm: untouched
  const double n = 3.0 * floor_px;
  const double mean_tex = sum_tex / n, mean_plain = sum_plain / n;
  const double sd_tex = std::sqrt(sum2_tex / n - mean_tex * mean_tex),
               sd_plain = std::sqrt(sum2_plain / n - mean_plain * mean_plain);
  EXPECT_NEAR(mean_plain, mean_tex, 0.04 * mean_tex);  // the checker's brightness on average
  EXPECT_GT(sd_tex, 8.0);                              // the checker...
  EXPECT_LT(sd_plain, 0.5 * sd_tex);                   // ...is gone (specular shading, the tint)
  std::printf("floor %d px: textured mean %.1f sd %.1f, untextured mean %.1f sd %.1f\n", floor_px,
              mean_tex, sd_tex, mean_plain, sd_plain);
}

TEST(Render, AKnownPointProjectsWhereTheIntrinsicsSay) {
  const model::CellConfig cfg = test::quiet_cell();
  auto w = make_world(cfg);
  ASSERT_TRUE(w);
  for (const auto& q :
       {Eigen::Vector4d(-0.1, 0.1, -0.2, 0.0), Eigen::Vector4d(0.15, 0.05, -0.15, 0.3)}) {
    w->set_arm_configuration(q);
    hal::RgbImage rgb;
    w->render(CameraId::kKinect, &rgb, nullptr, nullptr);
    const auto K = w->intrinsics(CameraId::kKinect);
    const Eigen::Vector3d p = w->T_world_camera(CameraId::kKinect).inverse() * w->marker_position();
    const double u_pred = K.fx * p.x() / p.z() + K.cx, v_pred = K.fy * p.y() / p.z() + K.cy;
    double su = 0, sv = 0;
    int n = 0;
    for (int v = 0; v < rgb.height; ++v)
      for (int u = 0; u < rgb.width; ++u) {
        const auto* px = &rgb.data[(static_cast<std::size_t>(v) * rgb.width + u) * 3];
        if (px[1] > 60 && px[1] > 2 * px[0] && px[1] > 2 * px[2]) {  // the green calibration ball
          su += u;
          sv += v;
          ++n;
        }
      }
    ASSERT_GT(n, 100);
    EXPECT_NEAR(su / n, u_pred, 1.0);
    EXPECT_NEAR(sv / n, v_pred, 1.0);
  }
}

TEST(Render, SameSeedGivesBitIdenticalFramesAndStates) {
  model::CellConfig cfg = model::load_cell_config(model::default_data_dir() + "/cell.yaml");
  cfg.spawner.interval_min_s = cfg.spawner.interval_max_s = 0.6;
  cfg.conveyor.initial_speed_mps = 0.3;
  struct Out {
    std::uint64_t hash;
    hal::RgbdFrame kinect;
    hal::RgbFrame webcam;
  };
  auto run_once = [&](std::uint64_t seed) {
    cfg.seed = seed;
    Out o{};
    auto w = make_world(cfg);
    if (!w) return o;
    HoldController hold(*w);
    SimRgbdCamera kinect(*w);
    SimRgbCamera webcam(*w);
    EXPECT_EQ(kinect.configure(), hal::Result::kOk);
    EXPECT_EQ(kinect.activate(), hal::Result::kOk);
    EXPECT_EQ(webcam.configure(), hal::Result::kOk);
    EXPECT_EQ(webcam.activate(), hal::Result::kOk);
    int frames = 0;
    for (int i = 0; i < 1600; ++i) {
      hold.apply();
      w->step();
      if (kinect.grab(o.kinect) == hal::FrameResult::kNewFrame) ++frames;
      (void)webcam.grab(o.webcam);
    }
    EXPECT_NEAR(frames, 48, 1);  // 30 Hz
    EXPECT_EQ(o.kinect.frame_id, "kinect");
    EXPECT_EQ(o.kinect.depth.width, 640);
    o.hash = w->state_hash();
    return o;
  };
  const Out a = run_once(21), b = run_once(21), c = run_once(22);
  EXPECT_EQ(a.hash, b.hash);
  EXPECT_EQ(a.kinect.sequence, b.kinect.sequence);
  EXPECT_EQ(a.kinect.rgb.data, b.kinect.rgb.data);
  EXPECT_EQ(a.kinect.depth.data, b.kinect.depth.data);
  EXPECT_EQ(a.webcam.rgb.data, b.webcam.rgb.data);
  EXPECT_NE(a.hash, c.hash);
  EXPECT_NE(a.kinect.depth.data, c.kinect.depth.data);
}

TEST(Render, CameraFaultInjectionDropsAndDelaysFrames) {
  const model::CellConfig cfg = test::quiet_cell();
  auto w = make_world(cfg);
  ASSERT_TRUE(w);
  SimRgbdCamera kinect(*w);
  kinect.set_fault_plan({0.5, 20'000'000LL, -1, 3});
  ASSERT_EQ(kinect.configure(), hal::Result::kOk);
  EXPECT_EQ(kinect.intrinsics().width, 640);
  ASSERT_EQ(kinect.activate(), hal::Result::kOk);
  hal::RgbdFrame f;
  int got = 0;
  for (int i = 0; i < 2000; ++i) {
    w->step();
    if (kinect.grab(f) == hal::FrameResult::kNewFrame) {
      ++got;
      EXPECT_GE(w->time_ns() - f.stamp_ns, 20'000'000LL);  // delivered after the latency
      EXPECT_LT(w->time_ns() - f.stamp_ns, 34'000'000LL);
    }
  }
  EXPECT_GT(kinect.dropped(), 15u);
  EXPECT_EQ(got + static_cast<int>(kinect.dropped()), 60);
}

}  // namespace
}  // namespace trackpick::sim
