sequence:
  initial_q_deg: [0, 10, 0, -90, 0, 80, 0]
  place:
    - {type: hub, platform: nowhere, xy_m: [0, 0]}
