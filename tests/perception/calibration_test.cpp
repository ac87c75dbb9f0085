#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <numbers>
#include <random>

#include "support/scratch.hpp"
#include "support/seed.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/perception/calibration.hpp"

using namespace trackpick;
using namespace trackpick::perception;

namespace {
double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

Pose random_board_pose(std::mt19937& rng, const Board& b) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d centre(0.06 * u(rng), 0.04 * u(rng), 0.45 + 0.1 * u(rng));
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.45 * u(rng), Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(0.45 * u(rng), Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.3 * u(rng), Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  Pose T = Pose::Identity();
  T.linear() = R;
  // board centre at `centre`
  T.translation() =
      centre - R * Eigen::Vector3d((b.cols - 1) * b.square_m / 2, (b.rows - 1) * b.square_m / 2, 0);
  return T;
}
}  // namespace

TEST(Calibration, RecoversSyntheticIntrinsicsWithinHalfAPercent) {
  Intrinsics K{612.0, 606.0, 331.0, 236.0, 640, 480};
  const std::vector<double> dist{-0.21, 0.08, 0.0008, -0.0005, 0.0};
  const Board board{9, 6, 0.025};
  std::mt19937 rng(static_cast<unsigned>(test::test_seed(11)));
  std::vector<GreyImage> images;
  for (int i = 0; i < 12; ++i) {
    GreyImage g = render_board_image(K, dist, board, random_board_pose(rng, board), 2.0,
                                     static_cast<unsigned>(i));
    g.name = "synthetic" + std::to_string(i);
    images.push_back(std::move(g));
  }
  GreyImage blank = images[0];
  std::fill(blank.pixels.begin(), blank.pixels.end(), 128);
  blank.name = "blank";
  images.push_back(blank);
  const IntrinsicsCalibration cal = calibrate_intrinsics(images, board, false);
  ASSERT_EQ(cal.images_rejected.size(), 1u);
  EXPECT_EQ(cal.images_rejected[0], "blank");
  EXPECT_LT(rel(cal.K.fx, K.fx), 0.005) << cal.K.fx;
  EXPECT_LT(rel(cal.K.fy, K.fy), 0.005) << cal.K.fy;
  EXPECT_LT(rel(cal.K.cx, K.cx), 0.005) << cal.K.cx;
  EXPECT_LT(rel(cal.K.cy, K.cy), 0.005) << cal.K.cy;
  EXPECT_NEAR(cal.dist[0], dist[0], 0.02);
  EXPECT_LT(cal.rms_px, 0.3);
}

TEST(Calibration, OpenCvSamplePhotographsMatchTheirReference) {
  // Real photographs of a 9×6 board shipped in Debian's opencv-doc (scripts/packages.txt) with
  // the reference calibration OpenCV computed for them (left_intrinsics.yml: 13 images, fixed
  // aspect ratio, 25 mm squares).
  const std::string dir = "/usr/share/doc/opencv-doc/examples/data";
  ASSERT_TRUE(std::filesystem::exists(dir + "/left_intrinsics.yml"))
      << "install opencv-doc (scripts/packages.txt)";
  const IntrinsicsCalibration ref = load_intrinsics_yaml(dir + "/left_intrinsics.yml");
  ASSERT_GT(ref.K.fx, 0);
  std::vector<GreyImage> images;
  for (const auto& g : read_images(dir)) {
    if (g.name.rfind("left", 0) == 0 && g.name.size() == 10 && g.name.ends_with(".jpg"))
      images.push_back(g);  // leftNN.jpg
  }
  ASSERT_GE(images.size(), 13u);
  const IntrinsicsCalibration cal = calibrate_intrinsics(images, Board{9, 6, 0.025}, true);
  EXPECT_GE(cal.images_used.size(), 12u);
  EXPECT_LT(rel(cal.K.fx, ref.K.fx), 0.01) << cal.K.fx << " vs " << ref.K.fx;
  EXPECT_LT(rel(cal.K.fy, ref.K.fy), 0.01) << cal.K.fy << " vs " << ref.K.fy;
  EXPECT_LT(rel(cal.K.cx, ref.K.cx), 0.01) << cal.K.cx << " vs " << ref.K.cx;
  EXPECT_LT(rel(cal.K.cy, ref.K.cy), 0.01) << cal.K.cy << " vs " << ref.K.cy;
}

