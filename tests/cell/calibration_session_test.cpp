// Camera calibration on the simulated cell (issue #6, thesis §5.3): the arm moves a checkerboard
// (in the gripper for the Kinect, on the belt under the wrist webcam) through planned poses on
// the control core; Zhang recovers the sim's intrinsics within 0.5 %, hand-eye the Kinect -> base
// and webcam -> flange mountings within 2 mm / 0.2 deg. Then the calibration file the cell loads:
// it round-trips into the backend's mountings, and missing, corrupt, mismatched or far-off files
// are refused naming the file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "sim_test_cell.hpp"
#include "trackpick/cell/calibration_session.hpp"
#include "trackpick/cell/camera_extrinsics.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/model/gripper_geometry.hpp"
#include "trackpick/perception/calibration.hpp"

namespace trackpick::cell {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Capture {
  std::unique_ptr<simcell::SimBackend> backend;
  CaptureReport report;
};

Capture capture(CalibCamera cam, const perception::Board& board, int views) {
  const model::CellConfig cell = with_calibration_board(test::quiet_cell(), cam, board);
  Capture c;
  c.backend = std::make_unique<simcell::SimBackend>(cell, test::options(true));
  c.backend->advance(0.6);
  CaptureOptions o;
  o.views = views;
  o.seed = 1;
  const Pose T_base_world = c.backend->T_base_world();
  o.T_nominal_board = cam == CalibCamera::kinect
                          ? cell.calibration_board->T_mount_board
                          : T_base_world * cell.calibration_board->T_mount_board;
  o.min_height_base_m =
      (T_base_world * Eigen::Vector3d(0, 0, model::rail_top_height(cell.conveyor) + 0.03)).z();
  o.q_start = load_sequence_config(test::cell_file(), cell).initial_q;
  o.move_to_start = true;
  c.report = capture_board_views(*c.backend, cam, board, o);
  return c;
}

TEST(CalibrationInSim, KinectIntrinsicsWithinHalfAPercentAndExtrinsicsWithin2mm) {
  const perception::Board board = perception::parse_board("8x5", 0.03);
  Capture c = capture(CalibCamera::kinect, board, 20);
  EXPECT_TRUE(c.report.failed_moves.empty());
  ASSERT_EQ(c.report.views.size(), 20u);
  std::vector<perception::GreyImage> images;
  for (const auto& v : c.report.views) images.push_back(v.image);
  const perception::IntrinsicsCalibration cal =
      perception::calibrate_intrinsics(images, board, false);
  const hal::Intrinsics K = c.backend->kinect().intrinsics();
  EXPECT_GE(cal.images_used.size(), 16u);
  EXPECT_LT(cal.rms_px, 0.3);
  EXPECT_NEAR(cal.K.fx, K.fx, 0.005 * K.fx);
  EXPECT_NEAR(cal.K.fy, K.fy, 0.005 * K.fy);
  EXPECT_NEAR(cal.K.cx, K.cx, 0.005 * K.cx);
  EXPECT_NEAR(cal.K.cy, K.cy, 0.005 * K.cy);
  std::printf(
      "[figure] kinect intrinsics from %zu views: fx %+.3f %% fy %+.3f %% cx %+.3f %% cy %+.3f %%, "
      "rms %.3f px\n",
      cal.images_used.size(), 100 * (cal.K.fx / K.fx - 1), 100 * (cal.K.fy / K.fy - 1),
      100 * (cal.K.cx / K.cx - 1), 100 * (cal.K.cy / K.cy - 1), cal.rms_px);

  // extrinsics with the camera's intrinsics and with the ones just calibrated
  for (const bool calibrated : {false, true}) {
    const ExtrinsicsResult r =
        solve_extrinsics(CalibCamera::kinect, c.report.views, board, calibrated ? cal.K : K,
                         calibrated ? cal.dist : std::vector<double>{});
    const PoseError e = pose_error(r.T_parent_camera, c.backend->true_T_base_kinect());
    EXPECT_LT(e.position_m, 0.002)
        << (calibrated ? "calibrated intrinsics" : "reported intrinsics");
    EXPECT_LT(e.angle_rad, 0.2 * kDeg)
        << (calibrated ? "calibrated intrinsics" : "reported intrinsics");
    std::printf(
        "[figure] kinect -> base (%s intrinsics): %.3f mm, %.4f deg from truth, rms %.3f px\n",
        calibrated ? "calibrated" : "reported", e.position_m * 1e3, e.angle_rad / kDeg, r.rms_px);
  }
}

TEST(CalibrationInSim, WebcamToFlangeWithin2mm) {
  const perception::Board board = perception::parse_board("8x5", 0.015);
  Capture c = capture(CalibCamera::webcam, board, 8);
  ASSERT_EQ(c.report.views.size(), 8u);
  const ExtrinsicsResult r = solve_extrinsics(CalibCamera::webcam, c.report.views, board,
                                              c.backend->webcam().intrinsics(), {});
  const PoseError e = pose_error(r.T_parent_camera, c.backend->true_T_flange_webcam());
  EXPECT_LT(e.position_m, 0.002);
  EXPECT_LT(e.angle_rad, 0.2 * kDeg);
  std::printf("[figure] webcam -> flange from %d views: %.3f mm, %.4f deg from truth\n",
              r.views_used, e.position_m * 1e3, e.angle_rad / kDeg);
}

// ---- the calibration file the cell loads

struct TempDir {
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("trackpick_extrinsics_" + std::to_string(::getpid()));
  TempDir() { std::filesystem::create_directories(dir); }
  ~TempDir() { std::filesystem::remove_all(dir); }
  std::string file(const std::string& name) const { return (dir / name).string(); }
};

Pose offset(const Pose& T, double mm, double deg) {
  Pose D = Pose::Identity();
  D.linear() =
      Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  D.translation() = Eigen::Vector3d(mm * 1e-3, 0, 0);
  return D * T;
}

// the default cell file with `calibration:` keys added, written beside the calibration files
std::string cell_with_calibration(const TempDir& t, const std::string& kinect_file,
                                  const std::string& webcam_file) {
  std::ifstream in(test::cell_file());
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto add_after = [&](const std::string& anchor, const std::string& line) {
    const auto at = text.find(anchor);
    EXPECT_NE(at, std::string::npos) << anchor;
    const auto eol = text.find('\n', at);
    text.insert(eol + 1, line);
  };
  if (!kinect_file.empty())
    add_after("    mount: world\n    position: [-0.10", "    calibration: " + kinect_file + "\n");
  if (!webcam_file.empty())
    add_after("    mount: flange", "    calibration: " + webcam_file + "\n");
  const std::string path = t.file("cell.yaml");
  std::ofstream(path) << text;
  return path;
}

TEST(CameraExtrinsics, CalibrationFileRoundTripsIntoTheCell) {
  TempDir t;
  // the true mountings, moved by a few millimetres and a degree: the cell must use the file's
  model::CellConfig plain = test::quiet_cell();
  Pose truth_kinect, truth_webcam;
  {
    simcell::SimBackend b(plain, test::options());
    truth_kinect = b.true_T_base_kinect();
    truth_webcam = b.true_T_flange_webcam();
    EXPECT_TRUE(b.T_base_kinect().isApprox(truth_kinect, 1e-15));  // no file: the sim's truth
    EXPECT_EQ(b.extrinsics().kinect_source, "sim truth");
  }
  perception::ExtrinsicsFile k{"kinect", "base", offset(truth_kinect, 5, 1), 0.1, 15};
  perception::ExtrinsicsFile w{"webcam", "flange", offset(truth_webcam, 2, 0.5), 0.1, 12};
  perception::save_extrinsics_yaml(t.file("kinect_cal.yaml"), k);
  perception::save_extrinsics_yaml(t.file("webcam_cal.yaml"), w);
  const perception::ExtrinsicsFile back =
      perception::load_extrinsics_yaml(t.file("kinect_cal.yaml"));
  EXPECT_TRUE(back.T_parent_camera.isApprox(k.T_parent_camera, 1e-14));
  EXPECT_EQ(back.views, 15);

  // relative paths are taken from the cell file's folder
  model::CellConfig cell = model::load_cell_config(
      cell_with_calibration(t, "kinect_cal.yaml", "webcam_cal.yaml"), plain.data_dir);
  cell.spawner.enabled = false;
  simcell::SimBackend b(cell, test::options());
  EXPECT_TRUE(b.T_base_kinect().isApprox(k.T_parent_camera, 1e-14));
  EXPECT_TRUE(b.T_flange_webcam().isApprox(w.T_parent_camera, 1e-14));
  EXPECT_TRUE(b.true_T_base_kinect().isApprox(truth_kinect, 1e-15));
  EXPECT_EQ(b.extrinsics().kinect_source, t.file("kinect_cal.yaml"));
}

void expect_refused(const model::CellConfig& cell, const CameraExtrinsics& nominal,
                    const std::string& file, const std::string& what) {
  try {
    (void)load_camera_extrinsics(cell, nominal);
    ADD_FAILURE() << "accepted " << file;
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file), std::string::npos) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
  }
}

