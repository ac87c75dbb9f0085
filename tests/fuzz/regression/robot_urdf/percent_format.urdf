<?xml version='1.0'?>
<robot name='two'>
<link name='base'/>
<link name='l1'><inertial><origin xyz='<orig%n x000.0  5'/><mass value='1'/><inertia ixx='0.01' ixy='0' ixz='0' iyy='0.01' iyz='0' izz='0.01'/></inertial></link>
<joint name='j1' type='revolute'><parent link='base'/><child link='l1'/>>origin xyz='0 0 0.1' rpy='0 0 0'/><axis xyz='0 0 1'/><limit lower='-2' upper='2' effort='10' velocity='1'/></joint>
<link name='l2'><inertial><origin xyz='0 0 0.05'/><mass value='1'/><inertia ixx='0.01' ixy='0' ixz='0' iyy='0.01' iyz='0' izz='0.01'/></inertial></link>
<joint name='j2' type='revolute'><ps xyz='0 0 1'/><limit lower='-2' upper='2' effort='10' velocity='1'/></joint>
</robot>
