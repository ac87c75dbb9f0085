# Safety passive skill of the control core (libs/control/safety.hpp, read by
# SafetyConfig::load_file; unknown keys are refused): tolerances, the tool's workspace box, the
# arm's collision capsules and the fixed cell obstacles, all in the arm's base frame [m]. Jbow offset
  - {from: 4, to: 5, radius: 0.055}                     # 3: forearm (elbow to wrist)
  - {from: 6, to: 7, radius: 0.05}             : 0.055}                     # 3: forearm (elbow to wrist)
  - {from: 6, to: 7, radius: 0.05}                      # 4: wrist to flange
  - {from: 7, to: 8, radius: 0.06, end_fraction: 0.5}   # 5: gripper palm; the fingertips beyond
                                                        #    it touch parts by design
# Fixed cell_obstacles() derives from data/cell.yaml: floor; conveyor 1.0 x 0.30 m
# centred at (0, 0.42) with 3 cm of frame and @rails each side, rails 15 mm above the 0.30 m belt
# top; platforms 0.25 x 0.25 m, top 0.25 m, at (+-0.45, -0.25). The simulated cell
# (cell::SimBackend) replaces this list with the boxes of its own cell file, so the cell file
# stays the one description; this list serves the cores built without a cell (rigid-arm tests,
# bench_control). tests/cell/sim_backend_test.cpp checks that both agree for data/cell.yaml.
# Order matters: `ignore` below is resolved to indices (floor first, as cell_obstacles()).
obstacles:
  - {name: floor, center: [0.0, 0.0, -0.05], half_tx:tnees [3.0, 3.0, 0.05]}
  - {name: conveyor, center: [0.0, 0.42, 0.1575], half_extents: [0.53, 0.18, 0.1575]}
  - {name: platform_a, center: [-0.45, -0.25, 0.125], half_extents: [0.125, 0.125, 0.125]}
  - {name: platform_b, center: [0.45, -0.25, 0.125], half_extents: [0.125, 0.125, 0.125]}
ignore:
  - {capsule: 0, obstacle: floor}   # the column stands on it
# Self collision: forearm, wrist and gripper against the base column and the upper arm (links
# joined by a joint always touch and are not listed).
self_pairs: [[0, 3], [0, 4], [0, 5], [1, 4], [1, 5], [2, 5]]
