<?xml version="1.0"?>
<!--
  The inspector: a second spatial (6-DOF) spacecraft, with a four-joint arm (docs/method.md,
  section 12.4; scenario `inspector4`). It is written as a user would write their own model: a
  URDF whose root link (`hub`) floats free, with no base joints. The spatial vehicle gives the hub
  its six coordinates (three prismatic joints along world x, y, z, then yaw, pitch and roll) when
  it loads the file, and finds everything else by the names the scenario gives (base_body: hub,
  arm_joints, tool_frame: tool, mount_frame: mount).

  Hub: a 0.50 m x 0.36 m x 0.30 m box (x along the arm side, the line of sight), 24.0 kg at its
  centre, principal inertia (m/12)(b^2 + c^2) per axis: [0.4392, 0.68, 0.7592] kg m^2. Solar
  panels lie flat on the +-y faces (inside the bounding radius); a strip marks the +x face.

  Mount M: the `mount` link, welded to the hub at [0.28, 0, 0], the top of a 3 cm pedestal on the
  +x face (0.3 kg). The mount offset p_BM = [0.28, 0, 0] m is read from this frame.

  Arm, proximal first: shoulder_yaw (axis z, at M), shoulder_pitch (axis y, at M), elbow_pitch
  (axis y) and wrist_pitch (axis y), all revolute, limits +-170 deg, effort 0.3 N m (actuated
  through the transmissions below). Shoulder housing 0.2 kg; upper arm 0.22 m (0.6 kg), forearm
  0.20 m (0.45 kg), hand 0.12 m with the gripper (0.25 kg) to the tool point (link `tool`, its +x
  the gripper axis). Links are thin rods along their +x axis, I = m L^2 / 12 across (1e-6 kg m^2
  along). Reach 0.54 m. With the wrist, the gripper axis can lie along the line of sight at the
  grasp: the yaw axis passes through M, so the line of sight lies in the arm's plane.

  Stowed pose (spacecraft.stowed_joints_deg [0, -90, -90, 0]): the upper arm straight up from the
  mount, the forearm and hand folded back over the top deck, 7 cm above it; the tool point at
  [-0.04, 0, 0.22] m in the hub frame. Every part stays within 0.377 m of the hub centre (the
  elbow housing's outer edge; the hub's corners are 0.343 m out): the scenario's bounding radius
  is 0.40 m.

  Collision geometry (the grasp IK's self-collision check): the hull, the pedestal, the shoulder
  housing, the upper arm from 6 cm out, the elbow housing and the forearm from 3 cm out, one box
  around the hand. Stowed, the closest pair (upper arm and the hull's +x face) is 1.5 cm apart.
-->
<robot name="inspector_spacecraft">
  <material name="hull_white"><color rgba="0.88 0.88 0.9 1"/></material>
  <material name="panel_blue"><color rgba="0.12 0.22 0.6 1"/></material>
  <material name="marker_orange"><color rgba="0.9 0.45 0.1 1"/></material>
  <material name="joint_grey"><color rgba="0.3 0.3 0.32 1"/></material>
  <material name="arm_teal"><color rgba="0.1 0.65 0.65 1"/></material>
  <material name="hand_dark"><color rgba="0.18 0.18 0.2 1"/></material>

  <link name="hub">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="24.0"/>
      <inertia ixx="0.4392" iyy="0.68" izz="0.7592" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual name="hull">
      <geometry><box size="0.5 0.36 0.3"/></geometry>
      <material name="hull_white"/>
    </visual>
    <visual name="panel_left">
      <origin xyz="-0.02 0.1825 0"/>
      <geometry><box size="0.4 0.005 0.24"/></geometry>
      <material name="panel_blue"/>
    </visual>
    <visual name="panel_right">
      <origin xyz="-0.02 -0.1825 0"/>
      <geometry><box size="0.4 0.005 0.24"/></geometry>
      <material name="panel_blue"/>
    </visual>
    <visual name="arm_face_marker">
      <origin xyz="0.2515 0 -0.1"/>
      <geometry><box size="0.003 0.3 0.04"/></geometry>
      <material name="marker_orange"/>
    </visual>
    <collision name="hull">
      <geometry><box size="0.5 0.36 0.3"/></geometry>
    </collision>
  </link>

  <link name="mount">
    <inertial>
      <origin xyz="-0.015 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000135" iyy="0.0000900" izz="0.0000900" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual name="pedestal">
      <origin xyz="-0.015 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.03"/></geometry>
      <material name="joint_grey"/>
    </visual>
    <collision name="pedestal">
      <origin xyz="-0.015 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.028"/></geometry>
    </collision>
  </link>
  <joint name="mount_weld" type="fixed">
    <parent link="hub"/>
    <child link="mount"/>
    <origin xyz="0.28 0 0"/>
  </joint>

  <link name="shoulder">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.0000729" iyy="0.0000729" izz="0.0000625" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual name="shoulder_housing">
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
      <material name="joint_grey"/>
    </visual>
    <collision name="shoulder_housing">
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_yaw" type="revolute">
    <parent link="mount"/>
    <child link="shoulder"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="0.3" velocity="1.0"/>
  </joint>

  <link name="upper_arm">
    <inertial>
      <origin xyz="0.11 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.000001" iyy="0.00242" izz="0.00242" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual name="link">
      <origin xyz="0.11 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.22"/></geometry>
      <material name="arm_teal"/>
    </visual>
    <collision name="link">
      <origin xyz="0.14 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.16"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="shoulder"/>
    <child link="upper_arm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="0.3" velocity="1.0"/>
  </joint>

  <link name="forearm">
    <inertial>
      <origin xyz="0.10 0 0"/>
      <mass value="0.45"/>
      <inertia ixx="0.000001" iyy="0.0015" izz="0.0015" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual name="elbow_housing">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.02" length="0.04"/></geometry>
      <material name="joint_grey"/>
    </visual>
    <collision name="elbow_housing">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.02" length="0.04"/></geometry>
    </collision>
    <visual name="link">
      <origin xyz="0.10 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.013" length="0.20"/></geometry>
      <material name="arm_teal"/>
    </visual>
    <collision name="link">
      <origin xyz="0.115 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.013" length="0.17"/></geometry>
    </collision>
  </link>
  <joint name="elbow_pitch" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.22 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="0.3" velocity="1.0"/>
  </joint>

  <link name="hand">
    <inertial>
      <origin xyz="0.06 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.000001" iyy="0.0003" izz="0.0003" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual name="wrist_housing">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.016" length="0.035"/></geometry>
      <material name="joint_grey"/>
    </visual>
    <visual name="palm">
      <origin xyz="0.04 0 0"/>
      <geometry><box size="0.03 0.06 0.025"/></geometry>
      <material name="hand_dark"/>
    </visual>
    <visual name="finger_left">
      <origin xyz="0.09 0.025 0"/>
      <geometry><box size="0.06 0.007 0.018"/></geometry>
      <material name="hand_dark"/>
    </visual>
    <visual name="finger_right">
      <origin xyz="0.09 -0.025 0"/>
      <geometry><box size="0.06 0.007 0.018"/></geometry>
      <material name="hand_dark"/>
    </visual>
    <collision name="hand">
      <origin xyz="0.07 0 0"/>
      <geometry><box size="0.09 0.06 0.025"/></geometry>
    </collision>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0.20 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="0.3" velocity="1.0"/>
  </joint>

  <link name="tool"/>
  <joint name="tool_weld" type="fixed">
    <parent link="hand"/>
    <child link="tool"/>
    <origin xyz="0.12 0 0"/>
  </joint>

  <transmission name="shoulder_yaw_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder_yaw"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="shoulder_yaw_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="shoulder_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="shoulder_pitch_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="elbow_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="elbow_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="elbow_pitch_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="wrist_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="wrist_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="wrist_pitch_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
