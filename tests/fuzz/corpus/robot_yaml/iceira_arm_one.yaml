# iCeiRA arm one: 7-DoF arm with a Robotiq 3-finger gripper (thesis §4.1).
# THE single source of truth for the arm's kinematics, limits and mass model.
# Units at this file edge: metres, degrees (keys ending in _deg), kg, kg m^2; the loader converts
# to SI (rad) once. Every number cites its source: "table 4-x" = thesis tables, "assumed" = ours.
#
# Kinematics: standard D-H, M = Rz(theta) Tz(d) Tx(a) Rx(alpha) (thesis eq. 4-1, table 4-2).
# Table 4-2 gives the lengths only as symbols: joint 1 d_bs, joint 3 d_se and a, joint 4 -a,
# joint 5 d_sw, joint 7 d_wt. Values assumed so that the straight arm's shoulder-to-flange length
# d_se + d_sw + d_wt = 0.90 m matches the "~900 mm working envelope" of table 4-1:
#   d_bs = 0.32 m (base to shoulder, assumed), d_se = 0.38 m (shoulder to elbow, assumed),
#   a = 0.04 m (elbow offset, assumed), d_sw = 0.37 m (elbow to wrist, assumed),
#   d_wt = 0.15 m (wrist centre to flange, assumed).
# Joints 1-3 and 5-7 have intersecting axes (spherical shoulder and wrist).
#
# Drives (table 4-3): total gear ratio and "motor nominal torque" per joint; all motors Maxon
# RE50 200 W. Continuous joint torque = gear ratio x motor nominal torque (table 4-3; no gear
# efficiency applied, assumed 100 %). Peak torque = 2 x continuous (assumed: harmonic drives and
# brushed DC motors tolerate about 2-3x rated torque briefly; table 4-1's "5 kg continuous /
# 15 kg instant" payload points the same way; 2 chosen conservatively).
# Joint speed limit = motor rated speed / gear ratio, with the RE 50 (200 W, 24 V winding)
# nominal speed taken as 5680 rpm (maxon catalogue value as we recall it; not in the thesis,
# treat as assumed): 5680 rpm = 594.8 rad/s -> 1.232 rad/s (483:1), 1.472 rad/s (404:1),
# 1.180 rad/s (504:1). The loader derives max_velocity from these two numbers.
# Acceleration and jerk limits are assumed (not in the thesis): chosen so that the tool tip stays
# near the ~50 cm/s Cartesian speed of table 4-1 with smooth, jerk-limited motion.
# Viscous damping and static friction are assumed (harmonic-drive joints of this size: about
# 1-2 % of rated torque as static friction), for simulation only.
#
# Mass model: table 4-1 gives the arm weight ~18 kg. Assumed split: 2.0 kg fixed base housing
# (not moving, not listed here) + 16.0 kg in links 1-7 (3.2, 3.0, 2.6, 2.4, 1.8, 1.6, 1.4 kg,
# heavier near the base where the larger drives sit). COMs assumed at the middle of each link's
# D-H segment (from frame i-1 to frame i, expressed in frame i); inertias assumed as solid
# cylinders along that segment (radius 70/60/50/45 mm) or, for zero-length links, compact
# housings (0.4 m r^2 per axis). Gripper: 2.3 kg (table 4-4).
name: iceira_arm_one
motor_rated_speed_rpm: 5680          # Maxon RE 50 200 W nominal speed (assumed, see header)
peak_torque_factor: 2.0              # assumed, see header
max_tool_speed: 0.5                  # m/s, "~50 cm/sec (tool tip in Cartesian space)", table 4-1
max_payload: 2.7                     # kg, 5 kg continuous (table 4-1) minus the 2.3 kg gripper (§4.1)
base:                                # T_world_base: arm base on the cell floor (assumed origin)
  xyz: [0.0, 0.0, 0.0]
  rpy_deg: [0.0, 0.0, 0.0]
