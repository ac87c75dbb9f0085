# `trackpick devices check` on devices that are not there: each one is reported, none hangs.
devices:
  gripper: {backend: robotiq_modbus, host: 127.0.0.1, port: 1, response_timeout_s: 0.2}
  conveyor: {backend: modbus_plc, host: 127.0.0.1, port: 1, response_timeout_s: 0.2}
  webcam: {backend: v4l2, source: /nonexistent/img_%04d.png}
