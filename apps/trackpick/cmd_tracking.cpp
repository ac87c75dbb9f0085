// `trackpick tracking ...`: tools of the tracking layer on files (the end-to-end runs
// `trackpick run --scenario ...` and `trackpick eval tracking` live with the cell).
//   tracking belt-edge --image F [--upper-fraction X] [--expected-deg A]
//       Hough belt edge (§6.3.1) of a webcam image: the edge angle in the image.
//   tracking revisions --db F [--json]
//       the revision database (§6.3.2): count, mean offset and R_c_avg per (type, stable pose).
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <string>

#include "command.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/common/pose.hpp"
#include "trackpick/tracking/belt_edge.hpp"
#include "trackpick/tracking/image_io.hpp"
#include "trackpick/tracking/revision_db.hpp"

namespace {

struct EdgeOpts {
  std::string image;
  double upper_fraction = 0.5;
  double expected_deg = 0.0;
};
struct RevOpts {
  std::string db;
  bool json = false;
};

const trackpick::app::CommandRegistrar reg(60, [](CLI::App& root) {
  auto* cmd =
      root.add_subcommand("tracking", "tracking-layer tools (belt edge, revision database)");
  cmd->require_subcommand(1);

  auto eo = std::make_shared<EdgeOpts>();
  auto* edge = cmd->add_subcommand("belt-edge", "Hough conveyor edge of a webcam image");
  edge->add_option("--image", eo->image, "colour image (PNG/JPEG)")->required();
  edge->add_option("--upper-fraction", eo->upper_fraction, "search the upper fraction of the image")
      ->check(CLI::Range(0.05, 1.0));
  edge->add_option("--expected-deg", eo->expected_deg, "expected edge direction [deg]")
      ->check(CLI::Range(-90.0, 90.0));
  edge->footer(
      "Examples:\n"
      "  trackpick tracking belt-edge --image snap/webcam_rgb.png\n"
      "  trackpick tracking belt-edge --image frame.png --upper-fraction 0.4 --expected-deg 5");
  edge->callback([eo] {
    const cv::Mat img = trackpick::tracking::read_color_image(eo->image);
    trackpick::tracking::BeltEdgeParams p;
    p.upper_fraction = eo->upper_fraction;
    p.expected_angle_rad = eo->expected_deg * M_PI / 180.0;
    trackpick::tracking::BeltEdgeDetector det(p);
    trackpick::tracking::BeltEdge e;
    if (det.detect(img, e) != trackpick::tracking::BeltEdgeStatus::kOk) {
      std::fprintf(stderr, "%s: no belt edge found in the upper %.0f %% of the image\n",
                   eo->image.c_str(), 100 * eo->upper_fraction);
      trackpick::app::exit_code() = 2;
      return;
    }
    std::printf("edge angle %.3f deg (Hough %.3f deg), point (%.1f, %.1f) px, %d inliers\n",
                e.angle_rad * 180.0 / M_PI, e.hough_angle_rad * 180.0 / M_PI, e.point_px.x(),
                e.point_px.y(), e.inliers);
  });

  auto ro = std::make_shared<RevOpts>();
  auto* rev = cmd->add_subcommand("revisions", "summarize a revision database of past grasps");
  rev->add_option("--db", ro->db, "revision database (JSON)")->required();
  rev->add_flag("--json", ro->json, "print JSON");
  rev->footer(
      "Examples:\n"
      "  trackpick tracking revisions --db runs/demo/revisions.json\n"
      "  trackpick tracking revisions --db runs/demo/revisions.json --json");
  rev->callback([ro] {
    const auto db = trackpick::tracking::RevisionDb::load(ro->db);
    nlohmann::json out = nlohmann::json::array();
    for (const auto& [key, revs] : db.entries()) {
      const auto a = db.average(key);
      const Eigen::Vector3d rv = trackpick::rotation_vector(a.R_c_avg);
      if (ro->json) {
        out.push_back({{"type", key.type},
                       {"stable_pose", key.stable_pose},
                       {"count", a.count},
                       {"offset_m", {a.offset_m.x(), a.offset_m.y(), a.offset_m.z()}},
                       {"R_c_avg_rotvec_rad", {rv.x(), rv.y(), rv.z()}}});
      } else {
        std::printf("%-16s pose %d: %d revisions, offset (%.2f, %.2f, %.2f) mm, R_c_avg %.3f deg\n",
                    key.type.c_str(), key.stable_pose, a.count, 1e3 * a.offset_m.x(),
                    1e3 * a.offset_m.y(), 1e3 * a.offset_m.z(), rv.norm() * 180.0 / M_PI);
      }
    }
    if (ro->json) std::printf("%s\n", out.dump(2).c_str());
  });
});

}  // namespace
