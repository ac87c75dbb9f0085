robot:
  file: robot/iceira_arm_one.yaml
