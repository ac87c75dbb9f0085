# trackpick cell tuning: the application's settings, named by data/cell.yaml (`tuning:`). SI units
# (the unit is in the key or the comment; [-] = a count or a ratio). Every key is optional: one left
# out keeps the value shown here; an unknown key or a value outside its range [lo, hi] is refused
# with the file, the key, the value and the range. Values marked "assumed" are not given by the
# thesis. Ranges: docs/configuration.md; libs/cell/cell_settings.hpp.
static:                              # static fetching (libs/cell static_cell.hpp)
  settle_s: 0.4                      # wait after the belt stopped before looking; assumed: the belt stops in ~0.1 s, parts settle after
  recognition_attempts: 2            # [-] looks per part (issue #7: retry once)
  grasp_attempts: 2                  # [-] grasps per part (issue #7: one retry after a close on nothing)
  pick_zone_radius_m: 0.15           # detections farther from the light-sensor point are other parts
  arrival_timeout_s: 30.0            # no part at the sensor this long ends the run (assumed: feeder intervals plus the belt travel)
  frame_timeout_s: 1.0               # no new Kinect frame this long: camera failure
  beam_clear_timeout_s: 15.0         # after the belt restart the part must leave the beam within this
  recovery_lift_m: 0.08              # after a safety stop the tool first rises this much (clears the 15 mm rails and a standing part)
  restart_on_way_back: false         # the belt restarts once the part is released and the arm leaves the platform (true: the next part comes while the arm goes back; the line cell's)
  default_belt_speed_mps: 0.08       # the belt speed when the cell file's conveyor.initial_speed_mps is 0
recognition:                         # the recognizer at the light sensor (libs/perception recognizer.hpp)
  side_margin_m: 0.01                # its working area, the belt top, ends this far inside the belt's sides (the rails stay out)
  max_height_m: 0.2                  # ... and reaches this high above the belt top (the parts are below 0.1 m)
  stride: 2                          # pixel stride when back-projecting (~3.8 mm at 1 m, like the 3 mm voxel)
  plane_threshold_m: 0.006           # RANSAC inlier band of the belt plane (4 sigma at 1 m)
  plane_keep_above_m: 0.006          # points this far above the plane are part candidates
  cluster_tolerance_m: 0.008         # Euclidean clustering distance
  min_cluster_points: 60             # [-] smaller clusters are noise
  max_cluster_points: 200000         # [-] larger clusters are not parts
  k_views: 5                         # [-] nearest views per part type and descriptor
  rolls_per_view: 3                  # [-] roll candidates per view
  icp_coarse_iterations: 12          # [-]
  icp_fine_iterations: 30            # [-]
  icp_max_distance_m: 0.02           # ICP correspondence distance
  inlier_distance_m: 0.004           # a scene point is explained by the model within this (~2.5 sigma)
  depth_tolerance_m: 0.008           # a rendered model pixel is explained by the scene depth within this
  min_confidence: 0.8                # [-] below: "unknown" (rather unknown than a wrong guess)
  snap_to_stable_pose: true          # refine within the part's stable poses when on the belt
  belt_prior: true                   # search (stable pose, yaw, x, y) first: a part on the belt rests in a stable pose
  belt_yaw_seeds: 24                 # [-] initial yaws of the belt search (15 deg apart; 30 deg left local minima on the bracket)
  belt_height_tolerance_m: 0.008     # cluster top against a stable pose's top (~5 sigma at 1 m)
  voxel_m: 0.003                     # downsampling of a cluster for the belt search
  min_voxel_points: 50               # [-] smaller clusters (after the voxel grid) stay unknown (~4.5 cm^2)
  coarse_points: 120                 # [-] points of the coarse (hypothesis ranking) ICP
  belt_refine: 6                     # [-] hypotheses refined and verified per cluster
  fragment_on_surface: 0.6           # [-] a cluster with this share of its points on a larger detection's surface is merged into it
  union_gap_m: 0.06                  # two unknown clusters this close (together no longer than the largest part) are recognized as one: a bracket's upright and its plate's far end (seen 5.1 cm apart); 0: never
