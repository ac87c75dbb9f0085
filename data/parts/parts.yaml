# The part types of the cell. `trackpick parts add FILE` adds a part from its mesh (STL, PLY,
# OBJ); `trackpick sim parts` rewrites the three built-in thesis parts (225-350 g, thesis §4.1;
# 20-155 mm, Table 4-4; aluminium assumed) and keeps the others. Frames: part origin on the
# bottom face; stable poses from the convex hull and the centre of mass (quasi-static), with
# the probability of each under a random drop; quat_wxyz is R_rest_part (rest frame z up).
# Format: docs/configuration.md.
parts:
  - name: bracket
    mesh: bracket.stl
    density_kg_m3: 2700.0
    mass_kg: 0.28771
    com_m: [-0.015284, 0.000000, 0.019716]
    extent_m: [0.090000, 0.060000, 0.070000]
    rgb: [0.850, 0.250, 0.150]
    pieces:
      - {kind: box, size_m: [0.045000, 0.030000, 0.006000], position_m: [0.000000, 0.000000, 0.006000], quat_wxyz: [1.000000000, 0.000000000, 0.000000000, 0.000000000]}
      - {kind: box, size_m: [0.006000, 0.030000, 0.029000], position_m: [-0.039000, 0.000000, 0.041000], quat_wxyz: [1.000000000, 0.000000000, 0.000000000, 0.000000000]}
    stable_poses:
      - {quat_wxyz: [1.000000000, 0.000000000, 0.000000000, 0.000000000], origin_height_m: -0.000000, com_height_m: 0.019716, support_area_m2: 0.0054000, margin_m: 0.02972, class: 0, drop_probability: 0.2687}
      - {quat_wxyz: [0.707106781, 0.000000000, -0.707106781, 0.000000000], origin_height_m: 0.045000, com_height_m: 0.029716, support_area_m2: 0.0042000, margin_m: 0.01972, class: 1, drop_probability: 0.1690}
      - {quat_wxyz: [0.314275082, 0.000000000, 0.949331961, -0.000000000], origin_height_m: 0.036481, com_height_m: 0.029780, support_area_m2: 0.0058320, margin_m: 0.03000, class: 2, drop_probability: 0.2342}
      - {quat_wxyz: [0.707106781, 0.707106781, 0.000000000, -0.000000000], origin_height_m: 0.030000, com_height_m: 0.030000, support_area_m2: 0.0040380, margin_m: 0.01972, class: 3, drop_probability: 0.1641}
      - {quat_wxyz: [0.707106781, -0.707106781, 0.000000000, 0.000000000], origin_height_m: 0.030000, com_height_m: 0.030000, support_area_m2: 0.0040380, margin_m: 0.01972, class: 3, drop_probability: 0.1641}
  - name: hub
    mesh: hub.stl
    density_kg_m3: 2700.0
    mass_kg: 0.33437
    com_m: [0.000000, 0.000000, 0.020194]
    extent_m: [0.084000, 0.084000, 0.055000]
    rgb: [0.200, 0.450, 0.900]
    pieces:
      - {kind: cylinder, size_m: [0.042000, 0.005000, 0.000000], position_m: [0.000000, 0.000000, 0.005000], quat_wxyz: [1.000000000, 0.000000000, 0.000000000, 0.000000000]}
      - {kind: cylinder, size_m: [0.022000, 0.022500, 0.000000], position_m: [0.000000, 0.000000, 0.032500], quat_wxyz: [1.000000000, 0.000000000, 0.000000000, 0.000000000]}
    stable_poses:
      - {quat_wxyz: [1.000000000, -0.000000000, 0.000000000, 0.000000000], origin_height_m: -0.000000, com_height_m: 0.020194, support_area_m2: 0.0055329, margin_m: 0.04195, class: 0, drop_probability: 0.7857}
      - {quat_wxyz: [0.000000000, -1.000000000, 0.000000000, 0.000000000], origin_height_m: 0.055000, com_height_m: 0.034806, support_area_m2: 0.0015181, margin_m: 0.02197, class: 1, drop_probability: 0.2143}
  - name: hexbar
    mesh: hexbar.stl
    density_kg_m3: 2700.0
    mass_kg: 0.24243
    com_m: [0.000000, 0.000000, 0.018000]
    extent_m: [0.080000, 0.041569, 0.036000]
    rgb: [0.950, 0.800, 0.150]
    pieces:
      - {kind: hex_prism, size_m: [0.018000, 0.040000, 0.000000], position_m: [0.000000, 0.000000, 0.018000], quat_wxyz: [0.707106781, 0.000000000, 0.707106781, 0.000000000]}
    stable_poses:
      - {quat_wxyz: [0.000000000, -1.000000000, 0.000000000, 0.000000000], origin_height_m: 0.036000, com_height_m: 0.018000, support_area_m2: 0.0016628, margin_m: 0.01039, class: 0, drop_probability: 0.1507}
      - {quat_wxyz: [0.499999998, 0.866025405, 0.000000000, -0.000000000], origin_height_m: 0.027000, com_height_m: 0.018000, support_area_m2: 0.0016628, margin_m: 0.01039, class: 0, drop_probability: 0.1507}
      - {quat_wxyz: [0.499999998, -0.866025405, 0.000000000, 0.000000000], origin_height_m: 0.027000, com_height_m: 0.018000, support_area_m2: 0.0016628, margin_m: 0.01039, class: 0, drop_probability: 0.1507}
      - {quat_wxyz: [1.000000000, -0.000000000, 0.000000000, 0.000000000], origin_height_m: -0.000000, com_height_m: 0.018000, support_area_m2: 0.0016628, margin_m: 0.01039, class: 0, drop_probability: 0.1507}
      - {quat_wxyz: [0.866025405, -0.499999998, 0.000000000, 0.000000000], origin_height_m: 0.009000, com_height_m: 0.018000, support_area_m2: 0.0016628, margin_m: 0.01039, class: 0, drop_probability: 0.1507}
      - {quat_wxyz: [0.866025405, 0.499999998, 0.000000000, 0.000000000], origin_height_m: 0.009000, com_height_m: 0.018000, support_area_m2: 0.0016628, margin_m: 0.01039, class: 0, drop_probability: 0.1507}
      - {quat_wxyz: [0.707106781, -0.000000000, -0.707106781, 0.000000000], origin_height_m: 0.040000, com_height_m: 0.040000, support_area_m2: 0.0011224, margin_m: 0.01800, class: 1, drop_probability: 0.0479}
      - {quat_wxyz: [0.707106781, 0.000000000, 0.707106781, -0.000000000], origin_height_m: 0.040000, com_height_m: 0.040000, support_area_m2: 0.0011224, margin_m: 0.01800, class: 1, drop_probability: 0.0479}
