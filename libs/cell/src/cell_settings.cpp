#include "trackpick/cell/cell_settings.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

#include "trackpick/common/error.hpp"

namespace trackpick::cell {
namespace {

using DoubleRef = double& (*)(CellSettings&);
using IntRef = int& (*)(CellSettings&);
using BoolRef = bool& (*)(CellSettings&);
using ModeRef = tracking::LocalizeMode& (*)(CellSettings&);
using PosesRef = std::vector<std::pair<std::string, std::vector<int>>>& (*)(CellSettings&);

/// One key of the tuning file: its path, the allowed range (inclusive) and unit, and the setting.
struct Field {
  const char* path;
  double lo, hi;
  const char* unit;  ///< "" for a count or a ratio
  std::variant<DoubleRef, IntRef, BoolRef, ModeRef, PosesRef> ref;
  /// A number that may also be `off` (no limit: +infinity, the setting's own sentinel).
  bool off = false;
};

// a field: key path, range, unit, member of CellSettings
// clang-format off
#define TP_FIELD(path, lo, hi, unit, member) \
  Field{path, lo, hi, unit, +[](CellSettings& s) -> decltype(auto) { return (s.member); }}
// ... a number or `off`
#define TP_FIELD_OFF(path, lo, hi, unit, member) \
  Field{path, lo, hi, unit, +[](CellSettings& s) -> decltype(auto) { return (s.member); }, true}
// clang-format on

/// The largest stable-pose index a part type may list (grasp_check.verified_poses).
constexpr int kMaxStablePose = 63;

// The tuning file's keys, one table per section, in its order (data/cell_tuning.yaml comments
// each one).

// static cycle (StaticCellConfig)
std::vector<Field> static_fields() {
  return {
      TP_FIELD("static.settle_s", 0.0, 5.0, "s", statics.settle_s),
      TP_FIELD("static.recognition_attempts", 1, 10, "", statics.recognition_attempts),
      TP_FIELD("static.grasp_attempts", 1, 10, "", statics.grasp_attempts),
      TP_FIELD("static.pick_zone_radius_m", 0.01, 0.5, "m", statics.pick_zone_radius_m),
      TP_FIELD("static.arrival_timeout_s", 1.0, 3600.0, "s", statics.arrival_timeout_s),
      TP_FIELD("static.frame_timeout_s", 0.1, 10.0, "s", statics.frame_timeout_s),
      TP_FIELD("static.beam_clear_timeout_s", 1.0, 300.0, "s", statics.beam_clear_timeout_s),
      TP_FIELD("static.recovery_lift_m", 0.0, 0.3, "m", statics.recovery_lift_m),
      TP_FIELD("static.restart_on_way_back", 0, 1, "", statics.restart_on_way_back),
      TP_FIELD("static.default_belt_speed_mps", 0.01, 0.5, "m/s", default_belt_speed_mps),
  };
}

// the recognizer and its working area
std::vector<Field> recognition_fields() {
  return {
      TP_FIELD("recognition.side_margin_m", 0.0, 0.1, "m", recognition_side_margin_m),
      TP_FIELD("recognition.max_height_m", 0.05, 1.0, "m", recognition_max_height_m),
      TP_FIELD("recognition.stride", 1, 8, "px", recognizer.stride),
      TP_FIELD("recognition.plane_threshold_m", 0.001, 0.05, "m", recognizer.plane_threshold_m),
      TP_FIELD("recognition.plane_keep_above_m", 0.001, 0.05, "m", recognizer.plane_keep_above_m),
      TP_FIELD("recognition.cluster_tolerance_m", 0.001, 0.05, "m", recognizer.cluster_tolerance_m),
      TP_FIELD("recognition.min_cluster_points", 1, 1000000, "", recognizer.min_cluster_points),
      TP_FIELD("recognition.max_cluster_points", 1, 10000000, "", recognizer.max_cluster_points),
      TP_FIELD("recognition.k_views", 1, 50, "", recognizer.k_views),
      TP_FIELD("recognition.rolls_per_view", 1, 36, "", recognizer.rolls_per_view),
      TP_FIELD("recognition.icp_coarse_iterations", 1, 200, "", recognizer.icp_coarse_iterations),
      TP_FIELD("recognition.icp_fine_iterations", 1, 500, "", recognizer.icp_fine_iterations),
      TP_FIELD("recognition.icp_max_distance_m", 0.001, 0.2, "m", recognizer.icp_max_distance_m),
      TP_FIELD("recognition.inlier_distance_m", 0.0005, 0.05, "m", recognizer.inlier_distance_m),
      TP_FIELD("recognition.depth_tolerance_m", 0.0005, 0.05, "m", recognizer.depth_tolerance_m),
      TP_FIELD("recognition.min_confidence", 0.0, 1.0, "", recognizer.min_confidence),
      TP_FIELD("recognition.snap_to_stable_pose", 0, 1, "", recognizer.snap_to_stable_pose),
      TP_FIELD("recognition.belt_prior", 0, 1, "", recognizer.belt_prior),
      TP_FIELD("recognition.belt_yaw_seeds", 1, 360, "", recognizer.belt_yaw_seeds),
      TP_FIELD("recognition.belt_height_tolerance_m", 0.001, 0.05, "m",
               recognizer.belt_height_tolerance_m),
      TP_FIELD("recognition.voxel_m", 0.0005, 0.02, "m", recognizer.voxel_m),
      TP_FIELD("recognition.min_voxel_points", 1, 100000, "", recognizer.min_voxel_points),
      TP_FIELD("recognition.coarse_points", 10, 10000, "", recognizer.coarse_points),
      TP_FIELD("recognition.belt_refine", 1, 100, "", recognizer.belt_refine),
      TP_FIELD("recognition.fragment_on_surface", 0.0, 1.0, "", recognizer.fragment_on_surface),
      TP_FIELD("recognition.union_gap_m", 0.0, 0.2, "m", recognizer.union_gap_m),
  };
}

// pick-and-place sequence (SequenceConfig)
std::vector<Field> pick_place_fields() {
  return {
      TP_FIELD("pick_place.finger_clearance_m", 0.0, 0.02, "m", sequence.finger_clearance_m),
      TP_FIELD("pick_place.part_clearance_m", 0.0, 0.03, "m", sequence.part_clearance_m),
      TP_FIELD("pick_place.max_grasp_raise_m", 0.0, 0.05, "m", sequence.max_grasp_raise_m),
      TP_FIELD("pick_place.min_pad_contact", 0.1, 1.0, "", sequence.min_pad_contact),
      TP_FIELD("pick_place.motion_timeout_s", 1.0, 120.0, "s", sequence.motion_timeout_s),
      TP_FIELD("pick_place.gripper_timeout_s", 0.5, 30.0, "s", sequence.gripper_timeout_s),
      TP_FIELD("pick_place.line_limit_margin_deg", 0.0, 10.0, "deg",
               sequence.line_limit_margin_deg),
      TP_FIELD("pick_place.recovery_clearance_deg", 0.1, 10.0, "deg",
               sequence.recovery_clearance_deg),
      TP_FIELD("pick_place.grasp_raise_step_m", 0.0005, 0.02, "m", sequence.grasp_raise_step_m),
      TP_FIELD("pick_place.opening_step_m", 0.0005, 0.02, "m", sequence.opening_step_m),
      TP_FIELD("pick_place.finger_sweep_step_m", 0.0005, 0.02, "m", sequence.finger_sweep_step_m),
      TP_FIELD("pick_place.rail_check_samples", 1, 100, "", sequence.rail_check_samples),
      TP_FIELD("pick_place.path_check_samples", 4, 200, "", sequence.path_check_samples),
      TP_FIELD("pick_place.path_clearance_m", 0.0, 0.05, "m", sequence.path_clearance_m),
      TP_FIELD("pick_place.cap_velocity_only", 0, 1, "", sequence.cap_velocity_only),
      TP_FIELD("pick_place.pre_pick_joint_margin_deg", 0.0, 30.0, "deg",
               sequence.pre_pick_joint_margin_deg),
      TP_FIELD("pick_place.pre_pick_joint_move", 0, 1, "", sequence.pre_pick_joint_move),
      TP_FIELD("pick_place.open_while_moving", 0, 1, "", sequence.open_while_moving),
      TP_FIELD("pick_place.direct_to_pre_place", 0, 1, "", sequence.direct_to_pre_place),
      TP_FIELD("pick_place.moving_part_allowance_s", 0.0, 20.0, "s",
               sequence.moving_part_allowance_s),
      TP_FIELD("pick_place.quickest_place_yaw", 0, 1, "", sequence.quickest_place_yaw),
      TP_FIELD("pick_place.narrow_place_open", 0, 1, "", sequence.narrow_place_open),
      TP_FIELD("pick_place.narrow_pre_grasp", 0, 1, "", sequence.narrow_pre_grasp),
  };
}

// tracking cycle (TrackingCellConfig)
std::vector<Field> tracking_fields() {
  return {
      TP_FIELD("tracking.velocity_ratio", 0.0, 50.0, "", tracking.velocity_ratio),
      TP_FIELD("tracking.tool_speed_mps", 0.05, 2.0, "m/s", tracking.rendezvous.limits.v_max_mps),
      TP_FIELD("tracking.tool_acceleration_mps2", 0.1, 10.0, "m/s^2",
               tracking.rendezvous.limits.a_max_mps2),
      TP_FIELD("tracking.window_start_before_sensor_m", 0.0, 0.5, "m",
               window_start_before_sensor_m),
      TP_FIELD("tracking.window_end_before_belt_end_m", 0.0, 0.5, "m",
               window_end_before_belt_end_m),
      TP_FIELD("tracking.hover_height_m", 0.01, 0.3, "m", tracking.hover_height_m),
      TP_FIELD("tracking.lift_height_m", 0.01, 0.3, "m", tracking.lift_height_m),
      TP_FIELD("tracking.hover_clearance_m", 0.0, 0.05, "m", tracking.hover_clearance_m),
      TP_FIELD("tracking.close_time_s", 0.05, 3.0, "s", tracking.close_time_s),
      TP_FIELD("tracking.min_tool_height_above_pad_m", 0.0, 0.1, "m", min_tool_height_above_pad_m),
      TP_FIELD("tracking.reach_step_m", 0.001, 0.05, "m", tracking.reach_step_m),
      TP_FIELD("tracking.rendezvous_lead_s", 0.0, 2.0, "s", tracking.rendezvous_lead_s),
      TP_FIELD("tracking.track_span_m", 0.05, 1.0, "m", tracking.track_span_m),
      TP_FIELD("tracking.track_joint_speed_share", 0.05, 1.0, "", tracking.track_joint_speed_share),
      TP_FIELD("tracking.track_timeout_s", 1.0, 120.0, "s", tracking.track_timeout_s),
      TP_FIELD("tracking.step_s", 0.001, 0.05, "s", tracking.step_s),
      TP_FIELD("tracking.encoder_window_s", 0.01, 1.0, "s", tracking.encoder_window_s),
      TP_FIELD("tracking.reference_settle_s", 0.0, 2.0, "s", tracking.reference_settle_s),
      TP_FIELD("tracking.belt_plane_correction", 0, 1, "", tracking.belt_plane_correction),
      TP_FIELD("tracking.occlusion_radius_m", 0.0, 0.3, "m", tracking.occlusion_radius_m),
      TP_FIELD("tracking.motion_timeout_s", 1.0, 120.0, "s", tracking.motion_timeout_s),
      TP_FIELD("tracking.gripper_timeout_s", 0.5, 30.0, "s", tracking.gripper_timeout_s),
      TP_FIELD("tracking.retreat_timeout_s", 0.1, 30.0, "s", tracking.retreat_timeout_s),
      TP_FIELD("tracking.brake_wait_s", 0.1, 30.0, "s", tracking.brake_wait_s),
      TP_FIELD("tracking.stop_wait_s", 0.1, 30.0, "s", tracking.stop_wait_s),
      TP_FIELD("tracking.locate_period_s", 0.001, 0.1, "s", tracking.locate_period_s),
      TP_FIELD("tracking.edge_margin_m", 0.0, 0.2, "m", tracking.edge_margin_m),
      TP_FIELD("tracking.unknown_part_length_m", 0.01, 1.0, "m", tracking.unknown_part_length_m),
      TP_FIELD("tracking.relook_nudge_m", 0.0, 0.3, "m", tracking.relook_nudge_m),
      TP_FIELD("tracking.locate_radius_m", 0.005, 0.5, "m", tracking.locate_radius_m),
      TP_FIELD("tracking.continuous.look_after_m", 0.0, 0.5, "m", tracking.continuous.look_after_m),
      TP_FIELD("tracking.continuous.relook_after_m", 0.005, 0.3, "m",
               tracking.continuous.relook_after_m),
      TP_FIELD("tracking.continuous.look_attempts", 1, 10, "", tracking.continuous.look_attempts),
      TP_FIELD("tracking.continuous.reach_time_s", 0.0, 10.0, "s",
               tracking.continuous.reach_time_s),
      TP_FIELD("tracking.continuous.ready_after_sensor_m", -0.3, 0.6, "m",
               tracking.continuous.ready_after_sensor_m),
      TP_FIELD("tracking.continuous.meet_after_sensor_m", -0.3, 0.8, "m",
               tracking.continuous.meet_after_sensor_m),
      TP_FIELD("tracking.continuous.ready_lateral_m", -0.6, 0.6, "m",
               tracking.continuous.ready_lateral_m),
      TP_FIELD("tracking.continuous.ready_height_m", 0.03, 0.4, "m",
               tracking.continuous.ready_height_m),
      TP_FIELD("tracking.continuous.skip_initial_after_place", 0, 1, "",
               tracking.continuous.skip_initial_after_place),
  };
}

// interception strategies (ThesisParams, RendezvousParams)
std::vector<Field> interception_fields() {
  return {
      TP_FIELD("interception.thesis.strike_after_sensor_m", -0.5, 0.5, "m", strike_after_sensor_m),
      TP_FIELD("interception.thesis.v_arm_mps", 0.05, 2.0, "m/s", tracking.thesis.v_arm_mps),
      TP_FIELD("interception.thesis.arrive_tol_m", 0.001, 0.05, "m", tracking.thesis.arrive_tol_m),
      TP_FIELD("interception.thesis.capture_tol_m", 0.001, 0.05, "m",
               tracking.thesis.capture_tol_m),
      TP_FIELD("interception.thesis.close_tol_m", 0.0005, 0.02, "m", tracking.thesis.close_tol_m),
      TP_FIELD("interception.thesis.exit_margin_m", 0.0, 0.3, "m", tracking.thesis.exit_margin_m),
      TP_FIELD("interception.thesis.retreat_height_m", 0.02, 0.4, "m",
               tracking.thesis.retreat_height_m),
      TP_FIELD_OFF("interception.thesis.close_speed_tol_mps", 1e-4, 0.2, "m/s",
                   tracking.thesis.close_speed_tol_mps),
      TP_FIELD_OFF("interception.thesis.close_wait_s", 0.0, 5.0, "s", tracking.thesis.close_wait_s),
      TP_FIELD("interception.rendezvous.retreat_height_m", 0.02, 0.4, "m",
               tracking.rendezvous.retreat_height_m),
      TP_FIELD("interception.rendezvous.hover_pos_tol_m", 0.001, 0.05, "m",
               tracking.rendezvous.hover_pos_tol_m),
      TP_FIELD("interception.rendezvous.hover_vel_tol_mps", 0.001, 0.2, "m/s",
               tracking.rendezvous.hover_vel_tol_mps),
      TP_FIELD("interception.rendezvous.pos_tol_m", 0.0005, 0.02, "m",
               tracking.rendezvous.pos_tol_m),
      TP_FIELD("interception.rendezvous.vel_tol_mps", 0.001, 0.1, "m/s",
               tracking.rendezvous.vel_tol_mps),
      TP_FIELD("interception.rendezvous.lift_blend_s", 0.0, 3.0, "s",
               tracking.rendezvous.lift_blend_s),
      TP_FIELD("interception.rendezvous.exit_margin_m", 0.0, 0.3, "m",
               tracking.rendezvous.exit_margin_m),
      TP_FIELD("interception.rendezvous.bound_slack", 1.0, 3.0, "",
               tracking.rendezvous.bound_slack),
  };
}

// eye in hand (EyeInHandConfig)
std::vector<Field> eye_in_hand_fields() {
  return {
      TP_FIELD("eye_in_hand.roi_margin_px", 0.0, 200.0, "px", eye_in_hand.roi_margin_px),
      TP_FIELD("eye_in_hand.sigma_webcam_m", 1e-4, 0.05, "m", eye_in_hand.sigma_webcam_m),
      TP_FIELD("eye_in_hand.blob_area_ratio", 0.05, 1.0, "", eye_in_hand.blob_area_ratio),
      TP_FIELD("eye_in_hand.sigma_recognized_m", 1e-4, 0.1, "m", eye_in_hand.sigma_recognized_m),
      TP_FIELD("eye_in_hand.sigma_v_lateral_mps", 1e-6, 0.1, "m/s",
               eye_in_hand.sigma_v_lateral_mps),
      TP_FIELD("eye_in_hand.max_yaw_correction_deg", 0.1, 20.0, "deg",
               eye_in_hand.max_yaw_correction_deg),
      TP_FIELD("eye_in_hand.view_border_px", 0.0, 200.0, "px", eye_in_hand.view_border_px),
      TP_FIELD("eye_in_hand.view_tol_m", 0.001, 0.2, "m", eye_in_hand.view_tol_m),
      TP_FIELD("eye_in_hand.grasp_slack_s", 0.0, 3.0, "s", eye_in_hand.grasp_slack_s),
      TP_FIELD("eye_in_hand.follow_joint_margin_rad", 0.0, 0.5, "rad",
               eye_in_hand.follow_joint_margin_rad),
      TP_FIELD("eye_in_hand.finger_clearance_m", 0.0, 0.05, "m", eye_in_hand.finger_clearance_m),
      TP_FIELD("eye_in_hand.min_follow_height_m", 0.005, 0.3, "m", eye_in_hand.min_follow_height_m),
      TP_FIELD("eye_in_hand.track_joint_margin_rad", 0.0, 0.5, "rad",
               eye_in_hand.track_joint_margin_rad),
      TP_FIELD("eye_in_hand.follow_lead_m", 0.0, 0.1, "m", eye_in_hand.follow_lead_m),
      TP_FIELD("eye_in_hand.takeover_lead_s", 0.0, 1.0, "s", eye_in_hand.takeover_lead_s),
      TP_FIELD("eye_in_hand.descend_pos_tol_m", 0.0005, 0.05, "m", eye_in_hand.descend_pos_tol_m),
      TP_FIELD("eye_in_hand.close_speed_tol_mps", 1e-4, 0.2, "m/s",
               eye_in_hand.close_speed_tol_mps),
      TP_FIELD("eye_in_hand.close_wait_s", 0.0, 5.0, "s", eye_in_hand.close_wait_s),
      TP_FIELD("eye_in_hand.bound_slack", 0.5, 3.0, "", eye_in_hand.bound_slack),
      TP_FIELD("eye_in_hand.tail_margin_m", 0.0, 0.2, "m", eye_in_hand.tail_margin_m),
      TP_FIELD("eye_in_hand.belt_startup_s", 0.0, 5.0, "s", eye_in_hand.belt_startup_s),
      TP_FIELD("eye_in_hand.view_share_step", 0.01, 1.0, "", eye_in_hand.view_share_step),
      TP_FIELD("eye_in_hand.follow_height_step_m", 0.001, 0.05, "m",
               eye_in_hand.follow_height_step_m),
      TP_FIELD("eye_in_hand.follow_height_round_m", 0.0005, 0.05, "m",
               eye_in_hand.follow_height_round_m),
      TP_FIELD("eye_in_hand.descent_height_step_m", 0.001, 0.05, "m",
               eye_in_hand.descent_height_step_m),
      TP_FIELD("eye_in_hand.follow_track_step_m", 0.002, 0.1, "m", eye_in_hand.follow_track_step_m),
      TP_FIELD("eye_in_hand.follow_jump_max_rad", 0.01, 1.5, "rad",
               eye_in_hand.follow_jump_max_rad),
      TP_FIELD("eye_in_hand.relead_tol_m", 0.0001, 0.05, "m", eye_in_hand.relead_tol_m),
      TP_FIELD("eye_in_hand.arrive_tol_m", 0.0005, 0.05, "m", eye_in_hand.arrive_tol_m),
      TP_FIELD("eye_in_hand.frame_tool_match_s", 0.001, 0.5, "s", eye_in_hand.frame_tool_match_s),
      TP_FIELD("eye_in_hand.updates.min_updates", 1, 20, "", eye_in_hand.policy.min_updates),
      TP_FIELD("eye_in_hand.updates.min_interval_s", 0.0, 1.0, "s",
               eye_in_hand.policy.min_interval_s),
      TP_FIELD("eye_in_hand.updates.max_jump_m", 0.001, 0.2, "m", eye_in_hand.policy.max_jump_m),
      TP_FIELD("eye_in_hand.webcam.color_threshold", 1.0, 255.0, "",
               eye_in_hand.webcam.color_threshold),
      TP_FIELD("eye_in_hand.webcam.border_px", 1, 50, "px", eye_in_hand.webcam.border_px),
      TP_FIELD("eye_in_hand.webcam.open_kernel_px", 0, 31, "px", eye_in_hand.webcam.open_kernel_px),
      TP_FIELD("eye_in_hand.webcam.close_kernel_px", 0, 31, "px",
               eye_in_hand.webcam.close_kernel_px),
      TP_FIELD("eye_in_hand.webcam.min_area_px", 1.0, 1e6, "px^2", eye_in_hand.webcam.min_area_px),
      TP_FIELD("eye_in_hand.webcam.max_area_px", 1.0, 1e7, "px^2", eye_in_hand.webcam.max_area_px),
      TP_FIELD("eye_in_hand.belt_edge.upper_fraction", 0.05, 1.0, "",
               eye_in_hand.edge.upper_fraction),
      TP_FIELD("eye_in_hand.belt_edge.blur_sigma_px", 0.0, 10.0, "px",
               eye_in_hand.edge.blur_sigma_px),
      TP_FIELD("eye_in_hand.belt_edge.canny_low", 1.0, 1000.0, "", eye_in_hand.edge.canny_low),
      TP_FIELD("eye_in_hand.belt_edge.canny_high", 1.0, 1000.0, "", eye_in_hand.edge.canny_high),
      TP_FIELD("eye_in_hand.belt_edge.rho_px", 0.1, 10.0, "px", eye_in_hand.edge.rho_px),
      TP_FIELD("eye_in_hand.belt_edge.theta_deg", 0.05, 10.0, "deg", eye_in_hand.edge.theta_deg),
      TP_FIELD("eye_in_hand.belt_edge.votes", 1, 10000, "", eye_in_hand.edge.votes),
      TP_FIELD("eye_in_hand.belt_edge.max_deviation_rad", 0.01, 1.5708, "rad",
               eye_in_hand.edge.max_deviation_rad),
      TP_FIELD("eye_in_hand.belt_edge.refine_band_px", 0.1, 20.0, "px",
               eye_in_hand.edge.refine_band_px),
      TP_FIELD("eye_in_hand.belt_edge.min_inliers", 1, 10000, "", eye_in_hand.edge.min_inliers),
  };
}

// belt Kalman filter (KalmanParams)
std::vector<Field> kalman_fields() {
  return {
      TP_FIELD("kalman.q_along", 0.0, 1.0, "m^2/s^3", tracking.kalman.q_along),
      TP_FIELD("kalman.q_lateral", 0.0, 1.0, "m^2/s^3", tracking.kalman.q_lateral),
      TP_FIELD("kalman.sigma_pos_m", 1e-5, 0.1, "m", tracking.kalman.sigma_pos_m),
      TP_FIELD("kalman.sigma_encoder_mps", 1e-5, 0.1, "m/s", tracking.kalman.sigma_encoder_mps),
      TP_FIELD("kalman.sigma_p0_m", 1e-5, 1.0, "m", tracking.kalman.sigma_p0_m),
      TP_FIELD("kalman.sigma_v0_mps", 1e-5, 1.0, "m/s", tracking.kalman.sigma_v0_mps),
      TP_FIELD("kalman.sigma_v0_lateral_mps", 1e-6, 1.0, "m/s",
               tracking.kalman.sigma_v0_lateral_mps),
      TP_FIELD("kalman.gate_chi2", 1.0, 1000.0, "", tracking.kalman.gate_chi2),
      TP_FIELD("kalman.gate_chi2_encoder", 0.0, 1000.0, "", tracking.kalman.gate_chi2_encoder),
      TP_FIELD("kalman.max_lag_s", 0.01, 5.0, "s", tracking.kalman.max_lag_s),
      TP_FIELD("kalman.maneuver_nis", 1.0, 1000.0, "", tracking.kalman.maneuver_nis),
      TP_FIELD("kalman.nis_alpha", 0.01, 1.0, "", tracking.kalman.nis_alpha),
      TP_FIELD("kalman.reacquire_after", 1, 100, "", tracking.kalman.reacquire_after),
      TP_FIELD("kalman.maneuver_sigma_v_mps", 0.0, 1.0, "m/s",
               tracking.kalman.maneuver_sigma_v_mps),
  };
}

// Kinect segmentation (SegmenterParams) and localization (LocalizerParams)
std::vector<Field> kinect_fields() {
  return {
      TP_FIELD("segmentation.reference_frames", 1, 100, "", tracking.segmenter.reference_frames),
      TP_FIELD("segmentation.use_color", 0, 1, "", tracking.segmenter.use_color),
      TP_FIELD("segmentation.use_depth", 0, 1, "", tracking.segmenter.use_depth),
      TP_FIELD("segmentation.color_threshold", 1.0, 255.0, "", tracking.segmenter.color_threshold),
      TP_FIELD("segmentation.depth_threshold_m", 0.001, 0.1, "m",
               tracking.segmenter.depth_threshold_m),
      TP_FIELD("segmentation.open_kernel_px", 0, 31, "px", tracking.segmenter.open_kernel_px),
      TP_FIELD("segmentation.close_kernel_px", 0, 31, "px", tracking.segmenter.close_kernel_px),
      TP_FIELD("segmentation.min_area_px", 1.0, 1e6, "px^2", tracking.segmenter.min_area_px),
      TP_FIELD("segmentation.max_area_px", 1.0, 1e7, "px^2", tracking.segmenter.max_area_px),
      TP_FIELD("segmentation.max_blobs", 1, 255, "", tracking.segmenter.max_blobs),
      TP_FIELD("localization.mode", 0, 1, "", tracking.localizer.mode),
      TP_FIELD("localization.tracker_height_m", 0.02, 1.0, "m",
               tracking.localizer.tracker_height_m),
      TP_FIELD("localization.top_band_m", 0.0005, 0.05, "m", tracking.localizer.top_band_m),
      TP_FIELD("localization.top_quantile", 0.5, 1.0, "", tracking.localizer.top_quantile),
      TP_FIELD("localization.min_valid_px", 1, 100000, "", tracking.localizer.min_valid_px),
      TP_FIELD("localization.min_depth_m", 0.1, 2.0, "m", tracking.localizer.min_depth_m),
      TP_FIELD("localization.max_depth_m", 0.5, 10.0, "m", tracking.localizer.max_depth_m),
      TP_FIELD("localization.min_area_m2", 1e-6, 0.1, "m^2", tracking.localizer.min_area_m2),
      TP_FIELD("localization.max_area_m2", 1e-4, 1.0, "m^2", tracking.localizer.max_area_m2),
  };
}

// part queue (QueueParams) and grasp check (GraspCheckConfig)
std::vector<Field> queue_and_check_fields() {
  return {
      TP_FIELD("part_queue.duplicate_radius_m", 0.001, 0.3, "m", tracking.queue.duplicate_radius_m),
      TP_FIELD("part_queue.gate_radius_m", 0.001, 0.3, "m", tracking.queue.gate_radius_m),
      TP_FIELD("part_queue.max_coast_s", 0.1, 600.0, "s", tracking.queue.max_coast_s),
      TP_FIELD("part_queue.sensor_lateral_sigma_m", 0.001, 0.5, "m",
               tracking.queue.sensor_lateral_sigma_m),
      TP_FIELD("grasp_check.frame_timeout_s", 0.1, 10.0, "s", grasp_check.frame_timeout_s),
      TP_FIELD("grasp_check.settle_s", 0.0, 5.0, "s", grasp_check.settle_s),
      TP_FIELD("grasp_check.max_yaw_correction_deg", 0.0, 45.0, "deg",
               grasp_check.max_yaw_correction_deg),
      TP_FIELD("grasp_check.apply_revisions", 0, 1, "", grasp_check.apply_revisions),
      TP_FIELD("grasp_check.verified_poses", 0, kMaxStablePose, "", grasp_check.verified_poses),
  };
}

const std::vector<Field>& fields() {
  static const std::vector<Field> table = [] {
    std::vector<Field> t;
    for (auto section : {static_fields, recognition_fields, pick_place_fields, tracking_fields,
                         interception_fields, eye_in_hand_fields, kalman_fields, kinect_fields,
                         queue_and_check_fields}) {
      const std::vector<Field> more = section();
      t.insert(t.end(), more.begin(), more.end());
    }
    return t;
  }();
  return table;
}
#undef TP_FIELD
#undef TP_FIELD_OFF

std::string range_text(const Field& f) {
  return fmt::format("[{}, {}]{}{}", f.lo, f.hi, *f.unit ? " " : "", f.unit);
}

// the scalar text of `n`, or a ConfigError naming what was expected
std::string scalar(const ConfigNode& n, const std::string& expected) {
  if (n.yaml().IsNull()) n.fail("no value (expected " + expected + ")");
  if (!n.yaml().IsScalar()) n.fail("expected " + expected + ", got a list or a map");
  return n.yaml().Scalar();
}

double read_double(const ConfigNode& n, const Field& f) {
  const std::string range = range_text(f) + (f.off ? " or off" : "");
  const std::string s = scalar(n, "a number in " + range);
  if (f.off && s == "off") return std::numeric_limits<double>::infinity();
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE)
    n.fail(fmt::format("value '{}' is not a number (allowed: {})", s, range));
  if (!std::isfinite(v) || v < f.lo || v > f.hi)
    n.fail(fmt::format("value {} out of range {}", s, range));
  return v;
}

int read_int(const ConfigNode& n, const Field& f) {
  const std::string range = range_text(f);
  const std::string s = scalar(n, "an integer in " + range);
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE)
    n.fail(fmt::format("value '{}' is not an integer (allowed: {})", s, range));
  if (static_cast<double>(v) < f.lo || static_cast<double>(v) > f.hi)
    n.fail(fmt::format("value {} out of range {}", s, range));
  return static_cast<int>(v);
}