namespace {
// board corner observations through a camera, with pixel noise, solved back to T_camera_board
Pose observe(const Pose& T_camera_board, const Board& b, const Intrinsics& K, std::mt19937& rng,
             double px_sigma) {
  std::normal_distribution<double> g(0.0, px_sigma);
  std::vector<Eigen::Vector3d> P;
  std::vector<Eigen::Vector2d> p;
  for (int r = 0; r < b.rows; ++r) {
    for (int c = 0; c < b.cols; ++c) {
      const Eigen::Vector3d q(c * b.square_m, r * b.square_m, 0);
      const Eigen::Vector3d qc = T_camera_board * q;
      P.push_back(q);
      p.emplace_back(K.fx * qc.x() / qc.z() + K.cx + g(rng),
                     K.fy * qc.y() / qc.z() + K.cy + g(rng));
    }
  }
  // solve_extrinsics_pnp returns the camera in the points' frame: T_board_camera
  return solve_extrinsics_pnp(P, p, K, {}).inverse();
}

void expect_pose_near(const Pose& a, const Pose& b, double mm, double deg) {
  EXPECT_LT((a.translation() - b.translation()).norm() * 1000, mm);
  EXPECT_LT(Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180 / std::numbers::pi,
            deg);
}
}  // namespace

TEST(Calibration, EyeToHandExtrinsicsWithin2mmAnd0_2deg) {
  std::mt19937 rng(static_cast<unsigned>(test::test_seed(5)));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Intrinsics K = kKinectV1Intrinsics;
  const Board board{7, 5, 0.03};
  // truth: Kinect 1 m above the belt, board 5 cm in front of the flange
  const Pose T_base_camera = Pose(Eigen::Translation3d(0.55, 0.05, 1.0)) *
                             Pose(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()));
  const Pose T_flange_board = Pose(Eigen::Translation3d(-0.09, -0.06, 0.05));
  std::vector<Pose> robot, seen;
  for (int i = 0; i < 15; ++i) {
    Pose T_base_flange =
        Pose(Eigen::Translation3d(0.55 + 0.15 * u(rng), 0.05 + 0.15 * u(rng), 0.45 + 0.1 * u(rng)));
    T_base_flange.linear() =
        (Eigen::AngleAxisd(0.4 * u(rng), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(0.4 * u(rng), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(std::numbers::pi * u(rng), Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    robot.push_back(T_base_flange);
    seen.push_back(
        observe(T_base_camera.inverse() * T_base_flange * T_flange_board, board, K, rng, 0.2));
  }
  expect_pose_near(solve_eye_to_hand(robot, seen), T_base_camera, 2.0, 0.2);
  Pose Tbc, Tfb;
  solve_robot_world_hand_eye(robot, seen, Tbc, Tfb);
  expect_pose_near(Tbc, T_base_camera, 2.0, 0.2);
  expect_pose_near(Tfb, T_flange_board, 2.0, 0.2);
  EXPECT_THROW((void)solve_eye_to_hand({robot[0], robot[1]}, {seen[0], seen[1]}), Error);
}

TEST(Calibration, EyeInHandWithin2mmAnd0_2deg) {
  std::mt19937 rng(static_cast<unsigned>(test::test_seed(6)));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Intrinsics K = kKinectV1Intrinsics;
  const Board board{7, 5, 0.03};
  const Pose T_flange_camera = Pose(Eigen::Translation3d(0.0, 0.07, 0.04)) *
                               Pose(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()));
  const Pose T_base_board = Pose(Eigen::Translation3d(0.5, -0.1, 0.0));
  std::vector<Pose> robot, seen;
  for (int i = 0; i < 20; ++i) {
    // varied orientations (the rotation of AX = XB is only as good as the spread of the motions)
    Pose T_base_flange =
        Pose(Eigen::Translation3d(0.6 + 0.1 * u(rng), -0.02 + 0.1 * u(rng), 0.4 + 0.08 * u(rng)));
    T_base_flange.linear() =
        (Eigen::AngleAxisd(std::numbers::pi + 0.45 * u(rng), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(0.45 * u(rng), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(1.5 * u(rng), Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    // keep the board in view: aim the camera axis roughly at it by construction of the motion
    // ranges
    robot.push_back(T_base_flange);
    seen.push_back(
        observe((T_base_flange * T_flange_camera).inverse() * T_base_board, board, K, rng, 0.2));
  }
  expect_pose_near(solve_eye_in_hand(robot, seen), T_flange_camera, 2.0, 0.2);
}

TEST(Calibration, FileStorageRoundTripAndBadInput) {
  IntrinsicsCalibration cal;
  cal.K = Intrinsics{600, 601, 320, 240, 640, 480};
  cal.dist = {0.1, -0.2, 0.001, 0.002, 0.05};
  cal.rms_px = 0.21;
  const std::string path = trackpick::test::scratch_path("intr.yaml").string();
  save_intrinsics_yaml(path, cal);
  const IntrinsicsCalibration back = load_intrinsics_yaml(path);
  EXPECT_EQ(back.K.fx, 600);
  EXPECT_EQ(back.K.cy, 240);
  EXPECT_EQ(back.dist, cal.dist);
  const Pose T = make_pose({0.1, 0.2, 0.3}, {0.4, -0.2, 0.1});
  save_pose_yaml(path, "T_base_camera", T);
  EXPECT_TRUE(load_pose_yaml(path, "T_base_camera").isApprox(T, 1e-12));
  EXPECT_THROW((void)load_pose_yaml(path, "T_other"), Error);
  EXPECT_THROW((void)parse_board("9by6", 0.025), Error);
  EXPECT_THROW((void)parse_board("9x6", -1), Error);
  EXPECT_EQ(parse_board("9x6", 0.025).rows, 6);
}

TEST(Calibration, BoardCornersAreOrderedFromTheBlackCornerSquareWhicheverWayTheBoardTurns) {
  // 8x5 inner corners (cols + rows odd): the board turned by 180 deg about its normal must give
  // corner 0 at the same physical corner, not OpenCV's order
  const Intrinsics K{600.0, 600.0, 319.5, 239.5, 640, 480};
  const Board board{8, 5, 0.025};
  for (const double turn : {0.0, std::numbers::pi, 0.4, std::numbers::pi + 0.4}) {
    Pose T = Pose::Identity();
    const Eigen::Vector3d centre((board.cols - 1) * board.square_m / 2,
                                 (board.rows - 1) * board.square_m / 2, 0);
    T.linear() = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0, 0, 0.5) - T.linear() * centre;
    const GreyImage img = render_board_image(K, {}, board, T, 1.0, 3);
    std::vector<Eigen::Vector2d> c;
    ASSERT_TRUE(find_board_corners(img, board, c)) << turn;
    const auto P = board_corner_points(board);
    for (const std::size_t i : {std::size_t{0}, std::size_t{1}, P.size() - 1})
      EXPECT_LT((c[i] - project_point(K, {}, T * P[i])).norm(), 0.3)
          << "turn " << turn << " corner " << i;
  }
}

TEST(Calibration, HandEyeRefinementRecoversBothPosesFromAPerturbedStart) {
  const Intrinsics K{600.0, 600.0, 319.5, 239.5, 640, 480};
  const Board board{8, 5, 0.03};
  std::mt19937 rng(static_cast<unsigned>(test::test_seed(5)));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.1);  // px
  Pose T_base_camera = Pose::Identity();
  T_base_camera.linear() =
      Eigen::AngleAxisd(2.5, Eigen::Vector3d(0.1, 1, 0.4).normalized()).toRotationMatrix();
  T_base_camera.translation() = Eigen::Vector3d(-0.1, 1.0, 0.9);
  Pose T_flange_board = Pose::Identity();
  T_flange_board.translation() = Eigen::Vector3d(0.02, -0.06, 0.25);
  std::vector<Pose> flange;
  std::vector<std::vector<Eigen::Vector2d>> corners;
  const auto P = board_corner_points(board);
  const Eigen::Vector3d centre((board.cols - 1) * board.square_m / 2,
                               (board.rows - 1) * board.square_m / 2, 0);
  for (int i = 0; i < 8; ++i) {
    // the board 0.8 m in front of the camera, tilted; the flange follows from the mount
    Pose T_camera_board = Pose::Identity();
    T_camera_board.linear() = (Eigen::AngleAxisd(0.6 * u(rng), Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(0.6 * u(rng), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(0.4 * u(rng), Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    T_camera_board.translation() =
        Eigen::Vector3d(0.1 * u(rng), 0.08 * u(rng), 0.8) - T_camera_board.linear() * centre;
    flange.push_back(T_base_camera * T_camera_board * T_flange_board.inverse());
    std::vector<Eigen::Vector2d> c;
    for (const auto& p : P)
      c.push_back(project_point(K, {}, T_camera_board * p) +
                  Eigen::Vector2d(noise(rng), noise(rng)));
    corners.push_back(c);
  }
  Pose A = Eigen::Translation3d(0.005, -0.004, 0.003) *
           Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()) * T_base_camera;
  Pose B = Eigen::Translation3d(-0.004, 0.003, 0.0) *
           Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitX()) * T_flange_board;
  const double rms = refine_hand_eye(flange, corners, board, K, {}, A, B);
  // the same optimum as a start at the truth (the noise sets how far that is from the truth)
  Pose A_truth = T_base_camera, B_truth = T_flange_board;
  const double rms_truth = refine_hand_eye(flange, corners, board, K, {}, A_truth, B_truth);
  EXPECT_NEAR(rms, rms_truth, 1e-6);
  EXPECT_LT(rms, 0.15);
  EXPECT_LT((A.translation() - A_truth.translation()).norm(), 1e-6);
  EXPECT_LT(Eigen::AngleAxisd(A.linear() * A_truth.linear().transpose()).angle(), 1e-6);
  EXPECT_LT((B.translation() - B_truth.translation()).norm(), 1e-6);
  // and within the acceptance of issue #6 of the truth
  EXPECT_LT((A.translation() - T_base_camera.translation()).norm(), 0.002);
  EXPECT_LT(Eigen::AngleAxisd(A.linear() * T_base_camera.linear().transpose()).angle(),
            0.2 * std::numbers::pi / 180);
  flange.pop_back();
  EXPECT_THROW((void)refine_hand_eye(flange, corners, board, K, {}, A, B), Error);
}

namespace {
// the three calibration readers' error texts on `text`, "(accepted)" for a reader that returns;
// a reader that does not return within 20 s fails the test and ends the process
std::vector<std::string> calibration_errors_within_deadline(const std::string& name,
                                                            const std::string& text) {
  const std::string path = trackpick::test::scratch_path(name).string();
  std::ofstream(path, std::ios::binary) << text;
  std::vector<std::string> out;
  for (int reader = 0; reader < 3; ++reader) {
    auto result = std::async(std::launch::async, [&path, reader] {
      try {
        if (reader == 0) (void)load_intrinsics_yaml(path);
        if (reader == 1) (void)load_extrinsics_yaml(path);
        if (reader == 2) (void)load_pose_yaml(path, "T_flange_camera");
      } catch (const Error& e) {
        return std::string(e.what());
      }
      return std::string("(accepted)");
    });
    if (result.wait_for(std::chrono::seconds(20)) != std::future_status::ready) {
      ADD_FAILURE() << "calibration reader " << reader << " did not return within 20 s on " << path;
      std::fflush(nullptr);
      std::_Exit(1);
    }
    out.push_back(result.get());
  }
  std::filesystem::remove(path);
  return out;
}
}  // namespace

// tests/fuzz/regression/calibration/opencv_yaml_parser_hang.yaml (minimized): after a document
// OpenCV 4.6's FileStorage YAML parser loops for ever on a '-' that starts no "---"; the file is
// now checked against the shape our writer produces before OpenCV parses it
TEST(Calibration, AFileOpenCvWouldHangOnIsRefusedByName) {
  for (const std::string& e : calibration_errors_within_deadline("trackpick_calib_hang.yaml",
                                                                 "%YAML:1.0\n----m\npa--\n")) {
    EXPECT_NE(e.find("not an OpenCV FileStorage YAML calibration file"), std::string::npos) << e;
    EXPECT_NE(e.find("trackpick_calib_hang.yaml"), std::string::npos) << e;
  }
}

TEST(Calibration, OnlyTheYamlShapeOurWriterProducesReachesOpenCv) {
  auto first_error = [](const std::string& text) {
    return calibration_errors_within_deadline("trackpick_calib_shape.yaml", text)[0];
  };
  const std::string ok =
      "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 525., 0., 319.5, 0., 525., 239.5,\n       0., 0., 1. ]\nimage_width: 640\n";
  EXPECT_EQ(first_error(ok), "(accepted)");
  EXPECT_NE(first_error("<?xml version=\"1.0\"?>\n<opencv_storage/>\n").find("first line"),
            std::string::npos);
  EXPECT_NE(first_error("%YAML:1.0\n---\nk: v\n---\nk: w\n").find("line 4"), std::string::npos);
  EXPECT_NE(first_error("%YAML:1.0\n  indented: 1\n").find("indented line before"),
            std::string::npos);
  EXPECT_NE(first_error("%YAML:1.0\nk: \x01\n").find("control character"), std::string::npos);
  // tests/fuzz/regression/calibration/empty_key_in_a_matrix.yaml: an empty key inside a matrix
  // made OpenCV throw std::length_error, which escaped the reader
  EXPECT_NE(first_error("%YAML:1.0\n---\nK: !!opencv-matrix\n   rows: 3\n   : ta[+a !., 2. ]\n")
                .find("expected a 'name: value' line"),
            std::string::npos);
  EXPECT_NE(first_error("%YAML:1.0\nK: [ 1.,\n 2.\n").find("unclosed bracket"), std::string::npos);
  EXPECT_NE(first_error("%YAML:1.0\nk: a: b\n").find("malformed YAML"), std::string::npos);
}
