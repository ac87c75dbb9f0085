# Operation database (thesis §5.4): one taught grasp per part type and stable pose (index into
# data/parts/parts.yaml stable_poses), bound to the part frame. Tool frame: z = approach (down onto
# the resting part), basic/pinch fingers close along tool x, scissor along tool y. The grasps are
# the ones taught for the sim gripper test (tests/sim/gripper_test.cpp): grasp centre and closing
# axis per stable-pose class, the tool centre raised to >= 23 mm above the resting plane so the
# 40 mm pads stay off the belt. Forces assumed: 40 N, within table 4-4 (15-60 N); approach 0.10 m
# assumed (tool-down reach ends ~0.43 m). See libs/grasp/include/trackpick/grasp/operation_db.hpp.
grasps:
  - part: bracket   # pose 0 (class 0): flat on its base: the upright between the scissor pads (60 mm)
    stable_pose: 0
    position: [-0.0390, 0.0000, 0.0410]
    rpy_deg: [180.000, 0.000, 180.000]
    mode: scissor
    opening_m: 0.110
    force_n: 40
    approach_m: 0.06
    symmetry_order: 2
  - part: bracket   # pose 1 (class 1): on the upright back: the base plate sides (60 mm)
    stable_pose: 1
    position: [0.0000, 0.0000, 0.0060]
    rpy_deg: [0.000, -89.998, 0.000]
    mode: scissor
    opening_m: 0.110
    force_n: 40
    approach_m: 0.06
    symmetry_order: 2
  - part: bracket   # pose 2 (class 2): leaning on its hull face: the base plate sides
    stable_pose: 2
    position: [-0.0100, 0.0000, 0.0060]
    rpy_deg: [0.000, 36.634, 0.000]
    mode: scissor
    opening_m: 0.110
    force_n: 40
    approach_m: 0.06
    symmetry_order: 2
  - part: bracket   # pose 3 (class 3): on its side: the upright end to end (70 mm)
    stable_pose: 3
    position: [-0.0390, 0.0000, 0.0350]
    rpy_deg: [90.000, 0.000, 0.000]
    mode: scissor
    opening_m: 0.110
    force_n: 40
    approach_m: 0.06
    symmetry_order: 2
  - part: bracket   # pose 4 (class 3): on its side: the upright end to end (70 mm)
    stable_pose: 4
    position: [-0.0390, 0.0000, 0.0350]
    rpy_deg: [90.000, 0.000, 180.000]
    mode: scissor
    opening_m: 0.110
    force_n: 40
    approach_m: 0.06
    symmetry_order: 2
  - part: hub   # pose 0 (class 0): upright: around the hub (44 mm); round about the approach axis
    stable_pose: 0
    position: [0.0000, 0.0000, 0.0330]
    rpy_deg: [180.000, 0.000, 0.000]
    mode: pinch
    opening_m: 0.100
    force_n: 40
    approach_m: 0.06
    symmetry_order: 0
  - part: hub   # pose 1 (class 1): inverted: the flange rim (84 mm); round about the approach axis
    stable_pose: 1
    position: [0.0000, 0.0000, 0.0050]
    rpy_deg: [0.000, 0.000, 0.000]
    mode: basic
    opening_m: 0.155
    force_n: 40
    approach_m: 0.06
    symmetry_order: 0
  - part: hexbar   # pose 0 (class 0): lying: the end faces (80 mm)
    stable_pose: 0
    position: [0.0000, 0.0000, 0.0130]
    rpy_deg: [0.000, 0.000, 0.000]
    mode: pinch
    opening_m: 0.155
    force_n: 40
    approach_m: 0.06
    symmetry_order: 2
  - part: hexbar   # pose 1 (class 0): lying: the end faces (80 mm)
    stable_pose: 1
    position: [0.0000, 0.0043, 0.0155]
    rpy_deg: [60.000, 0.000, 0.000]
    mode: pinch
    opening_m: 0.155
    force_n: 40
    approach_m: 0.06
    symmetry_order: 2
  - part: hexbar   # pose 2 (class 0): lying: the end faces (80 mm)
    stable_pose: 2
    position: [0.0000, -0.0043, 0.0155]
    rpy_deg: [-60.000, 0.000, 0.000]
    mode: pinch
    opening_m: 0.155
    force_n: 40
    approach_m: 0.06
    symmetry_order: 2
  - part: hexbar   # pose 3 (class 0): lying: the end faces (80 mm)
    stable_pose: 3
    position: [0.0000, 0.0000, 0.0230]
    rpy_deg: [180.000, 0.000, 0.000]
    mode: pinch
    opening_m: 0.155
    force_n: 40
    approach_m: 0.06
    symmetry_order: 2
  - part: hexbar   # pose 4 (class 0): lying: the end faces (80 mm)
    stable_pose: 4
    position: [0.0000, -0.0043, 0.0205]
    rpy_deg: [-120.000, 0.000, 0.000]
    mode: pinch
    opening_m: 0.155
    force_n: 40
    approach_m: 0.06
    symmetry_order: 2
  - part: hexbar   # pose 5 (class 0): lying: the end faces (80 mm)
    stable_pose: 5
    position: [0.0000, 0.0043, 0.0205]
    rpy_deg: [120.000, 0.000, 0.000]
    mode: pinch
    opening_m: 0.155
    force_n: 40
    approach_m: 0.06
    symmetry_order: 2
  - part: hexbar   # pose 6 (class 1): standing: across flats (36 mm); hexagonal about the approach axis
    stable_pose: 6
    position: [0.0000, 0.0000, 0.0180]
    rpy_deg: [0.000, -90.000, 0.000]
    mode: pinch
    opening_m: 0.090
    force_n: 60   # the standing bar (80 mm tall, 36 mm across flats) needs the full force through the 1 m/s transfer
    approach_m: 0.06
    symmetry_order: 6
  - part: hexbar   # pose 7 (class 1): standing: across flats (36 mm); hexagonal about the approach axis
    stable_pose: 7
    position: [0.0000, 0.0000, 0.0180]
    rpy_deg: [180.000, -90.000, 0.000]
    mode: pinch
    opening_m: 0.090
    force_n: 60   # the standing bar (80 mm tall, 36 mm across flats) needs the full force through the 1 m/s transfer
    approach_m: 0.06
    symmetry_order: 6
