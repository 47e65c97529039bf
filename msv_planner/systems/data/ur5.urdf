<?xml version="1.0"?>
<!--
  UR5 (Universal Robots) for msv_planner: kinematics from the published DH parameters
    d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823 (m),
  laid out like ur_description's ur5_robot.urdf: the shoulder offset d4 is split along the
  joint axes as 0.13585 - 0.1197 + 0.093 = 0.10915, so tool0 has the DH forward kinematics
  (checked in test/test_3d.py) and every link frame sits on its joint axis.
  Joint limits +-2 pi on all six joints.
  Collision shapes: one box per link circumscribing the link's cylinder (square section 2 r, r from
  the ur_description collision meshes: 0.06 shoulder and upper arm, 0.05 forearm, 0.045 / 0.045 / 0.04
  wrists). Boxes rather than cylinders: a cylinder becomes a 24-sided prism (92 triangles) and makes
  the symbolic F and its Hessian about 8 times larger. base_link is fixed: it sweeps nothing.
-->
<robot name="ur5">
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.043" rpy="0 0 0"/>
      <geometry><box size="0.15 0.15 0.086"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.135"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="upper_arm_link">
    <collision>
      <origin xyz="0 0 0.2125" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.545"/></geometry>
    </collision>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="forearm_link">
    <collision>
      <origin xyz="0 0 0.18625" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.49"/></geometry>
    </collision>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="wrist_1_link">
    <collision>
      <origin xyz="0 0.09 0" rpy="1.5707963267948966 0 0"/>
      <geometry><box size="0.09 0.09 0.086"/></geometry>
    </collision>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="wrist_2_link">
    <collision>
      <origin xyz="0 0 0.091" rpy="0 0 0"/>
      <geometry><box size="0.09 0.09 0.084"/></geometry>
    </collision>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0 0.0645 0" rpy="1.5707963267948966 0 0"/>
      <geometry><box size="0.08 0.08 0.035"/></geometry>
    </collision>
  </link>
  <joint name="tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0.0823 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
