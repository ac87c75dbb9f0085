// The simulated cell as the grasp-verifier dataset renderer (see sim_grasp_renderer.hpp).
#include "trackpick/simcell/sim_grasp_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "trackpick/common/error.hpp"
#include "trackpick/grasp/operation_db.hpp"
#include "trackpick/model/parts.hpp"
#include "trackpick/sim/grasp_scene.hpp"

namespace trackpick::simcell {
namespace {
namespace g = trackpick::grasp;

constexpr double kDeg = M_PI / 180.0;
// largest closing misalignment tried [rad] (assumed: a tracking yaw error beyond 40 deg would be
// caught by the Hough edge check before the grasp)
constexpr double kMaxCommand = 40.0 * kDeg;
// a held part further off than this is another failure than a skew (assumed)
constexpr double kMaxTilt = 10.0 * kDeg;
constexpr double kMaxOffset = 0.012;

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

hal::GripperMode to_hal(g::GraspMode m) {
  switch (m) {
    case g::GraspMode::basic:
      return hal::GripperMode::kBasic;
    case g::GraspMode::pinch:
      return hal::GripperMode::kPinch;
    case g::GraspMode::wide:
      return hal::GripperMode::kWide;
    case g::GraspMode::scissor:
      return hal::GripperMode::kScissor;
  }
  return hal::GripperMode::kBasic;
}

class SimGraspRenderer final : public g::GraspImageRenderer {
 public:
  SimGraspRenderer(const model::CellConfig& c, const std::string& grasps_file)
      : opdb_(g::OperationDb::load(grasps_file)), scene_(c, scene_grasps(opdb_)) {}
  std::vector<std::string> part_types() const override { return scene_.part_types(); }
  std::vector<std::vector<int>> pose_classes(const std::string& type) const override {
    std::vector<std::pair<int, std::vector<int>>> by_class;
    for (const int p : scene_.stable_poses(type)) {
      const int c = scene_.pose_class(type, p);
      auto it = std::find_if(by_class.begin(), by_class.end(),
                             [&](const auto& e) { return e.first == c; });
      if (it == by_class.end())
        by_class.emplace_back(c, std::vector<int>{p});
      else
        it->second.push_back(p);
    }
    std::sort(by_class.begin(), by_class.end());
    std::vector<std::vector<int>> out;
    for (auto& [c, poses] : by_class) out.push_back(std::move(poses));
    return out;
  }
  int pose_class(const std::string& type, int stable_pose) const override {
    return scene_.pose_class(type, stable_pose);
  }
  int equivalents(const std::string& type, int stable_pose) const override {
    return scene_.equivalents(type, stable_pose);
  }
  std::string name() const override { return "sim"; }
  bool synthetic() const override { return false; }

  g::Image8 render(const g::GraspRenderRequest& rq) override {
    sim::GraspShot shot;
    shot.part_type = rq.part_type;
    shot.stable_pose = rq.stable_pose;
    shot.equivalent = rq.equivalent;
    // the cell looks at the post-pick pose, the grasp's approach distance up (the belt behind the
    // part is then as far as in the cell's frames); +-1 cm (assumed: a real post-pick varies)
    const g::Grasp* taught =
        rq.stable_pose >= 0 ? opdb_.find(rq.part_type, rq.stable_pose) : nullptr;
    if (!taught)
      for (const auto& gr : opdb_.grasps())
        if (gr.part == rq.part_type) {
          taught = &gr;
          break;
        }
    if (taught)
      shot.lift_m =
          taught->approach_m +
          0.01 * (2.0 * static_cast<double>(mix(rq.seed ^ 0x11F7ull) >> 11) / 9007199254740992.0 -
                  1.0);
    shot.light = rq.light;
    shot.offset_x_m = rq.offset_x_m;
    shot.offset_y_m = rq.offset_y_m;
    // where along the belt the grasp happens: the background behind the part (assumed: the
    // working area +-0.25 m around the belt centre)
    shot.belt_x_m = -0.25 + 0.5 * (rq.belt_phase_m - std::floor(rq.belt_phase_m));
    // grip force register 30..100 % (assumed: low forces let the part sit where it was touched)
    shot.force =
        0.3 + 0.7 * static_cast<double>(mix(rq.seed ^ 0xF0Cull) >> 11) / 9007199254740992.0;
    truth_ = {};
    truth_.label = rq.label;
    truth_.grip_force = shot.force;
    if (rq.label == g::GraspLabel::negative) {
      shot.kind = rq.negative == g::NegativeKind::empty_gripper
                      ? sim::GraspShot::Kind::kEmptyGripper
                      : sim::GraspShot::Kind::kPartOnBelt;
      shot.seed = rq.seed;
      (void)scene_.shoot(shot, frame_);
      return to_image(frame_);
    }
    shot.kind = sim::GraspShot::Kind::kHeld;
    const double want = rq.skew_rad;
    double command = want;
    std::string tried;
    for (int attempt = 0; attempt < kMaxGraspAttempts; ++attempt) {
      shot.seed = mix(rq.seed + static_cast<std::uint64_t>(attempt));
      shot.yaw_misalignment_rad = command;
      const sim::GraspTruth t = scene_.shoot(shot, frame_);
      const double s = t.skew_rad;
      // a grasp that knocked the part into another pose (tilted, pushed off the pads or spun
      // beyond the skew range) is no sample of this scheme: try again
      const bool sane = t.held && t.tilt_rad < kMaxTilt &&
                        std::hypot(t.offset_x_m, t.offset_y_m) < kMaxOffset &&
                        std::abs(s) <= rq.skew_max_rad;
      const double correct_max =
          scene_.yaw_symmetric(rq.part_type, rq.stable_pose) ? rq.skew_max_rad : rq.correct_max_rad;
      const g::GraspLabel got = !sane                        ? g::GraspLabel::negative
                                : std::abs(s) <= correct_max ? g::GraspLabel::correct
                                : s >= rq.skew_min_rad       ? g::GraspLabel::clockwise
                                : s <= -rq.skew_min_rad      ? g::GraspLabel::counter_clockwise
                                                             : g::GraspLabel::negative;
      tried += fmt::format("{}[cmd {:.1f} -> {} {:.1f} deg{}]", tried.empty() ? "" : " ",
                           command / kDeg, t.held ? "held" : "dropped", s / kDeg,
                           t.held && !sane
                               ? fmt::format(" tilt {:.1f} deg off {:.1f} mm", t.tilt_rad / kDeg,
                                             1e3 * std::hypot(t.offset_x_m, t.offset_y_m))
                               : "");
      if (got == rq.label) {
        truth_.skew_rad = s;
        truth_.offset_x_m = t.offset_x_m;
        truth_.offset_y_m = t.offset_y_m;
        truth_.commanded_skew_rad = command;
        truth_.tilt_rad = t.tilt_rad;
        return to_image(frame_);
      }
      if (!sane) {
        command *= 0.7;  // too far off to hold it in this pose: close nearer the taught yaw
      } else if (rq.label == g::GraspLabel::correct && correct_max < rq.skew_min_rad) {
        // the settled yaw is off by a bias of this grasp: aim for the middle of the range
        command = std::clamp(command - s + 0.5 * std::clamp(want, -correct_max, correct_max),
                             -correct_max, correct_max);
      } else if (std::abs(s) > 0.2 * kDeg && std::signbit(s) == std::signbit(want)) {
        command = std::clamp(command * want / s, -kMaxCommand,
                             kMaxCommand);  // the fingers straightened it
      } else {
        command = std::clamp(command * 1.5, -kMaxCommand, kMaxCommand);
      }
    }
    throw Error(fmt::format(
        "sim grasp renderer: no {} grasp of '{}' stable pose {} realised for a wanted skew of "
        "{:.1f} deg: {}",
        g::to_string(rq.label), rq.part_type, rq.stable_pose, want / kDeg, tried));
  }