pick_place:                          # grasp planning of the sequence (pick_place.hpp); the via points are the cell file's `sequence:`
  finger_clearance_m: 0.003          # open fingers to the conveyor rails on the approach (assumed)
  part_clearance_m: 0.008            # a narrowed pre-grasp opening still clears the part by this a side (assumed)
  max_grasp_raise_m: 0.012           # next to a rail the grasp may move this far back along the approach axis (2 mm steps)
  min_pad_contact: 0.75              # [-] ... while the pads keep this fraction of their length on the part
  motion_timeout_s: 15.0             # a transfer move or line is stopped after this (generous: motions of a few seconds; assumed)
  gripper_timeout_s: 4.0             # a gripper action is stopped after this (assumed)
  line_limit_margin_deg: 1.1         # a checked line keeps this far from the joint limits (the safety monitor faults 1 deg before them)
  recovery_clearance_deg: 1.0        # after a stop that left a joint out of range it moves back this far inside its soft limit
  grasp_raise_step_m: 0.002          # the raised grasps next to a rail, this far apart (up to max_grasp_raise_m)
  opening_step_m: 0.005              # the narrowed openings next to a rail, this far apart
  finger_sweep_step_m: 0.005         # a part carried past the open fingers is checked every this far (its mesh vertices)
  rail_check_samples: 6              # [-] the approach checked against the rails at this many steps (the rails are 15 mm proud: the lower end matters)
  path_check_samples: 24             # [-] a joint move to pre-pick, or post-pick straight to pre-place, is checked at this many points (else the line, or the initial point between)
  path_clearance_m: 0.01             # ... the open fingers and the held part this far clear of the floor, conveyor and rails, platforms and the part to pick
  pre_pick_joint_margin_deg: 6.0     # a joint move to pre-pick ends this far inside every joint limit (the approach line from there stays clear of them; else the line to pre-pick)
  cap_velocity_only: true            # the joint moves' 0.5 m/s tool-speed cap caps the joint velocities alone, acceleration and jerk kept (false: the whole motion slowed in time)
  pre_pick_joint_move: true          # pre-pick as a joint move when its checked path is clear (false: always the straight line)
  open_while_moving: true            # the fingers open on the way to pre-pick, confirmed there (false: opened before the move)
  direct_to_pre_place: true          # post-pick straight to pre-place when the held part's checked path is clear (false: by the initial point)
  moving_part_allowance_s: 3.0       # a part on the running belt is kept clear of the way back from pre-place over this long after the move there (the place between)
  quickest_place_yaw: false          # the part's yaw on the platform for the quickest transfer there and back (false: the spot's yaw, else the first reachable quarter turn)
  narrow_place_open: false           # the fingers open at the place only as far as clears the part (part_clearance_m a side; false: to the grasp's opening)
  narrow_pre_grasp: false            # the pre-grasp opening the narrowest that clears the part when the fingertips at pre-pick clear its top (false: the taught opening)
