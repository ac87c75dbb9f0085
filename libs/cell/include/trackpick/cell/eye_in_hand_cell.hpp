#pragma once
/// @file Dynamic fetching, eye in hand (thesis §6.3, Fig. 7.8): the part is recognized at the
/// light sensor with the belt stopped once (type, pose, grasp: the static cell's look, as in the
/// eye-to-hand cell), then the belt moves on and the arm goes over the part (no pre-pick pose)
/// and tracks it with the 640×480 wrist webcam:
///
/// - the move overhead: a joint move at the full tool speed (table 4-1) to the follow pose over
///   where the part will be when the arm arrives (the lead from the move's planned duration), a
///   little downstream of it; the follow pose directly over the grasp where the whole part stays
///   in the image (else shifted towards centring it); of the wrist configurations the quickest
///   to reach that keeps joint 6 inside its limit by a margin (the follow height lowered where
///   needed), its IK followed along the belt to the end of the grasp before the arm moves (no
///   joint near a limit, no jump), the joint path above the belt (else a straight line);
/// - segmentation of the part against the belt in a region of interest around where the part's
///   mesh projects (§2.2), its position from the blob centroid on the plane of its top surface
///   through T_base_flange·T_flange_webcam (the flange pose at the frame's capture time), fused
///   into a belt Kalman filter started at the recognized position and carried by the encoder
///   (the blob's point on the part from the mesh's silhouette at the predicted pose); at least
///   three tracking updates (EyeInHandPolicy, "three times on tracking") before the descent; a
///   part whose window is too short for them is let pass before the arm moves;
/// - moving calibration (§6.3.1): the Hough conveyor edge in the upper image gives the belt
///   direction; its yaw against the belt direction of the cell file is the calibration rotation
///   R_c (the mean of the edges seen), applied to the grasp while the arm follows (the gripper's
///   yaw follows the belt) and in the descent;
/// - pose modification (§6.3.2): the commanded grasp P(t+1) = R_c·R_t·P(t) + ΔP with the aim-off
///   ΔP = V_c·Δt from the filter's last update (webcam position or encoder speed) to the
///   command time (tracking::next_command), on the grasp revised by the revision database;
/// - the descent, close and lift through the rendezvous planner and the TrackTarget skill, the
///   gripper closed beside it (as the eye-to-hand cell); the belt stops, the grasp check looks at
///   the held part (it records the revision, the offset and R_c of this grasp relative to the
///   taught one, in the revision database per type and stable pose, §6.3.2), then the place.
///
/// While tracking the tool speed is capped at TrackingCellConfig::velocity_ratio × the belt speed
/// (when set). A part that reaches the end of its reachable window before three updates and the
/// grasp is released as missed (the arm retreats straight up to the follow height: never above
/// the arm's tool-down reach over the belt, where the planner's default retreat drove joint 6
/// past its limit).
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "trackpick/cell/tracking_cell.hpp"
#include "trackpick/tracking/belt_edge.hpp"
#include "trackpick/tracking/webcam_tracker.hpp"