bool read_bool(const ConfigNode& n) {
  const std::string s = scalar(n, "true or false");
  if (s == "true") return true;
  if (s == "false") return false;
  n.fail(fmt::format("value '{}' is not true or false (allowed: true, false)", s));
}

tracking::LocalizeMode read_mode(const ConfigNode& n) {
  const std::string s = scalar(n, "top_surface or centroid_median_depth");
  if (s == "top_surface") return tracking::LocalizeMode::kTopSurface;
  if (s == "centroid_median_depth") return tracking::LocalizeMode::kCentroidMedianDepth;
  n.fail(fmt::format("value '{}' is not one of: top_surface, centroid_median_depth", s));
}

// a map of part type → the stable poses listed (`{}`: none listed)
std::vector<std::pair<std::string, std::vector<int>>> read_poses(const ConfigNode& n,
                                                                 const Field& f) {
  if (!n.is_map()) n.fail("expected a map of part type to a list of stable poses (or {})");
  std::vector<std::pair<std::string, std::vector<int>>> out;
  for (const auto& [type, list] : n.items()) {
    if (!list.is_sequence()) list.fail("expected a list of stable poses, e.g. [0, 1]");
    std::vector<int> poses;
    for (const ConfigNode& e : list.elements()) poses.push_back(read_int(e, f));
    out.emplace_back(type, std::move(poses));
  }
  return out;
}

