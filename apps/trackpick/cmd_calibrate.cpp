// `trackpick calibrate intrinsics | extrinsics | hand-eye`: camera calibration from images or on
// the simulated cell (the arm moves a checkerboard through planned poses on the control core).
#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "command.hpp"
#include "trackpick/cell/calibration_session.hpp"
#include "trackpick/cell/pick_place.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/model/gripper_geometry.hpp"
#include "trackpick/perception/calibration.hpp"
#include "trackpick/simcell/sim_backend.hpp"

namespace tp = trackpick::perception;
namespace tc = trackpick::cell;

namespace {

double deg(double rad) { return rad * 180.0 / std::numbers::pi; }

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  if (!f) throw trackpick::Error(path + ": cannot write");
  f << text << "\n";
}

struct SimArgs {
  bool sim = false;
  std::string camera = "kinect", config, save_images;
  int views = 0;  // 0: the default of the command
  std::uint64_t seed = 1;
};

struct CalibArgs {
  std::string images, board, out, json;
  double square = 0;
  bool fix_aspect = false, fix_k3 = false;
  SimArgs sim;
};

struct ExtrinsicsArgs {
  std::string board, out, json, intrinsics;
  double square = 0;
  SimArgs sim;
  std::string images, poses, mode = "eye-to-hand";  // hand-eye from files
};

// default boards: the Kinect sees a 30 mm board at 0.6-0.95 m, the webcam a 15 mm one at 0.15-0.3 m
tp::Board board_of(const std::string& text, double square, tc::CalibCamera cam) {
  return tp::parse_board(text.empty() ? "8x5" : text,
                         square > 0 ? square : (cam == tc::CalibCamera::kinect ? 0.03 : 0.015));
}

void add_sim_options(CLI::App* c, SimArgs& s, bool camera_option) {
  if (camera_option)
    c->add_option("--camera", s.camera, "kinect | webcam (--sim)")
        ->check(CLI::IsMember({"kinect", "webcam"}));
  c->add_option("--views", s.views, "robot poses (board views) to capture (--sim)")
      ->capture_default_str();
  c->add_option("--seed", s.seed, "seed of the pose sampling (--sim)")->capture_default_str();
  c->add_option("--config", s.config, "cell file (--sim; default data/cell.yaml)");
  c->add_option("--save-images", s.save_images,
                "write the captured views as PNG to this folder (--sim)");
}

struct SimSession {
  std::unique_ptr<trackpick::simcell::SimBackend> backend;
  tc::CaptureReport capture;
};

SimSession capture_in_sim(const SimArgs& s, tc::CalibCamera cam, const tp::Board& board,
                          int default_views) {
  const std::string path =
      s.config.empty()
          ? (std::filesystem::path(trackpick::model::default_data_dir()) / "cell.yaml").string()
          : s.config;
  trackpick::model::CellConfig cell =
      tc::with_calibration_board(trackpick::model::load_cell_config(path), cam, board);
  SimSession out;
  out.backend = std::make_unique<trackpick::simcell::SimBackend>(cell);
  out.backend->advance(
      0.6);  // the core takes over and the gripper finishes its start-up activation
  tc::CaptureOptions o;
  o.views = s.views > 0 ? s.views : default_views;
  o.seed = s.seed;
  o.save_dir = s.save_images;
  o.q_start = tc::load_sequence_config(path, cell).initial_q;
  o.move_to_start = true;
  const trackpick::Pose T_base_world = out.backend->T_base_world();
  o.T_nominal_board = cam == tc::CalibCamera::kinect
                          ? cell.calibration_board->T_mount_board
                          : T_base_world * cell.calibration_board->T_mount_board;
  o.min_height_base_m =
      (T_base_world *
       Eigen::Vector3d(0, 0, trackpick::model::rail_top_height(cell.conveyor) + 0.03))
          .z();
  std::fprintf(stderr,
               "capturing %d views of a %dx%d board (%.0f mm squares) with the %s on the simulated "
               "cell ...\n",
               o.views, board.cols, board.rows, board.square_m * 1e3,
               cam == tc::CalibCamera::kinect ? "kinect" : "webcam");
  out.capture = tc::capture_board_views(*out.backend, cam, board, o);
  for (const auto& f : out.capture.failed_moves) std::printf("view skipped: %s\n", f.c_str());
  std::printf("captured %zu views in %.1f s of cell time (%d poses sampled, %d unreachable)\n",
              out.capture.views.size(), out.capture.cell_time_s, out.capture.candidates_tried,
              out.capture.unreachable);
  return out;
}

