<?xml version="1.0"?>
<!--
  Kawada NEXTAGE Open, nuno's robot description.

  Written for nuno from the facts collected in nuno's reference notes (nextage.md): joint origins, axes and
  position limits as in tork-a/rtmros_nextage NextageOpen.urdf and main.wrl (they agree),
  velocity limits from main.wrl's uvlimit (the real controller's, not the urdf's 0.5
  placeholder), inertias from NextageOpen.urdf (right arm mirrored: COM y, ixy, iyz negated).
  Geometry is boxes and cylinders only, so any renderer can draw it.

  Added by nuno (not in the Kawada models):
  - world -> WAIST at z = 0.97 m (main.wrl's WAIST translation), a stand under it.
  - hands: main.wrl hangs a force sensor at -0.035 0 0 (rotated 0 1 0 -90deg, so its z
    runs along the wrist roll axis, -x of *ARM_JOINT5_Link), the tool changer, and the
    ChuckHand at -0.065. We read that as: the tool axis is -x of *ARM_JOINT5_Link, and the
    hand flange sits 0.065 m along it. *HAND_LINK is that flange, rotated pi about z so its
    +x points along the tool axis (away from the wrist) and +y across the fingers (z is
    *ARM_JOINT5_Link's z). Two prismatic fingers per hand open along +-y from the hand
    centre (0 = closed, 0.04 each = open, width = sum of both). *HAND_TOOL_FRAME is at
    the fingertips, 0.13 m along +x of *HAND_LINK, same orientation.
  - head camera: one camera centred between main.wrl's stereo pair (0.06 0 0.095 on
    HEAD_JOINT1_Link), pitched down 1.1 rad so that at HEAD_JOINT1 = 0 the optical axis
    meets the table top near x = 0.49 m and the 60 deg x 47 deg view covers the table from
    x = 0.11 m to 1.07 m. (A 0.5-0.7 rad pitch would look past the reachable workspace:
    the image's lower edge would meet the table at x > 0.47 m.)
  - a table: top at z = 0.8 m, x 0.25..0.85 m, y +-0.6 m. With the tool axis
    pointing straight down both tool frames reach the table top over x = 0.30..0.50 m,
    |y| = 0..0.30 m within the joint limits (e.g. larm at 0.45 0.15 0.80:
    0.02 -0.56 -0.82 -0.27 -0.18 -0.06 rad); the initial pose holds the fingertips
    4 cm above it, at x = 0.326 m, y = +-0.182 m.
  - nuno's extension elements at the end (<group>, <gripper>, <camera>); urdfdom
    ignores them. Groups list the controlled joints in hrpsys order.
-->
<robot name="NextageOpen">

  <link name="world"/>
  <!-- main.wrl: WAIST translation 0 0 0.97 -->
  <joint name="WAIST_JOINT" type="fixed">
    <parent link="world"/>
    <child link="WAIST"/>
    <origin xyz="0 0 0.97" rpy="0 0 0"/>
  </joint>
  <!-- the pedestal the robot stands on -->
  <link name="stand">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.945"/></geometry>
      <material name="stand"><color rgba="0.35 0.36 0.38 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.945"/></geometry>
    </collision>
  </link>
  <joint name="STAND_JOINT" type="fixed">
    <parent link="world"/>
    <child link="stand"/>
    <origin xyz="0 0 0.4725" rpy="0 0 0"/>
  </joint>

  <link name="WAIST">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="30"/>
      <inertia ixx="0.0347318" ixy="5.78001e-06" ixz="-3.34135e-05" iyy="0.0347482" iyz="6.35727e-07" izz="0.00438238"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.13" length="0.15"/></geometry>
      <material name="white"><color rgba="0.92 0.92 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.13" length="0.15"/></geometry>
    </collision>
  </link>

  <joint name="CHEST_JOINT0" type="revolute">
    <parent link="WAIST"/>
    <child link="CHEST_JOINT0_Link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.84489" upper="2.84489" effort="100" velocity="1.9198622"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="CHEST_JOINT0_Link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0639575" ixy="-0.00022833" ixz="0.00011172" iyy="0.0310845" iyz="6.48e-05" izz="0.0501107"/>
    </inertial>
    <visual>
      <origin xyz="-0.03 0 0.28" rpy="0 0 0"/>
      <geometry><box size="0.18 0.2 0.28"/></geometry>
      <material name="white"><color rgba="0.92 0.92 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.03 0 0.28" rpy="0 0 0"/>
      <geometry><box size="0.18 0.2 0.28"/></geometry>
    </collision>
  </link>

  <joint name="HEAD_JOINT0" type="revolute">
    <parent link="CHEST_JOINT0_Link"/>
    <child link="HEAD_JOINT0_Link"/>
    <origin xyz="0 0 0.5695" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.22173" upper="1.22173" effort="100" velocity="2.6179939"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="HEAD_JOINT0_Link">
    <inertial>
      <origin xyz="-2.292e-05 0.00547848 -0.00784016" rpy="0 0 0"/>
      <mass value="0.317929"/>
      <inertia ixx="0.00027682" ixy="3e-08" ixz="-3.3e-07" iyy="0.00013009" iyz="-1.092e-05" izz="0.00020954"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.06"/></geometry>
      <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.06"/></geometry>
    </collision>
  </link>

  <joint name="HEAD_JOINT1" type="revolute">
    <parent link="HEAD_JOINT0_Link"/>
    <child link="HEAD_JOINT1_Link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.349066" upper="1.22173" effort="100" velocity="4.3633231"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="HEAD_JOINT1_Link">
    <inertial>
      <origin xyz="5.02e-06 -0.0166777 0.0163153" rpy="0 0 0"/>
      <mass value="0.0808593"/>
      <inertia ixx="8.07e-05" ixy="-3e-08" ixz="0" iyy="3.025e-05" iyz="-1.277e-05" izz="6.637e-05"/>
    </inertial>
    <visual>
      <origin xyz="-0.005 0 0.08" rpy="0 0 0"/>
      <geometry><box size="0.1 0.18 0.12"/></geometry>
      <material name="white"><color rgba="0.92 0.92 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.005 0 0.08" rpy="0 0 0"/>
      <geometry><box size="0.1 0.18 0.12"/></geometry>
    </collision>
  </link>

  <joint name="RARM_JOINT0" type="revolute">
    <parent link="CHEST_JOINT0_Link"/>
    <child link="RARM_JOINT0_Link"/>
    <origin xyz="0 -0.145 0.370296" rpy="0.261799 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.53589" upper="1.53589" effort="100" velocity="3.0019663"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="RARM_JOINT0_Link">
    <inertial>
      <origin xyz="-0.00226388 0.00521383 0.0156081" rpy="0 0 0"/>
      <mass value="1.32626"/>
      <inertia ixx="0.00207537" ixy="-0.00011276" ixz="8.927e-05" iyy="0.00240295" iyz="4.57e-05" izz="0.00141912"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>

  <joint name="RARM_JOINT1" type="revolute">
    <parent link="RARM_JOINT0_Link"/>
    <child link="RARM_JOINT1_Link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.44346" upper="1.0472" effort="100" velocity="2.3212879"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="RARM_JOINT1_Link">
    <inertial>
      <origin xyz="-5.236e-05 -0.0583134 -0.107061" rpy="0 0 0"/>
      <mass value="1.14898"/>
      <inertia ixx="0.0154168" ixy="-9.95417e-07" ixz="3.38147e-06" iyy="0.0147117" iyz="-0.00213719" izz="0.0012658"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.095 -0.125" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.33"/></geometry>
      <material name="white"><color rgba="0.92 0.92 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.095 -0.125" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.33"/></geometry>
    </collision>
  </link>

  <joint name="RARM_JOINT2" type="revolute">
    <parent link="RARM_JOINT1_Link"/>
    <child link="RARM_JOINT2_Link"/>
    <origin xyz="0 -0.095 -0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.75762" upper="0" effort="100" velocity="3.7524579"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="RARM_JOINT2_Link">
    <inertial>
      <origin xyz="-2.254e-05 -0.00167107 -0.0715116" rpy="0 0 0"/>
      <mass value="0.577518"/>
      <inertia ixx="0.00143966" ixy="3e-07" ixz="1.2e-06" iyy="0.00141763" iyz="7.596e-05" izz="0.0001972"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
      <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
    </collision>
  </link>

  <joint name="RARM_JOINT3" type="revolute">
    <parent link="RARM_JOINT2_Link"/>
    <child link="RARM_JOINT3_Link"/>
    <origin xyz="-0.03 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.87979" upper="1.8326" effort="100" velocity="4.6076692"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="RARM_JOINT3_Link">
    <inertial>
      <origin xyz="-1.788e-05 0.00395812 -0.20273" rpy="0 0 0"/>
      <mass value="0.457418"/>
      <inertia ixx="0.00069205" ixy="-3e-08" ixz="5.2e-07" iyy="0.00068903" iyz="1.915e-05" izz="0.00013509"/>
    </inertial>
    <visual>
      <origin xyz="-0.03 0 -0.12" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.24"/></geometry>
      <material name="white"><color rgba="0.92 0.92 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.03 0 -0.12" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.24"/></geometry>
    </collision>
  </link>

  <joint name="RARM_JOINT4" type="revolute">
    <parent link="RARM_JOINT3_Link"/>
    <child link="RARM_JOINT4_Link"/>
    <origin xyz="0 0 -0.235" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.74533" upper="1.74533" effort="100" velocity="3.9095375"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="RARM_JOINT4_Link">
    <inertial>
      <origin xyz="0.00243131 -0.00379733 -0.0577036" rpy="0 0 0"/>
      <mass value="0.418434"/>
      <inertia ixx="0.00052016" ixy="-1.69e-06" ixz="7.9e-06" iyy="0.00050569" iyz="5.377e-05" izz="0.00014004"/>
    </inertial>
    <visual>
      <origin xyz="-0.02 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.07 0.06 0.1"/></geometry>
      <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.02 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.07 0.06 0.1"/></geometry>
    </collision>
  </link>

  <joint name="RARM_JOINT5" type="revolute">
    <parent link="RARM_JOINT4_Link"/>
    <child link="RARM_JOINT5_Link"/>
    <origin xyz="-0.047 0 -0.09" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.84489" upper="2.84489" effort="100" velocity="5.2359878"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="RARM_JOINT5_Link">
    <inertial>
      <origin xyz="-0.048476 3.2e-06 -0.0388988" rpy="0 0 0"/>
      <mass value="1.05156"/>
      <inertia ixx="0.00194072" ixy="-1.1e-07" ixz="-0.00042482" iyy="0.00209392" iyz="-1.2e-07" izz="0.00035788"/>
    </inertial>
    <visual>
      <origin xyz="-0.0325 0 0" rpy="0 1.57079632679 0"/>
      <geometry><cylinder radius="0.035" length="0.065"/></geometry>
      <material name="dark"><color rgba="0.22 0.23 0.25 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.0325 0 0" rpy="0 1.57079632679 0"/>
      <geometry><cylinder radius="0.035" length="0.065"/></geometry>
    </collision>
  </link>

  <joint name="LARM_JOINT0" type="revolute">
    <parent link="CHEST_JOINT0_Link"/>
    <child link="LARM_JOINT0_Link"/>
    <origin xyz="0 0.145 0.370296" rpy="-0.261799 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.53589" upper="1.53589" effort="100" velocity="3.0019663"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="LARM_JOINT0_Link">
    <inertial>
      <origin xyz="-0.00226388 -0.00521383 0.0156081" rpy="0 0 0"/>
      <mass value="1.32626"/>
      <inertia ixx="0.00207537" ixy="0.00011276" ixz="8.927e-05" iyy="0.00240295" iyz="-4.57e-05" izz="0.00141912"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>

  <joint name="LARM_JOINT1" type="revolute">
    <parent link="LARM_JOINT0_Link"/>
    <child link="LARM_JOINT1_Link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.44346" upper="1.0472" effort="100" velocity="2.3212879"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="LARM_JOINT1_Link">
    <inertial>
      <origin xyz="-5.236e-05 0.0583134 -0.107061" rpy="0 0 0"/>
      <mass value="1.14898"/>
      <inertia ixx="0.0154168" ixy="9.95417e-07" ixz="3.38147e-06" iyy="0.0147117" iyz="0.00213719" izz="0.0012658"/>
    </inertial>
    <visual>
      <origin xyz="0 0.095 -0.125" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.33"/></geometry>
      <material name="white"><color rgba="0.92 0.92 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.095 -0.125" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.33"/></geometry>
    </collision>
  </link>

  <joint name="LARM_JOINT2" type="revolute">
    <parent link="LARM_JOINT1_Link"/>
    <child link="LARM_JOINT2_Link"/>
    <origin xyz="0 0.095 -0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.75762" upper="0" effort="100" velocity="3.996804"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="LARM_JOINT2_Link">
    <inertial>
      <origin xyz="-2.254e-05 0.00167107 -0.0715116" rpy="0 0 0"/>
      <mass value="0.577518"/>
      <inertia ixx="0.00143966" ixy="-3e-07" ixz="1.2e-06" iyy="0.00141763" iyz="-7.596e-05" izz="0.0001972"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
      <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
    </collision>
  </link>

  <joint name="LARM_JOINT3" type="revolute">
    <parent link="LARM_JOINT2_Link"/>
    <child link="LARM_JOINT3_Link"/>
    <origin xyz="-0.03 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.8326" upper="2.87979" effort="100" velocity="4.6076692"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="LARM_JOINT3_Link">
    <inertial>
      <origin xyz="-1.788e-05 -0.00395812 -0.20273" rpy="0 0 0"/>
      <mass value="0.457418"/>
      <inertia ixx="0.00069205" ixy="3e-08" ixz="5.2e-07" iyy="0.00068903" iyz="-1.915e-05" izz="0.00013509"/>
    </inertial>
    <visual>
      <origin xyz="-0.03 0 -0.12" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.24"/></geometry>
      <material name="white"><color rgba="0.92 0.92 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.03 0 -0.12" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.24"/></geometry>
    </collision>
  </link>

  <joint name="LARM_JOINT4" type="revolute">
    <parent link="LARM_JOINT3_Link"/>
    <child link="LARM_JOINT4_Link"/>
    <origin xyz="0 0 -0.235" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.74533" upper="1.74533" effort="100" velocity="3.9095375"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="LARM_JOINT4_Link">
    <inertial>
      <origin xyz="0.00243131 0.00379733 -0.0577036" rpy="0 0 0"/>
      <mass value="0.418434"/>
      <inertia ixx="0.00052016" ixy="1.69e-06" ixz="7.9e-06" iyy="0.00050569" iyz="-5.377e-05" izz="0.00014004"/>
    </inertial>
    <visual>
      <origin xyz="-0.02 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.07 0.06 0.1"/></geometry>
      <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.02 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.07 0.06 0.1"/></geometry>
    </collision>
  </link>

  <joint name="LARM_JOINT5" type="revolute">
    <parent link="LARM_JOINT4_Link"/>
    <child link="LARM_JOINT5_Link"/>
    <origin xyz="-0.047 0 -0.09" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.84489" upper="2.84489" effort="100" velocity="5.2359878"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="LARM_JOINT5_Link">
    <inertial>
      <origin xyz="-0.048476 -3.2e-06 -0.0388988" rpy="0 0 0"/>
      <mass value="1.05156"/>
      <inertia ixx="0.00194072" ixy="1.1e-07" ixz="-0.00042482" iyy="0.00209392" iyz="1.2e-07" izz="0.00035788"/>
    </inertial>
    <visual>
      <origin xyz="-0.0325 0 0" rpy="0 1.57079632679 0"/>
      <geometry><cylinder radius="0.035" length="0.065"/></geometry>
      <material name="dark"><color rgba="0.22 0.23 0.25 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.0325 0 0" rpy="0 1.57079632679 0"/>
      <geometry><cylinder radius="0.035" length="0.065"/></geometry>
    </collision>
  </link>

  <!-- left hand: flange, two-finger gripper, tool frame at the fingertips -->
  <joint name="LHAND_JOINT" type="fixed">
    <parent link="LARM_JOINT5_Link"/>
    <child link="LHAND_LINK"/>
    <origin xyz="-0.065 0 0" rpy="0 0 3.14159265359"/>
  </joint>
  <link name="LHAND_LINK">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000416666666667" ixy="0" ixz="0" iyy="0.000296666666667" iyz="0" izz="0.000546666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.1 0.05"/></geometry>
      <material name="dark"><color rgba="0.22 0.23 0.25 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.1 0.05"/></geometry>
    </collision>
  </link>
  <joint name="LHAND_FINGER_L" type="prismatic">
    <parent link="LHAND_LINK"/>
    <child link="LHAND_FINGER_L_LINK"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.1"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="LHAND_FINGER_L_LINK">
    <inertial>
      <origin xyz="0.025 0.005 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="8.33333333333e-07" ixy="0" ixz="0" iyy="4.83333333333e-06" iyz="0" izz="4.33333333333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.025 0.005 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.01 0.02"/></geometry>
      <material name="finger"><color rgba="0.12 0.12 0.13 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.025 0.005 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.01 0.02"/></geometry>
    </collision>
  </link>
  <joint name="LHAND_FINGER_R" type="prismatic">
    <parent link="LHAND_LINK"/>
    <child link="LHAND_FINGER_R_LINK"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.1"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="LHAND_FINGER_R_LINK">
    <inertial>
      <origin xyz="0.025 -0.005 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="8.33333333333e-07" ixy="0" ixz="0" iyy="4.83333333333e-06" iyz="0" izz="4.33333333333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.025 -0.005 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.01 0.02"/></geometry>
      <material name="finger"><color rgba="0.12 0.12 0.13 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.025 -0.005 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.01 0.02"/></geometry>
    </collision>
  </link>
  <joint name="LHAND_TOOL_JOINT" type="fixed">
    <parent link="LHAND_LINK"/>
    <child link="LHAND_TOOL_FRAME"/>
    <origin xyz="0.13 0 0" rpy="0 0 0"/>
  </joint>
  <link name="LHAND_TOOL_FRAME"/>

  <!-- right hand: flange, two-finger gripper, tool frame at the fingertips -->
  <joint name="RHAND_JOINT" type="fixed">
    <parent link="RARM_JOINT5_Link"/>
    <child link="RHAND_LINK"/>
    <origin xyz="-0.065 0 0" rpy="0 0 3.14159265359"/>
  </joint>
  <link name="RHAND_LINK">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000416666666667" ixy="0" ixz="0" iyy="0.000296666666667" iyz="0" izz="0.000546666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.1 0.05"/></geometry>
      <material name="dark"><color rgba="0.22 0.23 0.25 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.1 0.05"/></geometry>
    </collision>
  </link>
  <joint name="RHAND_FINGER_L" type="prismatic">
    <parent link="RHAND_LINK"/>
    <child link="RHAND_FINGER_L_LINK"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.1"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="RHAND_FINGER_L_LINK">
    <inertial>
      <origin xyz="0.025 0.005 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="8.33333333333e-07" ixy="0" ixz="0" iyy="4.83333333333e-06" iyz="0" izz="4.33333333333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.025 0.005 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.01 0.02"/></geometry>
      <material name="finger"><color rgba="0.12 0.12 0.13 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.025 0.005 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.01 0.02"/></geometry>
    </collision>
  </link>
  <joint name="RHAND_FINGER_R" type="prismatic">
    <parent link="RHAND_LINK"/>
    <child link="RHAND_FINGER_R_LINK"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.1"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="RHAND_FINGER_R_LINK">
    <inertial>
      <origin xyz="0.025 -0.005 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="8.33333333333e-07" ixy="0" ixz="0" iyy="4.83333333333e-06" iyz="0" izz="4.33333333333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.025 -0.005 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.01 0.02"/></geometry>
      <material name="finger"><color rgba="0.12 0.12 0.13 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.025 -0.005 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.01 0.02"/></geometry>
    </collision>
  </link>
  <joint name="RHAND_TOOL_JOINT" type="fixed">
    <parent link="RHAND_LINK"/>
    <child link="RHAND_TOOL_FRAME"/>
    <origin xyz="0.13 0 0" rpy="0 0 0"/>
  </joint>
  <link name="RHAND_TOOL_FRAME"/>

  <!-- head camera: x forward (pitched down), then the ROS optical frame (z forward, x right, y down) -->
  <joint name="HEAD_CAMERA_JOINT" type="fixed">
    <parent link="HEAD_JOINT1_Link"/>
    <child link="head_camera_link"/>
    <origin xyz="0.06 0 0.095" rpy="0 1.1 0"/>
  </joint>
  <link name="head_camera_link">
    <inertial>
      <origin xyz="-0.02 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="4.54166666667e-05" ixy="0" ixz="0" iyy="7.5e-06" iyz="0" izz="4.54166666667e-05"/>
    </inertial>
    <visual>
      <origin xyz="-0.02 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.1 0.03"/></geometry>
      <material name="lens"><color rgba="0.05 0.05 0.08 1"/></material>
    </visual>
  </link>
  <joint name="HEAD_CAMERA_OPTICAL_JOINT" type="fixed">
    <parent link="head_camera_link"/>
    <child link="head_camera_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.57079632679 0 -1.57079632679"/>
  </joint>
  <link name="head_camera_optical_frame"/>

  <!-- the work table, fixed in front of the robot -->
  <joint name="TABLE_JOINT" type="fixed">
    <parent link="world"/>
    <child link="table"/>
    <origin xyz="0.55 0 0.775" rpy="0 0 0"/>
  </joint>
  <link name="table">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.6 1.2 0.05"/></geometry>
      <material name="table"><color rgba="0.45 0.52 0.58 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.6 1.2 0.05"/></geometry>
    </collision>
  </link>

  <!-- nuno extensions: joint groups (hrpsys order and initial pose), grippers, cameras -->
  <group name="torso">
    <joint name="CHEST_JOINT0" initial="0"/>
  </group>
  <group name="head">
    <joint name="HEAD_JOINT0" initial="0"/>
    <joint name="HEAD_JOINT1" initial="0"/>
  </group>
  <group name="rarm">
    <joint name="RARM_JOINT0" initial="-0.010472"/>
    <joint name="RARM_JOINT1" initial="0"/>
    <joint name="RARM_JOINT2" initial="-1.74533"/>
    <joint name="RARM_JOINT3" initial="0.26529"/>
    <joint name="RARM_JOINT4" initial="0.164061"/>
    <joint name="RARM_JOINT5" initial="0.055851"/>
  </group>
  <group name="larm">
    <joint name="LARM_JOINT0" initial="0.010472"/>
    <joint name="LARM_JOINT1" initial="0"/>
    <joint name="LARM_JOINT2" initial="-1.74533"/>
    <joint name="LARM_JOINT3" initial="-0.26529"/>
    <joint name="LARM_JOINT4" initial="0.164061"/>
    <joint name="LARM_JOINT5" initial="-0.055851"/>
  </group>
  <gripper hand="lhand" group="larm" link="LHAND_TOOL_FRAME" open_width="0.08" closed_width="0" motion_time="0.5">
    <joint name="LHAND_FINGER_L"/>
    <joint name="LHAND_FINGER_R"/>
  </gripper>
  <gripper hand="rhand" group="rarm" link="RHAND_TOOL_FRAME" open_width="0.08" closed_width="0" motion_time="0.5">
    <joint name="RHAND_FINGER_L"/>
    <joint name="RHAND_FINGER_R"/>
  </gripper>
  <camera name="head_camera" frame="head_camera_optical_frame" width="640" height="480" horizontal_fov="1.0472"/>
</robot>
