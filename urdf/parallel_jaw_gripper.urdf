<?xml version="1.0"?>
<!--
  Two-finger parallel-jaw gripper of the jammed-finger experiment (Salganicoff 1993, 3.1).

  Frames: gripper_base has z along the approach direction (out of the palm) and
  y across the jaws. Each finger slides along y on a prismatic joint; joint
  position 0 is fully open, the upper limit is where the finger pad reaches the
  centre line. The jaw opening (widest object the jaws close on) is the sum of
  the two finger travels: 2 x 0.019 m = 0.038 m. The simulated gripper node reads
  it from these limits.
-->
<robot name="parallel_jaw_gripper">
  <link name="gripper_base">
    <visual>
      <geometry><box size="0.03 0.09 0.02"/></geometry>
    </visual>
    <collision>
      <geometry><box size="0.03 0.09 0.02"/></geometry>
    </collision>
    <inertial>
      <mass value="0.3"/>
      <inertia ixx="2.1e-4" ixy="0" ixz="0" iyy="3.3e-5" iyz="0" izz="2.3e-4"/>
    </inertial>
  </link>

  <link name="left_finger">
    <visual>
      <origin xyz="0 0.004 0.025"/>
      <geometry><box size="0.02 0.008 0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0.004 0.025"/>
      <geometry><box size="0.02 0.008 0.05"/></geometry>
    </collision>
    <inertial>
      <mass value="0.02"/>
      <inertia ixx="4.3e-6" ixy="0" ixz="0" iyy="4.8e-6" iyz="0" izz="7.7e-7"/>
    </inertial>
  </link>

  <link name="right_finger">
    <visual>
      <origin xyz="0 -0.004 0.025"/>
      <geometry><box size="0.02 0.008 0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.004 0.025"/>
      <geometry><box size="0.02 0.008 0.05"/></geometry>
    </collision>
    <inertial>
      <mass value="0.02"/>
      <inertia ixx="4.3e-6" ixy="0" ixz="0" iyy="4.8e-6" iyz="0" izz="7.7e-7"/>
    </inertial>
  </link>

  <!-- Open: left pad at y = -0.019 m, right pad at y = +0.019 m; each closes by 0.019 m. -->
  <joint name="left_finger_joint" type="prismatic">
    <parent link="gripper_base"/>
    <child link="left_finger"/>
    <origin xyz="0 -0.019 0.01"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.019" effort="40.0" velocity="0.05"/>
  </joint>

  <joint name="right_finger_joint" type="prismatic">
    <parent link="gripper_base"/>
    <child link="right_finger"/>
    <origin xyz="0 0.019 0.01"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.019" effort="40.0" velocity="0.05"/>
  </joint>
</robot>