void print_intrinsics(const tp::IntrinsicsCalibration& cal, std::size_t n_images) {
  for (const auto& n : cal.images_rejected) std::printf("board not found: %s\n", n.c_str());
  std::printf("images used: %zu of %zu (%dx%d)\n", cal.images_used.size(), n_images, cal.K.width,
              cal.K.height);
  std::printf("fx %.4f fy %.4f cx %.4f cy %.4f\ndist", cal.K.fx, cal.K.fy, cal.K.cx, cal.K.cy);
  for (double d : cal.dist) std::printf(" %.6f", d);
  std::printf("\nrms %.4f px\n", cal.rms_px);
}

void run_calibrate(const CalibArgs& a) {
  std::vector<tp::GreyImage> images;
  nlohmann::json truth_json;
  tp::IntrinsicsCalibration cal;
  tp::Board board;
  if (a.sim.sim) {
    const tc::CalibCamera cam = tc::parse_calib_camera(a.sim.camera);
    board = board_of(a.board, a.square, cam);
    SimSession s = capture_in_sim(a.sim, cam, board, 20);
    for (auto& v : s.capture.views) images.push_back(std::move(v.image));
    cal = tp::calibrate_intrinsics(images, board, a.fix_aspect, a.fix_k3);
    print_intrinsics(cal, images.size());
    const tp::Intrinsics K = cam == tc::CalibCamera::kinect ? s.backend->kinect().intrinsics()
                                                            : s.backend->webcam().intrinsics();
    auto pct = [](double got, double want) { return 100.0 * (got - want) / want; };
    std::printf("sim truth: fx %.4f fy %.4f cx %.4f cy %.4f, no distortion\n", K.fx, K.fy, K.cx,
                K.cy);
    std::printf("error: fx %+.3f %% fy %+.3f %% cx %+.3f %% cy %+.3f %%\n", pct(cal.K.fx, K.fx),
                pct(cal.K.fy, K.fy), pct(cal.K.cx, K.cx), pct(cal.K.cy, K.cy));
    truth_json = {{"fx", K.fx},
                  {"fy", K.fy},
                  {"cx", K.cx},
                  {"cy", K.cy},
                  {"error_percent",
                   {{"fx", pct(cal.K.fx, K.fx)},
                    {"fy", pct(cal.K.fy, K.fy)},
                    {"cx", pct(cal.K.cx, K.cx)},
                    {"cy", pct(cal.K.cy, K.cy)}}}};
  } else {
    if (a.images.empty())
      throw trackpick::Error("calibrate intrinsics: give --images DIR or --sim");
    if (a.board.empty() || !(a.square > 0))
      throw trackpick::Error(
          "calibrate intrinsics: --images needs --board COLSxROWS and --square METRES");
    board = tp::parse_board(a.board, a.square);
    images = tp::read_images(a.images);
    cal = tp::calibrate_intrinsics(images, board, a.fix_aspect, a.fix_k3);
    print_intrinsics(cal, images.size());
  }
  if (!a.out.empty()) {
    tp::save_intrinsics_yaml(a.out, cal);
    std::printf("wrote %s\n", a.out.c_str());
  }
  if (!a.json.empty()) {
    nlohmann::json j{{"fx", cal.K.fx},
                     {"fy", cal.K.fy},
                     {"cx", cal.K.cx},
                     {"cy", cal.K.cy},
                     {"dist", cal.dist},
                     {"rms", cal.rms_px},
                     {"images_used", cal.images_used.size()},
                     {"images_rejected", cal.images_rejected}};
    if (!truth_json.is_null()) j["sim_truth"] = truth_json;
    write_text(a.json, j.dump(2));
  }
}