void read_field(const ConfigNode& n, const Field& f, CellSettings& s) {
  std::visit(
      [&](auto ref) {
        using Ref = decltype(ref);
        if constexpr (std::is_same_v<Ref, DoubleRef>)
          ref(s) = read_double(n, f);
        else if constexpr (std::is_same_v<Ref, IntRef>)
          ref(s) = read_int(n, f);
        else if constexpr (std::is_same_v<Ref, BoolRef>)
          ref(s) = read_bool(n);
        else if constexpr (std::is_same_v<Ref, PosesRef>)
          ref(s) = read_poses(n, f);
        else
          ref(s) = read_mode(n);
      },
      f.ref);
}

const Field* leaf(const std::string& path) {
  for (const Field& f : fields())
    if (path == f.path) return &f;
  return nullptr;
}

// the keys a map at `prefix` ("" or "a.b.") may hold, in the file's order
std::vector<std::string> children(const std::string& prefix) {
  std::vector<std::string> out;
  for (const Field& f : fields()) {
    const std::string p = f.path;
    if (p.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = p.substr(prefix.size());
    const std::string key = rest.substr(0, rest.find('.'));
    bool seen = false;
    for (const auto& k : out) seen = seen || k == key;
    if (!seen) out.push_back(key);
  }
  return out;
}

void read_map(const ConfigNode& n, const std::string& prefix, CellSettings& s) {
  const std::vector<std::string> allowed = children(prefix);
  for (const auto& [key, child] : n.items()) {
    bool ok = false;
    for (const auto& a : allowed) ok = ok || a == key;
    if (!ok) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      child.fail("unknown key (allowed: " + list + ")");
    }
    const std::string path = prefix + key;
    if (const Field* f = leaf(path)) {
      read_field(child, *f, s);
    } else {
      if (!child.is_map()) child.fail("expected a map (a section of the tuning file)");
      read_map(child, path + ".", s);
    }
  }
}

