fx: 525
fy: 525
cx: 319.5
cy: 239.5
width: 640
height: 480
depth_unit: mm
T_base_camera:
  position: [0.5, 0, 1.2]
  rotvec: [3.14159, 0, 0]
working_area:
  min: [0.2, -0.4, -0.05]
  max: [0.9, 0.4, 0.3]