namespace trackpick::cell {

/// Eye-in-hand settings (assumed values, reason given).
struct EyeInHandConfig {
  tracking::WebcamParams webcam;  ///< roi is set per frame from the part's projected mesh
  /// three updates at least, one per fresh webcam frame (30 Hz: 0.03 s apart at the least)
  tracking::EyeInHandPolicyParams policy{3, 0.03, 0.03};
  tracking::BeltEdgeParams edge;
  double roi_margin_px = 12;      ///< around the projected part [px]; assumed: 1 cm at 0.2 m
  double sigma_webcam_m = 0.002;  ///< webcam position noise fed to the filter [m]; assumed
  double blob_area_ratio = 0.5;   ///< a webcam blob is a measurement when its area is within this
                                  ///< ratio (and its inverse) of the part's projected silhouette;
                                  ///< assumed
  double sigma_recognized_m = 0.015;  ///< std of the recognized position the filter starts from
                                      ///< [m]; assumed: the Kinect's look with issue #8's 5 mm /
                                      ///< 1° extrinsic error (webcam innovations up to 21 mm on
                                      ///< seed 1; 3 mm gated them, then a maneuver reset threw the
                                      ///< offset into the speed)
  double sigma_v_lateral_mps = 1e-4;  ///< the part's velocity across the belt and vertically:
                                      ///< initial std and process-noise bound [m/s, m²/s³];
                                      ///< assumed: a part on the belt moves with it
  double max_yaw_correction_deg = 5;  ///< a belt-edge yaw further from the cell file's is clutter
                                      ///< (a part edge, a rail end); assumed: the 1° extrinsic
                                      ///< error of issue #8 with margin
  double view_border_px = 24;  ///< the part this far inside the image at the follow pose [px];
                               ///< assumed: the ROI margin plus 1 cm of prediction error
  double view_tol_m = 0.03;    ///< webcam updates once the tool is this close (horizontally) to
                               ///< the point above the part [m]; assumed: the part fills the ROI
  double grasp_slack_s = 0.4;  ///< from the last update to the close beyond the descent's rest-to-
                               ///< rest time [s]: the velocity matching and the jerk ramps
                               ///< (measured 0.2-0.3 s at 0.05 m/s, ratio 1.4); with the close
                               ///< and the updates it bounds the window a part needs
  double follow_joint_margin_rad = 0.10;  ///< the follow pose keeps joint 6 (the tool-down
                                          ///< height's limit) this far inside its limits where a
                                          ///< wrist configuration at some follow height does
                                          ///< [rad]; else the one with the most margin; assumed
  double finger_clearance_m = 0.005;      ///< the open fingers keep this far from the part at the
                                          ///< follow pose, on the joint move's last third to it and
                                          ///< on the way over the grasp; the follow height starts
                                          ///< where the fingertips are this far above the part's
                                          ///< top when that is above the hover height [m]; assumed:
                                          ///< the recognized pose's error without faults (~1 mm)
  ///< with margin (the cell's 15 mm hover clearance kept the
  ///< brackets and standing hexbars, followed at 6 cm
  ///< untouched on seed 1, from every follow height)
  double min_follow_height_m = 0.03;     ///< the follow height above the grasp is lowered from
                                         ///< the cell's hover height down to this for that [m]
  double track_joint_margin_rad = 0.05;  ///< every joint this far inside its limits at the follow
                                         ///< poses along the belt up to the grasp [rad]; assumed
  double follow_lead_m = 0.015;   ///< the follow pose leads the part this far downstream while the
                                  ///< webcam updates come [m]: a tool behind the part catches up at
                                  ///< the cap minus the belt speed only (5 mm/s at ratio 1.4 with
                                  ///< the belt 30 % fast), one ahead lets the part come; assumed:
                                  ///< the first update's correction along the belt (the Kinect's
                                  ///< 5 mm / 1° extrinsic error: up to ~15 mm on seed 1)
  double takeover_lead_s = 0.05;  ///< the follow pose at the arrival is aimed v²/2a + v·this
                                  ///< downstream of the part [s] (it catches up while the tool
                                  ///< takes up the belt speed; the jerk ramp); assumed
  double descend_pos_tol_m = 0.005;  ///< the descent starts this close to the point over the grasp
                                     ///< [m] (the planner's 15 mm let a finger land on a bracket
                                     ///< in stable pose 4: torque and following-error stop);
                                     ///< the thesis strategy's strike too (horizontally)
  /// The thesis strategy's fingers close once the tool also moves with the part: its velocity
  /// within this of the part's [m/s] (tracking::ThesisParams::close_speed_tol_mps; eye to hand
  /// keeps its default, none); assumed (10 % of 0.05 m/s). A tool that reached the strike point
  /// late, the part's grasp passing under it at rest, catches up at the velocity-ratio cap:
  /// fingers closing then met the part at the cap, and the contact pushed the measured tool
  /// speed past it (seed 1 part 46: 0.0774 m/s at cap 0.070).
  double close_speed_tol_mps = 0.005;
  /// ... at the latest this long after the join, matched or not [s]
  /// (tracking::ThesisParams::close_wait_s); assumed (the catch-up of part 46 took 0.3 s at cap
  /// 1.4).
  double close_wait_s = 0.6;
  double bound_slack = 1.0;     ///< the rendezvous feasibility bound's multiplier (the planner's
                                ///< 1.2 aborted parts the descent then had 0.5 s to spare for)
  double tail_margin_m = 0.02;  ///< the part's own light-sensor edges: until its upstream end is
                                ///< this far past the beam [m]; assumed
  double belt_startup_s = 0.2;  ///< the belt up to speed after its restart [s]; assumed
  // the planner's grids
  double view_share_step = 0.25;         ///< the follow pose's shift towards centring the part in
                                         ///< the image: 0 to 1 in these steps [-]
  double follow_height_step_m = 0.01;    ///< the follow heights tried, down from the first [m]
  double follow_height_round_m = 0.005;  ///< the first follow height over a tall part rounded up
                                         ///< to this [m]
  double descent_height_step_m =
      0.005;                          ///< the heights down to which the open fingers clear the
                                      ///< part at the descent's start, checked this far apart [m]
  double follow_track_step_m = 0.02;  ///< the follow poses checked this far apart along the
                                      ///< part's travel to the end of the grasp [m]
  double follow_jump_max_rad = 0.3;   ///< largest joint change between neighbouring follow
                                      ///< poses (an IK jump otherwise) [rad]
  double relead_tol_m = 0.003;  ///< the move overhead is planned again when its arrival misses
                                ///< the lead by this much belt travel [m]
  double arrive_tol_m = 0.005;  ///< the tool this close to the view pose has arrived [m]
  double frame_tool_match_s =
      0.02;  ///< a webcam frame is used when a tool pose was measured this close to its capture [s]
  std::string frame_dir;  ///< "" or a folder: every tracking frame with its ROI (diagnostics)
};

/// The belt Kalman filter's parameters for the webcam tracking: `base` with the part's velocity
/// across the belt and vertically held at zero (EyeInHandConfig::sigma_v_lateral_mps as its
/// initial std and the bound of its process noise): the part moves with the belt, so a webcam
/// correction of the recognized position goes to the position, not into a drift the seconds of
/// descent without updates would integrate. The filter starts with sigma_recognized_m.
tracking::KalmanParams eye_in_hand_kalman(const tracking::KalmanParams& base,
                                          const EyeInHandConfig& eih);

class EyeInHandCell : public TrackingCell {
 public:
  /// All references must outlive the cell. @throws Error on invalid parameters.
  EyeInHandCell(CellBackend& backend, perception::Recognizer& recognizer, PickPlace& pick_place,
                TrackingCellConfig config, EyeInHandConfig eih);
  ~EyeInHandCell() override;

 protected:
  InterceptRun intercept_task(int part, const Pose& T_base_part, const grasp::GraspChoice& choice,
                              const ReachWindow& window) override;
  bool waits_for_reach() const noexcept override { return false; }
  /// The configured hover height (the webcam's follow height is set in intercept()).
  double hover_height(const std::string&, const grasp::GraspChoice&, const Pose&) const override {
    return config().hover_height_m;
  }
  std::unique_ptr<CellTask> check_held_task(PartRecord& rec, PickPlace::PlacePlan& plan,
                                            PickOutcome& out, RunSummary& summary) override;

 private:
  /// The wrist webcam's pipeline behind WristPartSensor (eye_in_hand_cell.cpp).
  class WebcamSensor;

  EyeInHandConfig eih_;
  std::unique_ptr<WebcamSensor> webcam_;
  PostPickContext last_grasp_;  // the grasp of the last interception (for the check)
  bool last_grasp_valid_ = false;
};

}  // namespace trackpick::cell