tracking:                            # the tracking cycle, both sensors (tracking_cell.hpp)
  velocity_ratio: 1.4                # [-] tool speed cap while tracking = this x belt speed (§7.2 working limit); 0 = no cap; `--velocity-ratio` overrides it
  tool_speed_mps: 0.5                # tool speed limit while tracking (table 4-1: ~50 cm/s)
  tool_acceleration_mps2: 1.0        # tool acceleration while tracking (assumed: the OTG's)
  window_start_before_sensor_m: 0.10 # the tracking window starts this far upstream of the light sensor
  window_end_before_belt_end_m: 0.05 # ... and ends this far before the belt's end (a part's window also ends where its grasp leaves the reach)
  hover_height_m: 0.06               # above the grasp while following (the static approach distance)
  lift_height_m: 0.06                # lift above the grasp before the place
  hover_clearance_m: 0.015           # the part's top below the open fingertips at the hover at least (recognition and following error)
  close_time_s: 0.7                  # gripper closing while the motion stays matched (~40 mm in 0.4 s at full speed)
  min_tool_height_above_pad_m: 0.012 # the tool centre keeps half the pad length (gripper.pad_length_m) plus this above the belt
  reach_step_m: 0.01                 # resolution of the reachable-span scan along the belt
  rendezvous_lead_s: 0.2             # eye to hand, rendezvous: the arm waits this long (x belt speed) ahead of where the part was seen
  track_span_m: 0.35                 # eye to hand: the track's IK chain is checked over this belt travel from the hover point
  track_joint_speed_share: 0.4       # [-] ... with the joint speeds it takes within this share of their limits
  track_timeout_s: 20.0              # an interception taking longer is aborted
  step_s: 0.005                      # application loop period while tracking
  encoder_window_s: 0.1              # encoder speed from the counts over this window (1 % at 0.1 m/s, 10 000 counts/m)
  reference_settle_s: 0.1            # Kinect warm-up before the background frames
  belt_plane_correction: true        # level the Kinect pose from the empty belt's plane (tilt and height)
  occlusion_radius_m: 0.10           # part measurements this close to the tool are not fused (the open hand's half span)
  motion_timeout_s: 15.0             # the move over the part is stopped after this (as pick_place's; assumed)
  gripper_timeout_s: 4.0             # the hand's opening before the track is stopped after this (as pick_place's; assumed)
  retreat_timeout_s: 3.0             # the retreat straight up after an abort ends after this (it takes well under a second; assumed)
  brake_wait_s: 3.0                  # a safety stop's brake is waited out this long at the most (assumed)
  stop_wait_s: 2.0                   # a controlled stop to rest is waited out this long at the most (assumed)
  locate_period_s: 0.01              # eye to hand: Kinect polling while locating the part where it stands
  edge_margin_m: 0.02                # a part's own light-sensor edges: within its length along the belt plus this (the beam's width, the encoder's delay; assumed)
  unknown_part_length_m: 0.15        # ... the length taken for a part not recognized (below the feeder's 0.28 m spacing, above the parts'; assumed)
  relook_nudge_m: 0.04               # a part not recognized where it stands is moved on this far for another look (a different view, well inside the window; assumed)
  locate_radius_m: 0.08              # eye to hand: the part's footprint centre is looked for this far around its recognized origin where it stands (assumed)
  continuous:                        # the continuous line (`trackpick run --continuous`): the belt never stops for a pick
    look_after_m: 0.05               # a part is first looked at this far past the light sensor (most of it past the beam; assumed)
    relook_after_m: 0.03             # ... and again, not recognized, each time it moved on this much more (another view; assumed)
    look_attempts: 3                 # looks at a part before it passes as not recognized
    reach_time_s: 3.0                # a part whose window ends sooner than this is not begun: it passes as missed (transfer, descent, close, lift: 3.6-3.9 s from the ready pose measured at 0.10 m/s)
    ready_after_sensor_m: 0.15       # the arm waits for the next part tool down beside the belt this far past the light sensor (past where the Kinect looks, early in the window; assumed)
    meet_after_sensor_m: 0.0         # the hand waits for a part no farther upstream than this far past the light sensor (where it comes into reach later: there)
    ready_lateral_m: -0.22           # ... this far across from the belt's centre line, toward the arm (outside the parts' way, over the near rail's outside; assumed)
    ready_height_m: 0.08             # ... and this high above the belt (clear of a lying part; the tool-down reach ends about 0.13 m above it; assumed)
    skip_initial_after_place: false  # after a place straight on from above the platform to the next part or the ready pose (false: back to the initial point first)
interception:                        # the two strategies (libs/tracking interception.hpp)
  thesis:                            # §7.2: follow, one prediction, a fast move to the predicted grasp
    strike_after_sensor_m: 0.0       # the strike threshold this far downstream of the light sensor (seed 1 at ratio 1.4: 50/50 at 0, 49/50 at 0.10)
    v_arm_mps: 0.5                   # arm speed of the fast move at most (§4.1 table)
    arrive_tol_m: 0.01               # the tool is at the strike point within this
    capture_tol_m: 0.012             # the part's grasp point this close to the tool can be closed on
    close_tol_m: 0.003               # the fingers close once the tool is over the grasp within this
    exit_margin_m: 0.05              # eye to hand: never strike past the window's exit minus this
    retreat_height_m: 0.15           # eye to hand: retreat height above the belt
    close_speed_tol_mps: off         # eye to hand: the fingers close once over the grasp, not waiting for the tool to move with the part (off: no check; a number: within this of the part's velocity; eye in hand sets its own)
    close_wait_s: off                # eye to hand: ... and so no wait for it (off: none; with a number above, the close at the latest this long after the join)
  rendezvous:                        # ours: the predicted grasp with the belt velocity as the target, refreshed every cycle
    retreat_height_m: 0.15           # eye to hand: retreat height above the belt
    hover_pos_tol_m: 0.015           # eye to hand: descend once this close to the hover point
    hover_vel_tol_mps: 0.03          # ... and the velocity matched within this
    pos_tol_m: 0.004                 # close when aligned within this
    vel_tol_mps: 0.01                # ... and the velocity matched within this
    lift_blend_s: 0.6                # the belt velocity blended out of the lift over this
    exit_margin_m: 0.05              # the rendezvous must complete before the window's exit minus this
    bound_slack: 1.2                 # [-] eye to hand: multiplier on the feasibility bound (jerk limits)