// cross-field checks: each names the later field of the pair
void check(const ConfigNode& root, const CellSettings& s) {
  auto fail = [&](const std::string& path, const std::string& message) -> void {
    throw ConfigError(root.file(), path, message);
  };
  const double r = s.tracking.velocity_ratio;
  if (!(r == 0 || r > 1))
    fail("tracking.velocity_ratio",
         fmt::format("value {} not allowed: 0 (no cap) or in (1, 50] (the arm must outrun the "
                     "belt)",
                     r));
  if (!(s.tracking.segmenter.use_color || s.tracking.segmenter.use_depth))
    fail("segmentation.use_depth", "use_color and use_depth are both false (one must be on)");
  if (!(s.tracking.segmenter.min_area_px < s.tracking.segmenter.max_area_px))
    fail("segmentation.max_area_px",
         fmt::format("value {} must exceed min_area_px {} px^2", s.tracking.segmenter.max_area_px,
                     s.tracking.segmenter.min_area_px));
  if (!(s.eye_in_hand.webcam.min_area_px < s.eye_in_hand.webcam.max_area_px))
    fail("eye_in_hand.webcam.max_area_px",
         fmt::format("value {} must exceed min_area_px {} px^2", s.eye_in_hand.webcam.max_area_px,
                     s.eye_in_hand.webcam.min_area_px));
  if (!(s.eye_in_hand.edge.canny_low < s.eye_in_hand.edge.canny_high))
    fail("eye_in_hand.belt_edge.canny_high",
         fmt::format("value {} must exceed canny_low {}", s.eye_in_hand.edge.canny_high,
                     s.eye_in_hand.edge.canny_low));
  if (!(s.tracking.localizer.min_depth_m < s.tracking.localizer.max_depth_m))
    fail("localization.max_depth_m",
         fmt::format("value {} must exceed min_depth_m {} m", s.tracking.localizer.max_depth_m,
                     s.tracking.localizer.min_depth_m));
  if (!(s.tracking.localizer.min_area_m2 < s.tracking.localizer.max_area_m2))
    fail("localization.max_area_m2",
         fmt::format("value {} must exceed min_area_m2 {} m^2", s.tracking.localizer.max_area_m2,
                     s.tracking.localizer.min_area_m2));
}

}  // namespace

