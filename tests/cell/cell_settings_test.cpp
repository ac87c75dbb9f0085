// The cell's tuning file (data/cell_tuning.yaml, named by data/cell.yaml): the shipped file gives
// exactly the settings the cell ran with before it existed (the settings structs' defaults and
// the values run.cpp set in code), it holds every key the loader knows, a key left out keeps its
// default, and every wrong value is refused with the file, the key, the value and the range.
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "trackpick/cell/cell_settings.hpp"
#include "trackpick/cell/run.hpp"
#include "trackpick/common/config.hpp"
#include "trackpick/common/error.hpp"
#include "trackpick/model/cell_config.hpp"
#include "trackpick/robot/data_path.hpp"

namespace trackpick::cell {
namespace {

namespace fs = std::filesystem;

// ---- the configs as run.cpp built them before the tuning file (the reference)

StaticCellConfig static_config_before(const model::CellConfig& cell, const Pose& T_base_world,
                                      const RunOptions& o) {
  StaticCellConfig sc;
  sc.belt_speed_mps = cell.conveyor.initial_speed_mps > 0 ? cell.conveyor.initial_speed_mps : 0.08;
  if (o.belt_speed_mps > 0) sc.belt_speed_mps = o.belt_speed_mps;
  sc.pick_point_base =
      T_base_world * Eigen::Vector3d(cell.conveyor.center_xy.x() + cell.conveyor.light_sensor_x_m,
                                     cell.conveyor.center_xy.y(), cell.conveyor.top_height_m);
  for (const auto& p : cell.platforms) sc.platform_names.push_back(p.name);
  sc.verbose = o.verbose;
  sc.unknown_frames_dir = (fs::path(o.out_dir) / "unknown_frames").string();
  return sc;
}

TrackingCellConfig tracking_config_before(const model::CellConfig& cell, const Pose& T_base_world,
                                          const StaticCellConfig& sc, const std::string& strategy,
                                          double velocity_ratio) {
  TrackingCellConfig tc;
  tc.velocity_ratio = velocity_ratio;
  tc.base = sc;
  tc.strategy = strategy;
  const auto& cv = cell.conveyor;
  tc.belt.origin =
      T_base_world * Eigen::Vector3d(cv.center_xy.x(), cv.center_xy.y(), cv.top_height_m);
  tc.belt.direction = (T_base_world.linear() * Eigen::Vector3d::UnitX()).normalized();
  tc.belt.surface_z = tc.belt.origin.z();
  tc.belt.half_width = cv.width_m / 2;
  tc.belt.s_start = cv.light_sensor_x_m - 0.10;
  tc.belt.s_exit = cv.length_m / 2 - 0.05;
  tc.thesis.strike_s_m = cv.light_sensor_x_m;
  tc.min_tool_height_m = cell.gripper.pad_length_m / 2 + 0.012;
  tc.queue.max_coast_s = 30.0;
  tc.belt_plane_correction = true;  // run_cell set it for both tracking scenarios
  return tc;
}

// ---- field-by-field comparison

#define SAME(field) EXPECT_EQ(a.field, b.field) << #field

void expect_same(const StaticCellConfig& a, const StaticCellConfig& b) {
  SAME(belt_speed_mps);
  SAME(settle_s);
  SAME(recognition_attempts);
  SAME(grasp_attempts);
  SAME(pick_point_base);
  SAME(pick_zone_radius_m);
  SAME(arrival_timeout_s);
  SAME(frame_timeout_s);
  SAME(beam_clear_timeout_s);
  SAME(recovery_lift_m);
  SAME(restart_on_way_back);
  SAME(platform_names);
  SAME(verbose);
  SAME(unknown_frames_dir);
}

void expect_same(const TrackingCellConfig& a, const TrackingCellConfig& b) {
  expect_same(a.base, b.base);
  SAME(strategy);
  SAME(belt.origin);
  SAME(belt.direction);
  SAME(belt.surface_z);
  SAME(belt.s_start);
  SAME(belt.s_exit);
  SAME(belt.half_width);
  SAME(thesis.strike_s_m);
  SAME(thesis.v_arm_mps);
  SAME(thesis.a_arm_mps2);
  SAME(thesis.j_arm_mps3);
  SAME(thesis.hover_height_m);
  SAME(thesis.align_tol_m);
  SAME(thesis.arrive_tol_m);
  SAME(thesis.capture_tol_m);
  SAME(thesis.close_tol_m);
  SAME(thesis.close_speed_tol_mps);
  SAME(thesis.close_wait_s);
  SAME(thesis.exit_margin_m);
  SAME(thesis.retreat_height_m);
  SAME(thesis.close_time_s);
  SAME(thesis.lift_height_m);
  SAME(rendezvous.limits.v_max_mps);
  SAME(rendezvous.limits.a_max_mps2);
  SAME(rendezvous.hover_height_m);
  SAME(rendezvous.lift_height_m);
  SAME(rendezvous.retreat_height_m);
  SAME(rendezvous.min_tool_height_m);
  SAME(rendezvous.hover_pos_tol_m);
  SAME(rendezvous.hover_vel_tol_mps);
  SAME(rendezvous.pos_tol_m);
  SAME(rendezvous.vel_tol_mps);
  SAME(rendezvous.close_time_s);
  SAME(rendezvous.lift_blend_s);
  SAME(rendezvous.exit_margin_m);
  SAME(rendezvous.bound_slack);
  SAME(segmenter.reference_frames);
  SAME(segmenter.use_color);
  SAME(segmenter.use_depth);
  SAME(segmenter.color_threshold);
  SAME(segmenter.depth_threshold_m);
  SAME(segmenter.open_kernel_px);
  SAME(segmenter.close_kernel_px);
  SAME(segmenter.min_area_px);
  SAME(segmenter.max_area_px);
  SAME(segmenter.roi);
  SAME(segmenter.max_blobs);
  SAME(localizer.mode);
  SAME(localizer.tracker_height_m);
  SAME(localizer.top_band_m);
  SAME(localizer.top_quantile);
  SAME(localizer.min_valid_px);
  SAME(localizer.min_depth_m);
  SAME(localizer.max_depth_m);
  SAME(localizer.min_area_m2);
  SAME(localizer.max_area_m2);
  SAME(kalman.q_along);
  SAME(kalman.q_lateral);
  SAME(kalman.sigma_pos_m);
  SAME(kalman.sigma_encoder_mps);
  SAME(kalman.sigma_p0_m);
  SAME(kalman.sigma_v0_mps);
  SAME(kalman.sigma_v0_lateral_mps);
  SAME(kalman.gate_chi2);
  SAME(kalman.gate_chi2_encoder);
  SAME(kalman.max_lag_s);
  SAME(kalman.maneuver_nis);
  SAME(kalman.nis_alpha);
  SAME(kalman.reacquire_after);
  SAME(kalman.maneuver_sigma_v_mps);
  SAME(queue.nominal_belt_speed_mps);
  SAME(queue.duplicate_radius_m);
  SAME(queue.gate_radius_m);
  SAME(queue.entry_zone_m);
  SAME(queue.auto_register);
  SAME(queue.max_coast_s);
  SAME(queue.sensor_lateral_sigma_m);
  SAME(velocity_ratio);
  SAME(hover_height_m);
  SAME(lift_height_m);
  SAME(hover_clearance_m);
  SAME(close_time_s);
  SAME(min_tool_height_m);
  SAME(reach_step_m);
  SAME(rendezvous_lead_s);
  SAME(track_span_m);
  SAME(track_joint_speed_share);
  SAME(track_timeout_s);
  SAME(step_s);
  SAME(encoder_window_s);
  SAME(reference_settle_s);
  SAME(belt_plane_correction);
  SAME(occlusion_radius_m);
  SAME(motion_timeout_s);
  SAME(gripper_timeout_s);
  SAME(retreat_timeout_s);
  SAME(brake_wait_s);
  SAME(stop_wait_s);
  SAME(locate_period_s);
  SAME(edge_margin_m);
  SAME(unknown_part_length_m);
  SAME(relook_nudge_m);
  SAME(locate_radius_m);
}

void expect_same(const EyeInHandConfig& a, const EyeInHandConfig& b) {
  SAME(webcam.roi);
  SAME(webcam.color_threshold);
  SAME(webcam.border_px);
  SAME(webcam.open_kernel_px);
  SAME(webcam.close_kernel_px);
  SAME(webcam.min_area_px);
  SAME(webcam.max_area_px);
  SAME(policy.min_updates);
  SAME(policy.min_interval_s);
  SAME(policy.max_jump_m);
  SAME(edge.upper_fraction);
  SAME(edge.blur_sigma_px);
  SAME(edge.canny_low);
  SAME(edge.canny_high);
  SAME(edge.rho_px);
  SAME(edge.theta_deg);
  SAME(edge.votes);
  SAME(edge.expected_angle_rad);
  SAME(edge.max_deviation_rad);
  SAME(edge.refine_band_px);
  SAME(edge.min_inliers);
  SAME(roi_margin_px);
  SAME(sigma_webcam_m);
  SAME(blob_area_ratio);
  SAME(sigma_recognized_m);
  SAME(sigma_v_lateral_mps);
  SAME(max_yaw_correction_deg);
  SAME(view_border_px);
  SAME(view_tol_m);
  SAME(grasp_slack_s);
  SAME(follow_joint_margin_rad);
  SAME(finger_clearance_m);
  SAME(min_follow_height_m);
  SAME(track_joint_margin_rad);
  SAME(follow_lead_m);
  SAME(takeover_lead_s);
  SAME(descend_pos_tol_m);
  SAME(close_speed_tol_mps);
  SAME(close_wait_s);
  SAME(bound_slack);
  SAME(tail_margin_m);
  SAME(belt_startup_s);
  SAME(view_share_step);
  SAME(follow_height_step_m);
  SAME(follow_height_round_m);
  SAME(descent_height_step_m);
  SAME(follow_track_step_m);
  SAME(follow_jump_max_rad);
  SAME(relead_tol_m);
  SAME(arrive_tol_m);
  SAME(frame_tool_match_s);
  SAME(frame_dir);
}

void expect_same(const GraspCheckConfig& a, const GraspCheckConfig& b) {
  SAME(frame_timeout_s);
  SAME(settle_s);
  SAME(max_yaw_correction_deg);
  SAME(revision_db_path);
  SAME(frame_dir);
  SAME(verified_poses);
  SAME(apply_revisions);
}

void expect_same(const SequenceConfig& a, const SequenceConfig& b) {
  SAME(initial_q);
  SAME(pre_place_height_m);
  SAME(release_clearance_m);
  SAME(speed_factor);
  SAME(finger_clearance_m);
  SAME(part_clearance_m);
  SAME(max_grasp_raise_m);
  SAME(min_pad_contact);
  SAME(motion_timeout_s);
  SAME(gripper_timeout_s);
  SAME(line_limit_margin_deg);
  SAME(recovery_clearance_deg);
  SAME(grasp_raise_step_m);
  SAME(opening_step_m);
  SAME(finger_sweep_step_m);
  SAME(rail_check_samples);
  SAME(path_check_samples);
  SAME(path_clearance_m);
  SAME(cap_velocity_only);
  SAME(pre_pick_joint_margin_deg);
  SAME(pre_pick_joint_move);
  SAME(open_while_moving);
  SAME(direct_to_pre_place);
  SAME(moving_part_allowance_s);
  SAME(quickest_place_yaw);
  SAME(narrow_place_open);
  SAME(narrow_pre_grasp);
  ASSERT_EQ(a.place.size(), b.place.size());
}

void expect_same(const perception::RecognizerConfig& a, const perception::RecognizerConfig& b) {
  SAME(area_min);
  SAME(area_max);
  SAME(stride);
  SAME(plane_threshold_m);
  SAME(plane_keep_above_m);
  SAME(cluster_tolerance_m);
  SAME(min_cluster_points);
  SAME(max_cluster_points);
  SAME(k_views);
  SAME(rolls_per_view);
  SAME(icp_coarse_iterations);
  SAME(icp_fine_iterations);
  SAME(icp_max_distance_m);
  SAME(inlier_distance_m);
  SAME(depth_tolerance_m);
  SAME(min_confidence);
  SAME(snap_to_stable_pose);
  SAME(belt_prior);
  SAME(belt_yaw_seeds);
  SAME(belt_height_tolerance_m);
  SAME(voxel_m);
  SAME(min_voxel_points);
  SAME(coarse_points);
  SAME(belt_refine);
  SAME(belt_normal_base);
  SAME(fragment_on_surface);
  SAME(union_gap_m);
}

#undef SAME

std::string shipped_cell() { return robot::data_path("cell.yaml"); }

// a pose of the base in the world that is not the identity (the shipped cell's is)
Pose some_T_base_world() {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.1, -0.2, 0.05);
  return T;
}

TEST(CellSettings, TheShippedTuningFileGivesTheSettingsTheCellRanWithBefore) {
  const model::CellConfig cell = model::load_cell_config(shipped_cell());
  ASSERT_FALSE(cell.tuning_file.empty());
  const CellSettings settings = load_cell_settings(cell);
  EXPECT_EQ(fs::path(settings.source).filename(), "cell_tuning.yaml");
  const Pose T_base_world = some_T_base_world();
  RunOptions o;
  o.out_dir = "out";
  for (double belt : {0.0, 0.05}) {
    SCOPED_TRACE(belt);
    o.belt_speed_mps = belt;
    const StaticCellConfig sc = run_static_config(cell, shipped_cell(), T_base_world, o, settings);
    expect_same(sc, static_config_before(cell, T_base_world, o));
    for (const std::string& strategy : {std::string("thesis"), std::string("rendezvous")})
      for (double ratio : {0.0, 1.2}) {
        SCOPED_TRACE(ratio);
        expect_same(run_tracking_config(cell, T_base_world, sc, strategy, ratio, settings),
                    tracking_config_before(cell, T_base_world, sc, strategy, ratio));
      }
  }
  // the CLI's defaults before: the velocity ratio 1.4, the grasp check's yaw limit 30 deg
  EXPECT_EQ(settings.tracking.velocity_ratio, 1.4);
  GraspCheckConfig gc_before;
  gc_before.max_yaw_correction_deg = 30.0;
  expect_same(settings.grasp_check, gc_before);
  expect_same(settings.eye_in_hand, EyeInHandConfig{});
  const Pose T_base_belt = T_base_world * model::T_world_belt(cell.conveyor);
  expect_same(run_recognizer_config(cell, T_base_belt, settings),
              perception::belt_recognizer_config(T_base_belt, -cell.conveyor.length_m / 2,
                                                 cell.conveyor.length_m / 2,
                                                 cell.conveyor.width_m / 2 - 0.01));
  const SequenceConfig seq_before = load_sequence_config(shipped_cell(), cell);
  SequenceConfig seq = seq_before;
  settings.sequence.apply(seq);
  expect_same(seq, seq_before);
}

TEST(CellSettings, ACellFileWithoutTuningRunsWithTheShippedValues) {
  model::CellConfig cell = model::load_cell_config(shipped_cell());
  const CellSettings shipped = load_cell_settings(cell);
  cell.tuning_file.clear();
  const CellSettings none = load_cell_settings(cell);
  EXPECT_TRUE(none.source.empty());
  const Pose T = some_T_base_world();
  RunOptions o;
  const StaticCellConfig a = run_static_config(cell, shipped_cell(), T, o, none);
  expect_same(a, run_static_config(cell, shipped_cell(), T, o, shipped));
  expect_same(run_tracking_config(cell, T, a, "rendezvous", 1.4, none),
              run_tracking_config(cell, T, a, "rendezvous", 1.4, shipped));
  expect_same(none.eye_in_hand, shipped.eye_in_hand);
  expect_same(run_recognizer_config(cell, T, none), run_recognizer_config(cell, T, shipped));
  expect_same(none.grasp_check, shipped.grasp_check);
  EXPECT_EQ(none.tracking.velocity_ratio, shipped.tracking.velocity_ratio);
}

// every leaf key path of a YAML map (a setting whose value is a map, `keys` has, is a leaf)
void leaves(const ConfigNode& n, const std::string& prefix, const std::vector<std::string>& keys,
            std::set<std::string>& out) {
  for (const auto& [key, child] : n.items()) {
    const std::string path = prefix + key;
    if (child.is_map() && std::find(keys.begin(), keys.end(), path) == keys.end())
      leaves(child, path + ".", keys, out);
    else
      out.insert(path);
  }
}

TEST(CellSettings, TheShippedFileHoldsEveryKey) {
  const model::CellConfig cell = model::load_cell_config(shipped_cell());
  std::set<std::string> in_file;
  const std::vector<std::string> keys = cell_settings_keys();
  leaves(ConfigNode::load_file(cell.tuning_file), "", keys, in_file);
  EXPECT_GT(keys.size(), 100u);
  for (const auto& k : keys) EXPECT_EQ(in_file.count(k), 1u) << k << " not in the shipped file";
  EXPECT_EQ(in_file.size(), keys.size());
}

CellSettings parse(const std::string& text) {
  return parse_cell_settings(ConfigNode::load_string(text, "tuning_test.yaml"));
}

// the ConfigError of loading `text` ("" when it loads)
std::string error_of(const std::string& text) {
  try {
    (void)parse(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(CellSettings, AKeyLeftOutKeepsItsDefaultAndAKeyGivenIsUsed) {
  const CellSettings s = parse(
      "static: {settle_s: 0.5}\n"
      "tracking: {window_start_before_sensor_m: 0.2, min_tool_height_above_pad_m: 0.02,"
      " belt_plane_correction: false}\n"
      "interception: {thesis: {strike_after_sensor_m: 0.05}}\n"
      "eye_in_hand: {updates: {min_updates: 4}, belt_edge: {votes: 80}}\n"
      "localization: {mode: centroid_median_depth}\n"
      "pick_place: {min_pad_contact: 0.6}\n"
      "grasp_check: {apply_revisions: false}\n");
  const CellSettings d;
  EXPECT_EQ(s.statics.settle_s, 0.5);
  EXPECT_EQ(s.statics.recovery_lift_m, d.statics.recovery_lift_m);
  EXPECT_FALSE(s.tracking.belt_plane_correction);
  EXPECT_EQ(s.tracking.hover_height_m, d.tracking.hover_height_m);
  EXPECT_EQ(s.eye_in_hand.policy.min_updates, 4);
  EXPECT_EQ(s.eye_in_hand.policy.min_interval_s, d.eye_in_hand.policy.min_interval_s);
  EXPECT_EQ(s.eye_in_hand.edge.votes, 80);
  EXPECT_EQ(s.tracking.localizer.mode, tracking::LocalizeMode::kCentroidMedianDepth);
  EXPECT_FALSE(s.grasp_check.apply_revisions);
  SequenceConfig seq;
  s.sequence.apply(seq);
  EXPECT_EQ(seq.min_pad_contact, 0.6);
  EXPECT_EQ(seq.max_grasp_raise_m, SequenceConfig{}.max_grasp_raise_m);

  // the geometry-derived values follow the file's offsets
  const model::CellConfig cell = model::load_cell_config(shipped_cell());
  RunOptions o;
  const StaticCellConfig sc = run_static_config(cell, shipped_cell(), Pose::Identity(), o, s);
  EXPECT_EQ(sc.settle_s, 0.5);
  const TrackingCellConfig tc = run_tracking_config(cell, Pose::Identity(), sc, "thesis", 0.0, s);
  EXPECT_DOUBLE_EQ(tc.belt.s_start, cell.conveyor.light_sensor_x_m - 0.2);
  EXPECT_DOUBLE_EQ(tc.min_tool_height_m, cell.gripper.pad_length_m / 2 + 0.02);
  EXPECT_DOUBLE_EQ(tc.thesis.strike_s_m, cell.conveyor.light_sensor_x_m + 0.05);
  EXPECT_FALSE(tc.belt_plane_correction);
}

TEST(CellSettings, ALimitMayBeOffAndTheVerifiedPosesAreAMapOfLists) {
  // the shipped file says `off` for eye to hand's thesis close check: no limit
  const CellSettings shipped = load_cell_settings_file(robot::data_path("cell_tuning.yaml"));
  EXPECT_TRUE(std::isinf(shipped.tracking.thesis.close_speed_tol_mps));
  EXPECT_TRUE(std::isinf(shipped.tracking.thesis.close_wait_s));
  EXPECT_TRUE(shipped.grasp_check.verified_poses.empty());
  const CellSettings s = parse(
      "interception: {thesis: {close_speed_tol_mps: 0.004, close_wait_s: off}}\n"
      "grasp_check: {verified_poses: {bracket: [0, 2], hexbar: []}}\n");
  EXPECT_EQ(s.tracking.thesis.close_speed_tol_mps, 0.004);
  EXPECT_TRUE(std::isinf(s.tracking.thesis.close_wait_s));
  ASSERT_EQ(s.grasp_check.verified_poses.size(), 2u);
  EXPECT_EQ(s.grasp_check.verified_poses[0].first, "bracket");
  EXPECT_EQ(s.grasp_check.verified_poses[0].second, (std::vector<int>{0, 2}));
  EXPECT_TRUE(s.grasp_check.verified_poses[1].second.empty());
  // `off` only where a limit may be off; a pose index out of range; not a list
  for (const auto& [text, field, what] :
       {std::tuple{"tracking: {step_s: off}", "tracking.step_s", "[0.001, 0.05] s"},
        std::tuple{"interception: {thesis: {close_wait_s: of}}", "interception.thesis.close_wait_s",
                   "[0, 5] s or off"},
        std::tuple{"interception: {thesis: {close_speed_tol_mps: 0.5}}",
                   "interception.thesis.close_speed_tol_mps", "[0.0001, 0.2] m/s or off"},
        std::tuple{"grasp_check: {verified_poses: {bracket: [-1]}}", "grasp_check.verified_poses",
                   "[0, 63]"},
        std::tuple{"grasp_check: {verified_poses: {bracket: 1}}", "grasp_check.verified_poses",
                   "list of stable poses"},
        std::tuple{"grasp_check: {verified_poses: [0]}", "grasp_check.verified_poses",
                   "map of part type"}}) {
    SCOPED_TRACE(text);
    const std::string e = error_of(text);
    ASSERT_FALSE(e.empty()) << "loaded";
    EXPECT_NE(e.find(field), std::string::npos) << e;
    EXPECT_NE(e.find(what), std::string::npos) << e;
  }
}

struct Wrong {
  const char* text;   // the tuning document
  const char* field;  // the key path the error must name
  const char* value;  // ... the value
  const char* range;  // ... and the allowed range
};

TEST(CellSettings, AWrongValueIsRefusedWithFileFieldValueAndRange) {
  const Wrong cases[] = {
      {"tracking: {hover_height_m: 0.5}", "tracking.hover_height_m", "0.5", "[0.01, 0.3] m"},
      {"recognition: {min_confidence: 1.5}", "recognition.min_confidence", "1.5", "[0, 1]"},
      {"kalman: {sigma_pos_m: nan}", "kalman.sigma_pos_m", "nan", "[1e-05, 0.1] m"},
      {"kalman: {sigma_pos_m: .nan}", "kalman.sigma_pos_m", ".nan", "[1e-05, 0.1] m"},
      {"tracking: {step_s: inf}", "tracking.step_s", "inf", "[0.001, 0.05] s"},
      {"tracking: {track_timeout_s: -1}", "tracking.track_timeout_s", "-1", "[1, 120] s"},
      {"static: {settle_s: -0.1}", "static.settle_s", "-0.1", "[0, 5] s"},
      {"part_queue: {max_coast_s: fast}", "part_queue.max_coast_s", "fast", "[0.1, 600] s"},
      {"static: {recognition_attempts: two}", "static.recognition_attempts", "two", "[1, 10]"},
      {"static: {grasp_attempts: 2.5}", "static.grasp_attempts", "2.5", "[1, 10]"},
      {"eye_in_hand: {updates: {min_updates: 0}}", "eye_in_hand.updates.min_updates", "0",
       "[1, 20]"},
      {"interception: {rendezvous: {bound_slack: 0.9}}", "interception.rendezvous.bound_slack",
       "0.9", "[1, 3]"},
      {"grasp_check: {max_yaw_correction_deg: 50}", "grasp_check.max_yaw_correction_deg", "50",
       "[0, 45] deg"},
      {"segmentation: {use_color: maybe}", "segmentation.use_color", "maybe", "true, false"},
      {"localization: {mode: centroid}", "localization.mode", "centroid",
       "top_surface, centroid_median_depth"},
      {"tracking: {velocity_ratio: 0.5}", "tracking.velocity_ratio", "0.5", "(1, 50]"},
      {"segmentation: {min_area_px: 500, max_area_px: 400}", "segmentation.max_area_px", "400",
       "min_area_px 500"},
  };
  for (const Wrong& w : cases) {
    SCOPED_TRACE(w.text);
    const std::string e = error_of(w.text);
    ASSERT_FALSE(e.empty()) << "loaded";
    EXPECT_NE(e.find("tuning_test.yaml"), std::string::npos) << e;
    EXPECT_NE(e.find(w.field), std::string::npos) << e;
    EXPECT_NE(e.find(w.value), std::string::npos) << e;
    EXPECT_NE(e.find(w.range), std::string::npos) << e;
  }
  // a list or a map where a value goes, and no value at all
  for (const char* text :
       {"tracking: {step_s: [0.005]}", "tracking: {step_s: {a: 1}}", "tracking: {step_s: }"}) {
    SCOPED_TRACE(text);
    const std::string e = error_of(text);
    EXPECT_NE(e.find("tracking.step_s"), std::string::npos) << e;
    EXPECT_NE(e.find("[0.001, 0.05] s"), std::string::npos) << e;
  }
}

TEST(CellSettings, AnUnknownKeyIsRefused) {
  for (const auto& [text, field] :
       {std::pair{"tracking: {hover_hieght_m: 0.06}", "tracking.hover_hieght_m"},
        std::pair{"trackng: {hover_height_m: 0.06}", "trackng"},
        std::pair{"eye_in_hand: {webcam: {roi: 1}}", "eye_in_hand.webcam.roi"},
        std::pair{"tracking: {belt: {s_start: 0}}", "tracking.belt"}}) {
    SCOPED_TRACE(text);
    const std::string e = error_of(text);
    EXPECT_NE(e.find(field), std::string::npos) << e;
    EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
    EXPECT_NE(e.find("tuning_test.yaml"), std::string::npos) << e;
  }
  // a section must be a map
  EXPECT_NE(error_of("kalman: 3").find("expected a map"), std::string::npos);
}

// a temporary folder with a copy of the shipped cell file naming `tuning_line`
struct TempCell {
  fs::path dir = fs::temp_directory_path() / ("tp_cell_settings_" + std::to_string(::getpid()));
  std::string cell_file;
  explicit TempCell(const std::string& tuning_line) {
    fs::create_directories(dir);
    std::ifstream in(shipped_cell());
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = text.find("tuning: cell_tuning.yaml");
    EXPECT_NE(at, std::string::npos);
    text.replace(at, std::string("tuning: cell_tuning.yaml").size(), tuning_line);
    cell_file = (dir / "cell.yaml").string();
    std::ofstream(cell_file) << text;
  }
  ~TempCell() { fs::remove_all(dir); }
};

TEST(CellSettings, TheCellFileNamesItsTuningFileAndAWrongValueThereNamesThatFile) {
  {
    TempCell t("tuning: no_such_tuning.yaml");
    try {
      (void)model::load_cell_config(t.cell_file);
      ADD_FAILURE() << "loaded";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("tuning"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("no_such_tuning.yaml"), std::string::npos) << e.what();
    }
  }
  const fs::path tuning = fs::temp_directory_path() /
                          ("tp_cell_settings_tuning_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(tuning) << "tracking:\n  close_time_s: 7\n";
  {
    TempCell t("tuning: " + tuning.string());  // an absolute path
    const model::CellConfig cell = model::load_cell_config(t.cell_file);
    EXPECT_EQ(cell.tuning_file, tuning.string());
    try {
      (void)load_cell_settings(cell);
      ADD_FAILURE() << "loaded";
    } catch (const ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(tuning.string()), std::string::npos) << m;
      EXPECT_NE(m.find("tracking.close_time_s"), std::string::npos) << m;
      EXPECT_NE(m.find("value 7 out of range [0.05, 3] s"), std::string::npos) << m;
    }
  }
  {
    TempCell t("");  // no tuning key: the defaults
    EXPECT_TRUE(model::load_cell_config(t.cell_file).tuning_file.empty());
  }
  fs::remove(tuning);
}

}  // namespace
}  // namespace trackpick::cell