eye_in_hand:                         # the wrist-webcam tracking (eye_in_hand_cell.hpp)
  roi_margin_px: 12                  # around the projected part (1 cm at 0.2 m)
  sigma_webcam_m: 0.002              # webcam position noise fed to the filter
  blob_area_ratio: 0.5               # [-] a blob is a measurement within this ratio (and its inverse) of the part's projected area
  sigma_recognized_m: 0.015          # std of the recognized position the filter starts from (issue #8's 5 mm / 1 deg extrinsic error)
  sigma_v_lateral_mps: 0.0001        # the part's velocity across the belt and vertically: initial std and process-noise bound [m/s, m^2/s^3]
  max_yaw_correction_deg: 5.0        # a belt-edge yaw further from the cell file's is clutter
  view_border_px: 24                 # the part this far inside the image at the follow pose
  view_tol_m: 0.03                   # webcam updates once the tool is this close (horizontally) to the point above the part
  grasp_slack_s: 0.4                 # from the last update to the close beyond the descent's rest-to-rest time
  follow_joint_margin_rad: 0.10      # the follow pose keeps joint 6 this far inside its limits where a wrist configuration does
  finger_clearance_m: 0.005          # the open fingers keep this far from the part at the follow pose and on the way over the grasp
  min_follow_height_m: 0.03          # the follow height is lowered from the hover height down to this at the least
  track_joint_margin_rad: 0.05       # every joint this far inside its limits at the follow poses along the belt
  follow_lead_m: 0.015               # the follow pose leads the part this far downstream while the updates come
  takeover_lead_s: 0.05              # the follow pose at the arrival is aimed v^2/2a + v x this downstream of the part
  descend_pos_tol_m: 0.005           # the descent (and the thesis strike) starts this close to the point over the grasp
  close_speed_tol_mps: 0.005         # thesis: the fingers close once the tool's velocity is within this of the part's
  close_wait_s: 0.6                  # thesis: ... at the latest this long after the join
  bound_slack: 1.0                   # [-] the rendezvous feasibility bound's multiplier
  tail_margin_m: 0.02                # the part's own light-sensor edges: until its upstream end is this far past the beam (assumed)
  belt_startup_s: 0.2                # the belt up to speed after its restart (assumed)
  view_share_step: 0.25              # [-] the follow pose's shift towards centring the part in the image is tried from 0 to 1 in these steps
  follow_height_step_m: 0.01         # the follow heights tried, down from the first one
  follow_height_round_m: 0.005       # the first follow height over a tall part is rounded up to this
  descent_height_step_m: 0.005       # the heights down to which the open fingers clear the part at the descent's start, checked this far apart
  follow_track_step_m: 0.02          # the follow poses checked this far apart along the part's travel to the end of the grasp
  follow_jump_max_rad: 0.3           # largest joint change between neighbouring follow poses (an IK jump otherwise)
  relead_tol_m: 0.003                # the move overhead is planned again when its arrival misses the lead by this much belt travel
  arrive_tol_m: 0.005                # the tool this close to the view pose has arrived
  frame_tool_match_s: 0.02           # a webcam frame is used when a tool pose was measured this close to its capture
  updates:                           # "three times on tracking" (§7.2)
    min_updates: 3                   # [-] webcam updates before the descent
    min_interval_s: 0.03             # at most one per fresh webcam frame (30 Hz)
    max_jump_m: 0.03                 # an update further than this from the prediction is refused
  webcam:                            # part against the belt in the ROI (webcam_tracker.hpp)
    color_threshold: 40              # [0..255] max-channel |pixel - belt colour|
    border_px: 4                     # ROI border ring the belt colour is taken from
    open_kernel_px: 3                # opening (0 = off)
    close_kernel_px: 7               # closing (0 = off)
    min_area_px: 200                 # [px^2] smaller blobs are noise
    max_area_px: 200000              # [px^2]
  belt_edge:                         # moving calibration: the Hough conveyor edge (§6.3.1, belt_edge.hpp)
    upper_fraction: 0.5              # [-] rows searched from the top of the image
    blur_sigma_px: 1.2               # Gaussian blur before Canny
    canny_low: 40                    # [-] Canny thresholds
    canny_high: 120
    rho_px: 1.0                      # Hough accumulator resolution
    theta_deg: 0.5
    votes: 60                        # [-] minimum accumulator votes
    max_deviation_rad: 0.5           # lines further from the expected direction are clutter
    refine_band_px: 2.5              # edge pixels within this of the Hough line are refitted
    min_inliers: 40                  # [-]
