# The simulated cell of cell.yaml with every device behind a real driver on 127.0.0.1: run the
# plant server (`trackpick plant --config data/plant_cell.yaml ...`), then the job through the
# drivers (`fakenect /tmp/trackpick-plant/kinect trackpick run --config data/plant_cell.yaml ...`;
# docs/drivers.md, "The plant server"). `trackpick run --in-process` runs this file on the
# simulated cell in the process (the same cell: only the devices: section differs). SI units;
# the world frame and every value as in cell.yaml.
seed: 7
tuning: cell_tuning.yaml        # the application's settings: static and tracking cycles, interception, eye in hand,
                                # Kalman, segmentation, localization, part queue, grasp check (docs/configuration.md)
physics:
  timestep_s: 0.001            # 1 kHz lockstep with the control core (design.md)
robot:
  file: robot/iceira_arm_one.yaml   # the one arm description (libs/robot); "" = a gantry carrier holds the gripper
  rotor_inertia_kgm2: 0.0       # reflected motor inertia off: the robot model has none (RE50 rotor ~5.4e-5, maxon catalogue)
carrier:
  home: [0.0, 0.42, 0.55]       # tool centre at home [m], above the belt (assumed)
  mass_kg: 4.0                  # assumed
parts:
  directory: parts              # written by `trackpick sim parts`
  friction: 0.5                 # aluminium on floor/platforms/parts, assumed
conveyor:
  length_m: 1.0                 # §7.2: "the distance on the conveyor is only 1 meter"
  width_m: 0.30                 # assumed
  top_height_m: 0.30            # assumed: the floor-mounted arm reaches 0.03-0.13 m above it with the tool pointing down
                                # (joint 6 +-100 deg caps the tool-down height at 0.33-0.43 m over the belt)
  center_xy: [0.0, 0.42]        # belt centre in front of the robot base (assumed)
  max_speed_mps: 0.5            # issue #4: 0-0.5 m/s
  initial_speed_mps: 0.08       # assumed default
  start_running: true
  belt_friction: 0.8            # rubber belt, assumed
  drive_force_n: 400.0          # assumed drive limit
  drive_gain: 2000.0            # velocity loop gain [N s/m], assumed
  encoder_counts_per_metre: 10000   # assumed: 1000 ppr quadrature (x4) on a 0.4 m circumference roller
  light_sensor:                 # Fig. 2.2: stops the part in the working area
    x_m: -0.15                  # along the belt from its centre
    height_m: 0.008             # beam above the belt
    off_delay_s: 0.05           # beam must stay clear this long before re-arming (assumed)
gripper:                        # Robotiq 3-finger (§4.1.3, Table 4-4)
  mass_kg: 2.3                  # Table 4-4
  pad_friction: 0.4             # §4.1.3: rubber on the fingers, mu = 0.4
  finger_gain: 8000.0           # finger position loop and held-linkage stiffness [N/m], assumed
  basic_spread_m: 0.035         # half distance of the two fingers (assumed, Fig. 4.9)
  wide_spread_m: 0.055
  pinch_spread_m: 0.018
  pad_length_m: 0.040
  pad_width_m: 0.030
cameras:
  kinect:                       # eye to hand, beside the conveyor (Fig. 6.1), looking at the working area
    mount: world
    position: [-0.10, 1.07, 0.90]
    look_at: [-0.12, 0.42, 0.30]
    fovy_deg: 43.0              # Kinect v1 57 x 43 deg; square pixels give 55.5 deg horizontal
    width: 640
    height: 480
    rate_hz: 30.0
    depth: true
    min_range_m: 0.5            # Kinect v1 range (assumed from the sensor spec)
    max_range_m: 4.0
    depth_noise: true
    noise_at_1m_m: 0.0015       # issue #4 / Khoshelham & Elberink 2012: ~1.5 mm at 1 m, grows with z^2
    disparity_step_px: 0.125    # 1/8 px disparity quantization
    baseline_m: 0.075
    max_incidence_deg: 78.0     # assumed
    floor_texture: false        # the floor in its checker's mean grey: the texture fill was most of the raster time
    # calibration: kinect_cal.yaml  # optional: `trackpick calibrate extrinsics --out` file (relative to this file's folder); used instead of the pose above
  webcam:                       # eye in hand on the flange (Fig. 2.4, 7.9), 640 x 480
    mount: flange
    position: [0.0, -0.05, 0.095]   # beside the palm front (flange frame, z toward the object); the held part shows in the lower image
    look_at: [0.0, -0.02, 0.40]     # tilted slightly outward so the conveyor edge shows in the upper image (Fig. 7.9)
    up: [0.0, -1.0, 0.0]
    # calibration: webcam_cal.yaml  # optional: `trackpick calibrate hand-eye --sim --out` file (T_flange_camera)
    fovy_deg: 55.0              # assumed wide-angle webcam (~70 deg horizontal): fingers, held part and belt edge in one view
    width: 640
    height: 480
    rate_hz: 30.0
  overview:                     # for videos
    mount: world
    position: [1.55, -1.20, 1.45]
    look_at: [-0.05, 0.10, 0.40]
    fovy_deg: 45.0
    width: 1280
    height: 720
    rate_hz: 30.0