home_deg: [0, 30, 0, 60, 0, 45, 0]   # assumed: elbow bent, wrist clear of limits and singularities
joints:
  - name: joint1
    type: revolute
    dh: {theta_offset_deg: 0, d: 0.32, a: 0.0, alpha_deg: -90}    # d = d_bs; alpha table 4-2
    lower_deg: -180                                               # table 4-2
    upper_deg: 180                                                # table 4-2
    gear_ratio: 483                                               # table 4-3 (3:1 x 161:1)
    motor_nominal_torque_mNm: 354                                 # table 4-3
    max_acceleration: 2.5                                         # rad/s^2, assumed
    max_jerk: 25.0                                                # rad/s^3, assumed
    damping: 2.0                                                  # N m s/rad, assumed
    friction: 3.0                                                 # N m, assumed
    link: {mass: 3.2, com: [0.0, 0.16, 0.0], inertia: [0.03123, 0.00784, 0.03123, 0, 0, 0]}
  - name: joint2
    type: revolute
    dh: {theta_offset_deg: 0, d: 0.0, a: 0.0, alpha_deg: 90}      # table 4-2
    lower_deg: -90                                                # table 4-2
    upper_deg: 120                                                # table 4-2
    gear_ratio: 483                                               # table 4-3
    motor_nominal_torque_mNm: 354                                 # table 4-3
    max_acceleration: 2.5
    max_jerk: 25.0
    damping: 2.0
    friction: 3.0
    link: {mass: 3.0, com: [0.0, 0.0, 0.0], inertia: [0.00588, 0.00588, 0.00588, 0, 0, 0]}
  - name: joint3
    type: revolute
    dh: {theta_offset_deg: 0, d: 0.38, a: 0.04, alpha_deg: -90}   # d = d_se, a = a; table 4-2
    lower_deg: -180                                               # table 4-2
    upper_deg: 180                                                # table 4-2
    gear_ratio: 404                                               # table 4-3 (4:1 x 101:1)
    motor_nominal_torque_mNm: 170                                 # table 4-3
    max_acceleration: 3.0
    max_jerk: 30.0
    damping: 1.0
    friction: 1.5
    link: {mass: 2.6, com: [-0.02, 0.19, 0.0], inertia: [0.03395, 0.00468, 0.03395, 0, 0, 0]}
  - name: joint4
    type: revolute
    dh: {theta_offset_deg: 0, d: 0.0, a: -0.04, alpha_deg: 90}    # a = -a; table 4-2
    lower_deg: -45                                                # table 4-2
    upper_deg: 180                                                # table 4-2
    gear_ratio: 404                                               # table 4-3
    motor_nominal_torque_mNm: 170                                 # table 4-3
    max_acceleration: 3.0
    max_jerk: 30.0
    damping: 1.0
    friction: 1.5
    link: {mass: 2.4, com: [0.02, 0.0, 0.0], inertia: [0.003456, 0.003456, 0.003456, 0, 0, 0]}
  - name: joint5
    type: revolute
    dh: {theta_offset_deg: 0, d: 0.37, a: 0.0, alpha_deg: -90}    # d = d_sw; table 4-2
    lower_deg: -180                                               # table 4-2
    upper_deg: 180                                                # table 4-2
    gear_ratio: 404                                               # table 4-3 (4:1 x 101:1)
    motor_nominal_torque_mNm: 85                                  # table 4-3
    max_acceleration: 4.0
    max_jerk: 40.0
    damping: 0.5
    friction: 0.8
    link: {mass: 1.8, com: [0.0, 0.185, 0.0], inertia: [0.02166, 0.00225, 0.02166, 0, 0, 0]}
  - name: joint6
    type: revolute
    dh: {theta_offset_deg: 0, d: 0.0, a: 0.0, alpha_deg: 90}      # table 4-2
    lower_deg: -100                                               # table 4-2
    upper_deg: 100                                                # table 4-2
    gear_ratio: 404                                               # table 4-3
    motor_nominal_torque_mNm: 85                                  # table 4-3
    max_acceleration: 4.0
    max_jerk: 40.0
    damping: 0.5
    friction: 0.8
    link: {mass: 1.6, com: [0.0, 0.0, 0.0], inertia: [0.0016, 0.0016, 0.0016, 0, 0, 0]}
  - name: joint7
    type: revolute
    dh: {theta_offset_deg: 0, d: 0.15, a: 0.0, alpha_deg: 0}      # d = d_wt; table 4-2
    lower_deg: -360                                               # table 4-2
    upper_deg: 360                                                # table 4-2
    gear_ratio: 504                                               # table 4-3 "total" (its 4:1 x 51:1 would be 204:1; the total is used)
    motor_nominal_torque_mNm: 28.8                                # table 4-3
    max_acceleration: 4.0
    max_jerk: 40.0
    damping: 0.3
    friction: 0.4
    link: {mass: 1.4, com: [0.0, 0.0, -0.075], inertia: [0.003334, 0.003334, 0.0014175, 0, 0, 0]}
# Tool: Robotiq 3-finger gripper, 2.3 kg (table 4-4). Tool frame (TCP) at the centre between the
# fingertips in fingertip grip (thesis §4.1.3 uses fingertip grip), 0.20 m along the flange z axis
# (assumed from the gripper's size, Fig. 4.8 gives no number we can read). COM 0.08 m out and
# inertia of a 70 mm x 160 mm cylinder (assumed).
tool:
  xyz: [0.0, 0.0, 0.20]
  rpy_deg: [0.0, 0.0, 0.0]
  mass: 2.3
  com: [0.0, 0.0, 0.08]
  inertia: [0.00772, 0.00772, 0.00564, 0, 0, 0]