kalman:                              # belt Kalman filter, encoder fused (belt_kalman.hpp); all assumed
  q_along: 0.00001                   # [m^2/s^3] acceleration PSD along the belt (a drive holds its speed)
  q_lateral: 0.000001                # [m^2/s^3] across the belt and vertically
  sigma_pos_m: 0.001                 # camera position noise per axis
  sigma_encoder_mps: 0.002           # encoder speed noise
  sigma_p0_m: 0.01                   # initial position std
  sigma_v0_mps: 0.1                  # initial velocity std along the belt
  sigma_v0_lateral_mps: 0.01         # ... across the belt (eye in hand: sigma_v_lateral_mps)
  gate_chi2: 16.27                   # [-] chi^2(3) at 99.9 % for position gating
  gate_chi2_encoder: 0               # [-] encoder gate, chi^2(1); 0 = off (a real +-30 % belt step stays fused)
  max_lag_s: 0.5                     # older measurements are refused
  maneuver_nis: 9.0                  # [-] a running NIS above this inflates the velocity covariance (3x the consistent mean)
  nis_alpha: 0.3                     # [-] EWMA weight of the newest NIS
  reacquire_after: 3                 # [-] ... as do this many consecutive gated measurements
  maneuver_sigma_v_mps: 0.1          # by this (about 30 % of the fastest belt)
segmentation:                        # Kinect background segmentation (segmentation.hpp)
  reference_frames: 10               # [-] frames averaged into the reference (§6.2.1)
  use_color: true                    # threshold the colour difference
  use_depth: true                    # ... and the depth difference
  color_threshold: 30                # [0..255] max-channel |frame - reference|
  depth_threshold_m: 0.012           # reference depth - frame depth (about 4 sigma of Kinect noise at 1.5 m)
  open_kernel_px: 3                  # opening (0 = off)
  close_kernel_px: 5                 # closing (0 = off)
  min_area_px: 80                    # [px^2] smaller contours are noise
  max_area_px: 120000                # [px^2] larger contours are lighting changes
  max_blobs: 32                      # [-] the largest kept
localization:                        # Kinect blob to part position (localization.hpp)
  mode: top_surface                  # top_surface (ours) | centroid_median_depth (thesis §6.2.2)
  tracker_height_m: 0.15             # taller blobs are the gripper (§6.2.2)
  top_band_m: 0.004                  # top-surface band (1.5 sigma of Kinect depth noise at 1.2 m)
  top_quantile: 0.9                  # [-] robust top height quantile
  min_valid_px: 20                   # [-] fewer valid depth pixels: no detection
  min_depth_m: 0.4                   # Kinect v1 valid depth
  max_depth_m: 4.5
  min_area_m2: 0.0004                # footprint limits (2 cm x 2 cm .. 30 cm x 30 cm, §6.2.3)
  max_area_m2: 0.09
part_queue:                          # the tracked parts (part_queue.hpp)
  duplicate_radius_m: 0.04           # a registration this close to a live track is a duplicate
  gate_radius_m: 0.05                # association needs a distance below this too
  max_coast_s: 30.0                  # no fused update this long: lost (the encoder carries a part the hand hides)
  sensor_lateral_sigma_m: 0.1        # a light-sensor start's lateral position std
grasp_check:                         # the wrist-webcam check after every grasp (grasp_check.hpp)
  frame_timeout_s: 1.0               # no fresh webcam frame this long: "no webcam frame"
  settle_s: 0.2                      # wait after post-pick before looking (the part stops swinging)
  max_yaw_correction_deg: 30.0       # skews estimated beyond this are re-grasped, not turned out; `--max-yaw-correction-deg` overrides it
  apply_revisions: true              # revise later grasps by the recorded revisions of their type and stable pose
  verified_poses: {}                 # the stable poses looked at per part type, e.g. {bracket: [0, 1]} ({}: every pose the verifier has a classifier for)