void SequenceTuning::apply(SequenceConfig& c) const noexcept {
  c.finger_clearance_m = finger_clearance_m;
  c.part_clearance_m = part_clearance_m;
  c.max_grasp_raise_m = max_grasp_raise_m;
  c.min_pad_contact = min_pad_contact;
  c.motion_timeout_s = motion_timeout_s;
  c.gripper_timeout_s = gripper_timeout_s;
  c.line_limit_margin_deg = line_limit_margin_deg;
  c.recovery_clearance_deg = recovery_clearance_deg;
  c.grasp_raise_step_m = grasp_raise_step_m;
  c.opening_step_m = opening_step_m;
  c.finger_sweep_step_m = finger_sweep_step_m;
  c.rail_check_samples = rail_check_samples;
  c.path_check_samples = path_check_samples;
  c.path_clearance_m = path_clearance_m;
  c.cap_velocity_only = cap_velocity_only;
  c.pre_pick_joint_margin_deg = pre_pick_joint_margin_deg;
  c.pre_pick_joint_move = pre_pick_joint_move;
  c.open_while_moving = open_while_moving;
  c.direct_to_pre_place = direct_to_pre_place;
  c.moving_part_allowance_s = moving_part_allowance_s;
  c.quickest_place_yaw = quickest_place_yaw;
  c.narrow_place_open = narrow_place_open;
  c.narrow_pre_grasp = narrow_pre_grasp;
}

CellSettings::CellSettings() {
  // the cell's own choices over the structs' defaults
  tracking.velocity_ratio = 1.4;          // the thesis's working limit (§7.2), the tested cap
  tracking.belt_plane_correction = true;  // the Kinect levelled from the empty belt's plane
  // the encoder carries the estimate while the hand hides the part: no "lost" for coasting on it
  tracking.queue.max_coast_s = 30.0;
}

CellSettings parse_cell_settings(const ConfigNode& root) {
  CellSettings s;
  s.source = root.file();
  if (!root.is_map()) root.fail("expected a map of the tuning sections");
  read_map(root, "", s);
  check(root, s);
  return s;
}

CellSettings load_cell_settings_file(const std::string& tuning_file) {
  return parse_cell_settings(ConfigNode::load_file(tuning_file));
}

CellSettings load_cell_settings(const model::CellConfig& cell) {
  if (cell.tuning_file.empty()) return CellSettings();
  return load_cell_settings_file(cell.tuning_file);
}

std::vector<std::string> cell_settings_keys() {
  std::vector<std::string> out;
  for (const Field& f : fields()) out.emplace_back(f.path);
  return out;
}

}  // namespace trackpick::cell