// --sim extrinsics: Kinect -> base (board in the gripper) or webcam -> flange (board on the belt)
void run_sim_extrinsics(const ExtrinsicsArgs& a, tc::CalibCamera cam) {
  const tp::Board board = board_of(a.board, a.square, cam);
  if ((board.cols + board.rows) % 2 == 0)
    throw trackpick::Error(
        "board " + std::to_string(board.cols) + "x" + std::to_string(board.rows) +
        ": hand-eye needs cols + rows odd (an even sum looks the same turned by 180 deg)");
  SimSession s = capture_in_sim(a.sim, cam, board, 15);
  for (const auto& v : s.capture.views)
    if (!v.found) std::printf("board not found: %s\n", v.name.c_str());
  const bool kinect = cam == tc::CalibCamera::kinect;
  tp::Intrinsics K = kinect ? s.backend->kinect().intrinsics() : s.backend->webcam().intrinsics();
  std::vector<double> dist;
  std::string k_source = "the camera's reported intrinsics";
  if (!a.intrinsics.empty()) {
    const tp::IntrinsicsCalibration c = tp::load_intrinsics_yaml(a.intrinsics);
    K = c.K;
    dist = c.dist;
    k_source = a.intrinsics;
  }
  const tc::ExtrinsicsResult r = tc::solve_extrinsics(cam, s.capture.views, board, K, dist);
  const trackpick::Pose truth =
      kinect ? s.backend->true_T_base_kinect() : s.backend->true_T_flange_webcam();
  const std::string name = kinect ? "T_base_camera" : "T_flange_camera";
  const Eigen::Vector3d p = r.T_parent_camera.translation(),
                        rv = trackpick::rotation_vector(r.T_parent_camera.linear());
  std::printf(
      "%s from %d views (intrinsics: %s): p = (%.4f, %.4f, %.4f) m, rotvec = (%.5f, %.5f, %.5f) "
      "rad; reprojection rms %.3f px\n",
      name.c_str(), r.views_used, k_source.c_str(), p.x(), p.y(), p.z(), rv.x(), rv.y(), rv.z(),
      r.rms_px);
  const tc::PoseError e = tc::pose_error(r.T_parent_camera, truth),
                      e0 = tc::pose_error(r.T_parent_camera_closed_form, truth);
  std::printf(
      "error against the sim's true mounting: %.3f mm, %.4f deg (closed form %s before refinement: "
      "%.3f mm, %.4f deg)\n",
      e.position_m * 1e3, deg(e.angle_rad), kinect ? "robot-world hand-eye" : "hand-eye (Park)",
      e0.position_m * 1e3, deg(e0.angle_rad));
  if (!a.out.empty()) {
    tp::ExtrinsicsFile f;
    f.camera = kinect ? "kinect" : "webcam";
    f.parent = kinect ? "base" : "flange";
    f.T_parent_camera = r.T_parent_camera;
    f.rms_px = r.rms_px;
    f.views = r.views_used;
    tp::save_extrinsics_yaml(a.out, f);
    std::printf("wrote %s (cameras.%s.calibration in a cell file loads it)\n", a.out.c_str(),
                f.camera.c_str());
  }
  if (!a.json.empty()) {
    nlohmann::json j{{"camera", kinect ? "kinect" : "webcam"},
                     {"views_used", r.views_used},
                     {"rms_px", r.rms_px},
                     {"position_m", {p.x(), p.y(), p.z()}},
                     {"rotvec_rad", {rv.x(), rv.y(), rv.z()}},
                     {"error_mm", e.position_m * 1e3},
                     {"error_deg", deg(e.angle_rad)},
                     {"closed_form_error_mm", e0.position_m * 1e3},
                     {"closed_form_error_deg", deg(e0.angle_rad)}};
    write_text(a.json, j.dump(2));
  }
}

