# Teach script for `trackpick teach --script` (cell/teach.hpp): an operator's pushes at the tool
# replaced by forces [N] and torques [N m] in the robot base frame over time. The HandGuide skill
# follows them (translation mode: position follows, orientation held; rotation mode: the
# reverse); `record` waits until the arm is at rest and saves the pose under its name.
mode: translation
steps:
  - {wait_s: 0.2}
  - {push: [-30, 0, 0], for_s: 0.5}     # towards -x (the cell's start pose is near full reach in +x)
  - {wait_s: 0.8}
  - {record: pushed_x}
  - {push: [0, -25, 15], for_s: 0.4}     # back from the belt and up
  - {wait_s: 0.8}
  - {record: raised}
  - {mode: rotation}
  - {twist: [0, 0, 2.5], for_s: 0.4}    # turn the tool about the vertical
  - {wait_s: 0.8}
  - {record: turned}