  bool yaw_symmetric(const std::string& part_type, int stable_pose) const override {
    return scene_.yaw_symmetric(part_type, stable_pose);
  }

  bool last_truth(g::GraspRenderTruth& t) const override {
    t = truth_;
    return true;
  }

 private:
  static g::Image8 to_image(const hal::RgbImage& f) {
    g::Image8 img(f.width, f.height, 3);
    std::memcpy(img.pixels.data(), f.data.data(), f.data.size());
    return img;
  }
  g::OperationDb opdb_;
  sim::GraspScene scene_;
  hal::RgbImage frame_;
  g::GraspRenderTruth truth_;
};

}  // namespace

std::vector<sim::SceneGrasp> scene_grasps(const g::OperationDb& db) {
  std::vector<sim::SceneGrasp> out;
  for (const g::Grasp& gr : db.grasps()) {
    sim::SceneGrasp s;
    s.part_type = gr.part;
    s.stable_pose = gr.stable_pose;
    s.T_part_tool = gr.T_part_tool;
    s.mode = to_hal(gr.mode);
    s.symmetry_order = gr.symmetry_order;
    out.push_back(std::move(s));
  }
  return out;
}

std::unique_ptr<grasp::GraspImageRenderer> make_sim_grasp_renderer(const model::CellConfig& config,
                                                                   const std::string& grasps_file) {
  const std::string file = grasps_file.empty()
                               ? (std::filesystem::path(config.data_dir) / "grasps.yaml").string()
                               : grasps_file;
  return std::make_unique<SimGraspRenderer>(config, file);
}

std::unique_ptr<grasp::GraspImageRenderer> make_sim_grasp_renderer(const std::string& config_path) {
  const std::string path =
      config_path.empty()
          ? (std::filesystem::path(model::default_data_dir()) / "cell.yaml").string()
          : config_path;
  return make_sim_grasp_renderer(model::load_cell_config(path));
}

void register_sim_grasp_renderer() {
  grasp::register_grasp_renderer(
      "sim", [](const std::string& config) { return make_sim_grasp_renderer(config); });
}

std::vector<std::pair<std::string, std::vector<int>>> verified_stable_poses(
    const model::CellConfig& cell) {
  std::vector<std::pair<std::string, std::vector<int>>> out;
  for (const auto& p :
       model::load_parts((std::filesystem::path(cell.data_dir) / cell.parts_dir).string())) {
    const int taught = sim::grasp_scene_stable_pose(p.name);
    if (taught < 0 || taught >= static_cast<int>(p.stable_poses.size())) continue;
    std::vector<int> poses;
    for (std::size_t k = 0; k < p.stable_poses.size(); ++k)
      if (p.stable_poses[k].pose_class ==
          p.stable_poses[static_cast<std::size_t>(taught)].pose_class)
        poses.push_back(static_cast<int>(k));
    out.emplace_back(p.name, poses);
  }
  return out;
}

}  // namespace trackpick::simcell