platforms:                      # two place platforms (thesis §7, Fig. 7.1)
  - name: platform_a
    center: [-0.45, -0.25, 0.25]
    size_xy: [0.25, 0.25]
  - name: platform_b
    center: [0.45, -0.25, 0.25]
    size_xy: [0.25, 0.25]
spawner:
  enabled: true
  first_at_s: 0.2
  interval_s: [3.0, 5.0]        # assumed
  lateral_offset_m: 0.05
  yaw_range_rad: 3.14159
  entry_x_m: -0.42
  types: [bracket, hub, hexbar]
  pool_per_type: 4
  entry_clearance_m: 0.28        # singulating feeder: the next part waits until the entry is this clear, so the
                                # open fingers at the pick never reach the next part (assumed)
  clear_platforms_after_s: 2.0  # the downstream station empties the platforms (assumed)
faults:                         # fault injection to qualify the cell (issue #8, libs/sim/faults.hpp); all 0 = none.
                                # `trackpick run --faults drop=0.3,latency=0.1,belt=0.3,extrinsic=0.005/1` replaces it
  drop_fraction: 0.0            # camera frames lost (Kinect and webcam, each frame independently), [0, 0.9]
  latency_s: 0.0                # frames delivered this long after capture, capture stamp kept [s], [0, 0.5]
  belt_speed_change: 0.0        # belt speed off its set-point by up to +- this fraction (steps and ramps), [0, 0.5]
  extrinsic_translation_m: 0.0  # Kinect extrinsics used off the true mounting by this distance [m], [0, 0.05]
  extrinsic_rotation_deg: 0.0   # ... and this rotation [deg], [0, 5] (seeded directions)
  seed: 0                       # 0: the run's seed
rendering:
  shadows: false                # shadows cost ~4x render time
  antialias: false              # 4x MSAA costs ~4x fill on llvmpipe
sequence:                       # pick-and-place via points (thesis §5.4, fixed environment §2.3.1); libs/cell/pick_place.hpp
  # initial point: tool down at (0.35, 0.15, 0.42) m, beside the belt and out of the Kinect's working
  # area (assumed). Tool-down reach of this arm ends ~0.43 m above the floor at 0.45 m radius (joint 6
  # within +-99 deg), so the via points stay low: approach 0.06 m (data/grasps.yaml), pre-place 0.06 m.
  initial_q_deg: [40.3, -3.9, -15.9, 89.4, -1.1, 94.4, -155.6]
  pre_place_height_m: 0.06      # above the release pose (assumed, see above)
  release_clearance_m: 0.004    # part bottom above the platform top at release (assumed)
  speed_factor: 1.0
  place:                        # 3 types on the 2 platforms (issue #4): bracket alone, hub and hexbar side by side
    - {type: bracket, platform: platform_a, offset_xy: [0.0, 0.0], yaw_deg: 0}
    - {type: hub, platform: platform_b, offset_xy: [0.0, 0.055], yaw_deg: 0}
    - {type: hexbar, platform: platform_b, offset_xy: [0.0, -0.06], yaw_deg: 0}
    - {type: "*", platform: platform_a, offset_xy: [0.0, 0.0], yaw_deg: 0}   # any other type (a user's part, docs/parts.md)

# Every device through its real driver against the plant server on loopback. The watchdogs are
# generous: the plant steps in lockstep with the client's cycles, and on the 2-core machine the
# cell may think for seconds between two cycles (recognition), during which nothing streams.
devices:
  arm:      {backend: udp_stream, host: 127.0.0.1, port: 30200, dof: 7, watchdog_s: 5.0, connect_timeout_s: 10.0}
  gripper:  {backend: robotiq_modbus, host: 127.0.0.1, port: 1502, unit_id: 9, response_timeout_s: 1.0, stale_after_s: 10.0}
  conveyor: {backend: modbus_plc, host: 127.0.0.1, port: 1503, unit_id: 1, response_timeout_s: 1.0, stale_after_s: 10.0, counts_per_metre: 10000, max_speed_mps: 0.5}
  kinect:   {backend: libfreenect, device_index: 0, frame_timeout_s: 30.0}
  webcam:   {backend: v4l2, source: /tmp/trackpick-plant/webcam.y4m, frame_timeout_s: 30.0, playback_hz: 30.0}
