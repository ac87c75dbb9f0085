# Safety passive skill of the control core (libs/control/safety.hpp, read by
# SafetyConfig::load_file; unknown keys are refused): tolerances, the tool's workspace box, the
# arm's collision capsules and the fixed cell obstacles, all in the arm's base frame [m]. Joint
# position/velocity/torque limits come from data/robot/iceira_arm_one.yaml (tables 4-2, 4-3);
# the following-error bounds are FollowingErrorConfig defaults (control/joint_controller.hpp),
# not read from here. Every number here is assumed (the thesis gives none); reasons inline.
position_margin_deg: 1.0      # position fault 1 deg before the joint stop (table 4-2 limits), assumed;
                              # a joint moving toward a limit faults once the controlled stop from
                              # its reference (jerk-limited, at the stop's limits) would end closer
stop_reaction_ms: 2           # that stop may start this much after the checked reference (threads:
                              # the passive tick's age + the RT cycle that latches it), assumed
velocity_tolerance: 0.05      # 5 % over max velocity tolerated (tracking noise), assumed
torque_tolerance: 0.10        # measured torque 10 % over the continuous limit (table 4-3), assumed
saturation_max_ms: 100        # clipped torque held this long = torque fault (1 cycle = 1 ms), assumed
workspace:                    # tool centre point box (now and at the end of the stopping course);
                              # ~0.9 m envelope of table 4-1 plus tool; z above the floor
  min: [-1.0, -1.0, 0.05]
  max: [1.0, 1.0, 1.45]
collision_margin: 0.01        # clearance below which a collision is flagged, now or on the stopping
                              # course (joints braking at their max acceleration), assumed
# Arm points: 0 base, 1..7 link frame origins (D-H), 8 tool centre point. Radii assumed from the
# drive sizes (RE50 motors + harmonic drives, Fig. 4.4) and the gripper (Fig. 4.8).
capsules:
  - {from: 0, to: 1, radius: 0.08}                      # 0: base column to the shoulder
  - {from: 2, to: 3, radius: 0.065}                     # 1: upper arm (shoulder to elbow)
  - {from: 3, to: 4, radius: 0.06}                      # 2: elbow offset
  - {from: 4, to: 5, radius: 0.055}                     # 3: forearm (elbow to wrist)
  - {from: 6, to: 7, radius: 0.05}                      # 4: wrist to flange
  - {from: 7, to: 8, radius: 0.06, end_fraction: 0.5}   # 5: gripper palm; the fingertips beyond
                                                        #    it touch parts by design
# Fixed cell in the base frame (the arm base stands at the world origin, data/robot's `base`),
# the boxes cell::cell_obstacles() derives from data/cell.yaml: floor; conveyor 1.0 x 0.30 m
# centred at (0, 0.42) with 3 cm of frame and rails each side, rails 15 mm above the 0.30 m belt
# top; platforms 0.25 x 0.25 m, top 0.25 m, at (+-0.45, -0.25). The simulated cell
# (cell::SimBackend) replaces this list with the boxes of its own cell file, so the cell file
# stays the one description; this list serves the cores built without a cell (rigid-arm tests,
# bench_control). tests/cell/sim_backend_test.cpp checks that both agree for data/cell.yaml.
# Order matters: `ignore` below is resolved to indices (floor first, as cell_obstacles()).
obstacles:
  - {name: floor, center: [0.0, 0.0, -0.05], half_extents: [3.0, 3.0, 0.05]}
  - {name: conveyor, center: [0.0, 0.42, 0.1575], half_extents: [0.53, 0.18, 0.1575]}
  - {name: platform_a, center: [-0.45, -0.25, 0.125], half_extents: [0.125, 0.125, 0.125]}
  - {name: platform_b, center: [0.45, -0.25, 0.125], half_extents: [0.125, 0.125, 0.125]}
ignore:
  - {capsule: 0, obstacle: floor}   # the column stands on it
# Self collision: forearm, wrist and gripper against the base column and the upper arm (links
# joined by a joint always touch and are not listed).
self_pairs: [[0, 3], [0, 4], [0, 5], [1, 4], [1, 5], [2, 5]]