void run_hand_eye_files(const ExtrinsicsArgs& a) {
  // poses file (YAML): one entry per image: {image: name, T_base_flange: [16 row-major]}
  if (a.images.empty() || a.poses.empty() || a.intrinsics.empty() || a.board.empty() ||
      !(a.square > 0))
    throw trackpick::Error(
        "calibrate hand-eye: give --images, --poses, --intrinsics, --board and --square (or "
        "--sim)");
  const tp::Board board = tp::parse_board(a.board, a.square);
  const tp::IntrinsicsCalibration K = tp::load_intrinsics_yaml(a.intrinsics);
  const auto images = tp::read_images(a.images);
  const YAML::Node root = YAML::LoadFile(a.poses);
  if (!root.IsSequence())
    throw trackpick::ConfigError(a.poses, "", "expected a list of {image, T_base_flange}");
  std::vector<trackpick::Pose> robot, board_poses;
  for (std::size_t i = 0; i < root.size(); ++i) {
    const std::string name = root[i]["image"].as<std::string>();
    const auto m = root[i]["T_base_flange"].as<std::vector<double>>();
    if (m.size() != 16)
      throw trackpick::ConfigError(a.poses, "[" + std::to_string(i) + "].T_base_flange",
                                   "needs 16 numbers");
    trackpick::Pose T = trackpick::Pose::Identity();
    for (int k = 0; k < 16; ++k) T.matrix()(k / 4, k % 4) = m[static_cast<std::size_t>(k)];
    const auto it = std::find_if(images.begin(), images.end(),
                                 [&](const tp::GreyImage& g) { return g.name == name; });
    if (it == images.end())
      throw trackpick::ConfigError(a.poses, "[" + std::to_string(i) + "].image",
                                   name + " not in " + a.images);
    trackpick::Pose Tcb;
    if (!tp::board_pose(*it, board, K.K, K.dist, Tcb)) {
      std::printf("board not found: %s\n", name.c_str());
      continue;
    }
    robot.push_back(T);
    board_poses.push_back(Tcb);
  }
  const bool eih = a.mode == "eye-in-hand";
  const trackpick::Pose X =
      eih ? tp::solve_eye_in_hand(robot, board_poses) : tp::solve_eye_to_hand(robot, board_poses);
  const std::string name = eih ? "T_flange_camera" : "T_base_camera";
  const Eigen::Vector3d p = X.translation(), r = trackpick::rotation_vector(X.linear());
  std::printf(
      "%s from %zu poses: p = (%.4f, %.4f, %.4f) m, rotvec = (%.4f, %.4f, %.4f) rad (%.2f deg)\n",
      name.c_str(), robot.size(), p.x(), p.y(), p.z(), r.x(), r.y(), r.z(), deg(r.norm()));
  if (!a.out.empty()) {
    tp::ExtrinsicsFile f;
    f.camera = eih ? "webcam" : "kinect";
    f.parent = eih ? "flange" : "base";
    f.T_parent_camera = X;
    f.views = static_cast<int>(robot.size());
    tp::save_extrinsics_yaml(a.out, f);
    std::printf("wrote %s\n", a.out.c_str());
  }
}

// `--out DIR`: the folder is created and the file named `name` inside it is written
std::string out_file(const std::string& dir, const std::string& name) {
  if (dir.empty()) return {};
  std::filesystem::create_directories(dir);
  return (std::filesystem::path(dir) / name).string();
}