TEST(CameraExtrinsics, BadFilesAreRefusedNamingTheFile) {
  TempDir t;
  model::CellConfig plain = test::quiet_cell();
  // a missing file is a config error at load time
  try {
    (void)model::load_cell_config(cell_with_calibration(t, "missing.yaml", ""), plain.data_dir);
    ADD_FAILURE() << "a missing calibration file was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("calibration file not found"), std::string::npos)
        << e.what();
  }
  CameraExtrinsics nominal;
  nominal.T_base_kinect.translation() = Eigen::Vector3d(-0.1, 1.07, 0.9);
  model::CellConfig cell = plain;
  auto use = [&](const std::string& f) {
    for (auto& c : cell.cameras)
      if (c.name == "kinect") c.calibration = f;
  };
  const std::string corrupt = t.file("corrupt.yaml");
  std::ofstream(corrupt) << "%YAML:1.0\n---\nT_base_camera: [ 1, 2\n  parent: {{\n";
  use(corrupt);
  expect_refused(cell, nominal, corrupt, "");
  const std::string not_rigid = t.file("not_rigid.yaml");
  perception::ExtrinsicsFile f{"kinect", "base", nominal.T_base_kinect, 0, 1};
  f.T_parent_camera.linear() *= 1.01;
  perception::save_extrinsics_yaml(not_rigid, f);
  use(not_rigid);
  expect_refused(cell, nominal, not_rigid, "not orthonormal");
  const std::string far = t.file("far.yaml");
  perception::save_extrinsics_yaml(far,
                                   {"kinect", "base", offset(nominal.T_base_kinect, 300, 0), 0, 1});
  use(far);
  expect_refused(cell, nominal, far, "not a calibration of this cell");
  const std::string turned = t.file("turned.yaml");
  perception::save_extrinsics_yaml(turned,
                                   {"kinect", "base", offset(nominal.T_base_kinect, 0, 25), 0, 1});
  use(turned);
  expect_refused(cell, nominal, turned, "not a calibration of this cell");
  const std::string webcam_file = t.file("webcam.yaml");
  perception::save_extrinsics_yaml(webcam_file, {"webcam", "flange", Pose::Identity(), 0, 1});
  use(webcam_file);
  expect_refused(cell, nominal, webcam_file, "T_flange_camera");
  const std::string other = t.file("other.yaml");
  perception::save_extrinsics_yaml(other, {"overview", "base", nominal.T_base_kinect, 0, 1});
  use(other);
  expect_refused(cell, nominal, other, "not 'kinect'");
  const std::string ok = t.file("ok.yaml");
  perception::save_extrinsics_yaml(ok,
                                   {"kinect", "base", offset(nominal.T_base_kinect, 8, 2), 0, 1});
  use(ok);
  EXPECT_TRUE(load_camera_extrinsics(cell, nominal)
                  .T_base_kinect.isApprox(offset(nominal.T_base_kinect, 8, 2), 1e-12));
}

}  // namespace
}  // namespace trackpick::cell
