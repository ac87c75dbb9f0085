%YAML:1.0
---
camera: webcam
parent: flange
T_flange_camera: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [ 1., 0., 0., 0.01, 0., 1., 0., 0., 0., 0., 1., 0.02,
       0., 0., 0., 1. ]
rms_px: 0.3
views: 12
