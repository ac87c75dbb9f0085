<?xml version="1.0"?>
<!--
  Universal Robots UR5e, 6 revolute joints, with the cell's Robotiq 3-finger gripper on the flange.

  Sources (public data; every number below is from one of them or marked "assumed"):
  [DH]  Universal Robots, "DH parameters for calculations of kinematics and dynamics" (support
        article, UR5e row): standard D-H a = [0, -0.425, -0.3922, 0, 0, 0] m,
        d = [0.1625, 0, 0, 0.1333, 0.0997, 0.0996] m, alpha = [90, 0, 0, 90, -90, 0] deg;
        link masses [3.761, 8.058, 2.846, 1.37, 1.3, 0.365] kg; centres of mass in the D-H link
        frames [0, -0.02561, 0.00193], [0.2125, 0, 0.11336], [0.15, 0, 0.0265],
        [0, -0.0018, 0.01634], [0, 0.0018, 0.01634], [0, 0, -0.001159] m.
  [DS]  Universal Robots, UR5e technical specifications (data sheet): working range +-360 deg and
        maximum speed 180 deg/s on every joint, payload 5 kg, reach 850 mm, TCP speed 1 m/s.
  [ROS] Universal Robots' ROS description (ur_description, config/ur5e/joint_limits.yaml): joint
        efforts 150 N m (base, shoulder, elbow: size-3 joints) and 28 N m (wrists: size-1 joints);
        the elbow limited to +-180 deg there (the arm would hit itself beyond).
  Assumed (not published): link inertias (solid cylinders of the link's size about its centre of
  mass), joint acceleration and jerk limits, viscous damping and static friction (simulation).

  Frames. Link i is the D-H frame i-1 turned by joint i (so every joint turns about its own z);
  the joint i+1 origin is D-H Tz(d_i) Tx(a_i) Rx(alpha_i) in link i, centres of mass are moved
  into link i the same way. Joint 6's origin is shifted by d6 along its own axis, so link 6 is the
  D-H flange frame. Gripper (Robotiq 3-finger, 2.3 kg, as data/robot/iceira_arm_one.yaml's tool):
  fixed on the flange, TCP 0.20 m out along the flange z axis.
-->
<robot name="ur5e">
  <link name="base_link"/>
  <link name="shoulder_link">
    <inertial><origin xyz="0 -0.00193 0.13689"/><mass value="3.761"/>
      <inertia ixx="0.01044" ixy="0" ixz="0" iyy="0.01044" iyz="0" izz="0.00677"/></inertial>
  </link>
  <link name="upper_arm_link">
    <inertial><origin xyz="-0.2125 0 0.11336"/><mass value="8.058"/>
      <inertia ixx="0.0145" ixy="0" ixz="0" iyy="0.1285" iyz="0" izz="0.1285"/></inertial>
  </link>
  <link name="forearm_link">
    <inertial><origin xyz="-0.2422 0 0.0265"/><mass value="2.846"/>
      <inertia ixx="0.00356" ixy="0" ixz="0" iyy="0.03826" iyz="0" izz="0.03826"/></inertial>
  </link>
  <link name="wrist_1_link">
    <inertial><origin xyz="0 -0.01634 0.1315"/><mass value="1.37"/>
      <inertia ixx="0.00234" ixy="0" ixz="0" iyy="0.00234" iyz="0" izz="0.00139"/></inertial>
  </link>
  <link name="wrist_2_link">
    <inertial><origin xyz="0 0.01634 0.0979"/><mass value="1.3"/>
      <inertia ixx="0.00222" ixy="0" ixz="0" iyy="0.00222" iyz="0" izz="0.00132"/></inertial>
  </link>
  <link name="wrist_3_link">
    <inertial><origin xyz="0 0 -0.001159"/><mass value="0.365"/>
      <inertia ixx="0.000173" ixy="0" ixz="0" iyy="0.000173" iyz="0" izz="0.000292"/></inertial>
  </link>
  <link name="gripper">
    <inertial><origin xyz="0 0 0.08"/><mass value="2.3"/>
      <inertia ixx="0.00772" ixy="0" ixz="0" iyy="0.00772" iyz="0" izz="0.00564"/></inertial>
  </link>
  <link name="tool0"/>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="150" velocity="3.141593"/>
    <dynamics damping="2.0" friction="1.0"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0 0.1625" rpy="1.570796 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="150" velocity="3.141593"/>
    <dynamics damping="2.0" friction="1.0"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.141593" upper="3.141593" effort="150" velocity="3.141593"/>
    <dynamics damping="2.0" friction="1.0"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="28" velocity="3.141593"/>
    <dynamics damping="0.5" friction="0.3"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0 0.1333" rpy="1.570796 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="28" velocity="3.141593"/>
    <dynamics damping="0.5" friction="0.3"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0.0996 0.0997" rpy="-1.570796 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="28" velocity="3.141593"/>
    <dynamics damping="0.5" friction="0.3"/>
  </joint>
  <joint name="gripper_mount" type="fixed">
    <parent link="wrist_3_link"/><child link="gripper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="tcp" type="fixed">
    <parent link="gripper"/><child link="tool0"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
  </joint>

  <!-- trackpick's data a URDF has no element for (libs/robot load_urdf.cpp): the home posture
       (tool down over the belt downstream of the light sensor, clear of the part the Kinect
       looks at; assumed), the acceleration and jerk limits (assumed), the TCP speed limit [DS]
       and the payload: 5 kg [DS] less the 2.3 kg gripper. -->
  <trackpick home_deg="-120 -100 80 -70 -90 0"
             max_acceleration="4 4 4 6 6 6" max_jerk="40 40 40 60 60 60"
             max_tool_speed="1.0" max_payload="2.7"/>
</robot>