const trackpick::app::CommandRegistrar reg(310, [](CLI::App& root) {
  auto* cal = root.add_subcommand(
      "calibrate",
      "camera calibration (intrinsics, Kinect -> base extrinsics, webcam -> flange hand-eye)");
  cal->require_subcommand(1);
  {
    auto a = std::make_shared<CalibArgs>();
    auto* c = cal->add_subcommand(
        "intrinsics",
        "checkerboard intrinsics (Zhang) from a folder of images or on the simulated cell");
    auto* img = c->add_option("--images", a->images, "folder of JPEG/PNG images");
    auto* sim = c->add_flag("--sim", a->sim.sim,
                            "capture the board on the simulated cell (Kinect: board in the "
                            "gripper; webcam: board on the belt)");
    img->excludes(sim);
    c->add_option("--board", a->board, "inner corners COLSxROWS (--sim default 8x5)");
    c->add_option("--square", a->square,
                  "square size [m] (--sim default 0.03 Kinect, 0.015 webcam)");
    c->add_flag("--fix-aspect", a->fix_aspect, "fix fx/fy = 1");
    c->add_flag("--fix-k3", a->fix_k3,
                "no sixth-order radial distortion term (k3 = 0; lenses that are not wide-angle)");
    c->add_option("--out", a->out,
                  "output folder: <camera>_intrinsics.yaml (OpenCV FileStorage; camera.yaml for "
                  "--images)");
    c->add_option("--json", a->json,
                  "write JSON to this file (fx, fy, cx, cy, dist, rms, images_used; --sim: "
                  "sim_truth)");
    add_sim_options(c, a->sim, true);
    c->footer(
        "Examples:\n"
        "  trackpick calibrate intrinsics --sim --camera kinect --views 20 --out calib\n"
        "  trackpick calibrate intrinsics --images photos --board 9x6 --square 0.025 --out calib");
    c->callback([a] {
      CalibArgs b = *a;
      b.out = out_file(a->out, a->sim.sim ? a->sim.camera + "_intrinsics.yaml" : "camera.yaml");
      run_calibrate(b);
    });
  }
  {
    auto a = std::make_shared<ExtrinsicsArgs>();
    auto* c =
        cal->add_subcommand("extrinsics",
                            "Kinect -> robot base on the simulated cell: the board in the gripper "
                            "at planned robot poses, hand-eye + reprojection refinement");
    c->add_option("--board", a->board, "inner corners COLSxROWS, cols + rows odd (default 8x5)");
    c->add_option("--square", a->square, "square size [m] (default 0.03)");
    c->add_option("--intrinsics", a->intrinsics,
                  "intrinsics FileStorage YAML (default: the camera's reported intrinsics)");
    c->add_option("--out", a->out,
                  "output folder: kinect_extrinsics.yaml (FileStorage; a cell file's "
                  "cameras.kinect.calibration)");
    c->add_option("--json", a->json, "write JSON to this file (pose, error against the truth)");
    add_sim_options(c, a->sim, false);
    c->footer(
        "Examples:\n"
        "  trackpick calibrate extrinsics --views 15 --out calib\n"
        "  trackpick calibrate extrinsics --intrinsics calib/kinect_intrinsics.yaml --out calib");
    c->callback([a] {
      ExtrinsicsArgs b = *a;
      b.out = out_file(a->out, "kinect_extrinsics.yaml");
      run_sim_extrinsics(b, tc::CalibCamera::kinect);
    });
  }
  {
    auto a = std::make_shared<ExtrinsicsArgs>();
    auto* h = cal->add_subcommand("hand-eye",
                                  "camera-robot calibration from board images + flange poses, or "
                                  "(--sim) the wrist webcam -> flange on the simulated cell");
    auto* sim = h->add_flag("--sim", a->sim.sim,
                            "webcam -> flange on the simulated cell (board on the belt, the arm "
                            "moves the webcam over it)");
    h->add_option("--images", a->images, "folder of board images")->excludes(sim);
    h->add_option("--poses", a->poses, "YAML list of {image, T_base_flange: [16]}")->excludes(sim);
    h->add_option("--intrinsics", a->intrinsics, "intrinsics FileStorage YAML (--sim: optional)");
    h->add_option("--board", a->board, "inner corners COLSxROWS (--sim default 8x5)");
    h->add_option("--square", a->square, "square size [m] (--sim default 0.015)");
    h->add_option("--mode", a->mode, "eye-to-hand (fixed camera, board on flange) | eye-in-hand")
        ->check(CLI::IsMember({"eye-to-hand", "eye-in-hand"}));
    h->add_option("--out", a->out,
                  "output folder: webcam_hand_eye.yaml (--sim) or hand_eye.yaml (FileStorage; a "
                  "cell file's cameras.<name>.calibration)");
    h->add_option("--json", a->json, "write JSON to this file (--sim)");
    add_sim_options(h, a->sim, false);
    h->footer(
        "Examples:\n"
        "  trackpick calibrate hand-eye --sim --views 12 --out calib\n"
        "  trackpick calibrate hand-eye --images shots --poses poses.yaml --intrinsics cam.yaml "
        "--mode eye-in-hand --out calib");
    h->callback([a] {
      ExtrinsicsArgs b = *a;
      b.out = out_file(a->out, a->sim.sim ? "webcam_hand_eye.yaml" : "hand_eye.yaml");
      if (b.sim.sim)
        run_sim_extrinsics(b, tc::CalibCamera::webcam);
      else
        run_hand_eye_files(b);
    });
  }
});

}  // namespace
