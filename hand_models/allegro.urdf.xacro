<?xml version="1.0"?>
<!-- tipcast's Allegro Hand V4 (right) URDF. All numbers come from hand_models/kinematics.py through
     the include given as the `kinematics` arg (it defines the dict property `kin`; written by
     hand_models.urdf). Links and joints use the MuJoCo Menagerie names (palm, ff_base .. th_tip;
     ffj0 .. thj3). SI units, radians. -->
<robot name="allegro_right" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="kinematics" default="allegro_kinematics.xacro"/>
  <xacro:include filename="$(arg kinematics)"/>

  <material name="black"><color rgba="0.2 0.2 0.2 1"/></material>
  <material name="white"><color rgba="0.9 0.9 0.9 1"/></material>
  <material name="silicone"><color rgba="0.85 0.55 0.35 1"/></material>

  <!-- A link with a box visual, a box collision and a box inertial (kin['links'][name]). -->
  <xacro:macro name="box_link" params="name">
    <xacro:property name="p" value="${kin['links'][name]}"/>
    <link name="${name}">
      <visual>
        <origin xyz="${p['box_xyz']}" rpy="0 0 0"/>
        <geometry><box size="${p['box_size']}"/></geometry>
        <material name="black"/>
      </visual>
      <collision name="${name}_collision">
        <origin xyz="${p['box_xyz']}" rpy="0 0 0"/>
        <geometry><box size="${p['box_size']}"/></geometry>
      </collision>
      <inertial>
        <origin xyz="${p['box_xyz']}" rpy="0 0 0"/>
        <mass value="${p['mass']}"/>
        <xacro:property name="moments" value="${p['inertia'].split()}"/>
        <inertia ixx="${moments[0]}" iyy="${moments[1]}" izz="${moments[2]}" ixy="0" ixz="0" iyz="0"/>
      </inertial>
    </link>
  </xacro:macro>

  <!-- A moving link and the revolute joint that carries it. -->
  <xacro:macro name="finger_link" params="name parent">
    <xacro:property name="p" value="${kin['links'][name]}"/>
    <xacro:box_link name="${name}"/>
    <joint name="${p['joint']}" type="revolute">
      <parent link="${parent}"/>
      <child link="${name}"/>
      <origin xyz="${p['xyz']}" rpy="${p['rpy']}"/>
      <axis xyz="${p['axis']}"/>
      <limit lower="${p['lower']}" upper="${p['upper']}" effort="${kin['effort']}" velocity="${kin['velocity']}"/>
      <dynamics damping="${kin['damping']}"/>
    </joint>
  </xacro:macro>

  <!-- Collision hulls ${finger}_tip_collision_<i>, one per mesh file (recursive over the list). -->
  <xacro:macro name="tip_hulls" params="finger files i:=0">
    <xacro:if value="${len(files) > 0}">
      <collision name="${finger}_tip_collision_${i}">
        <geometry><mesh filename="${files[0]}"/></geometry>
      </collision>
      <xacro:tip_hulls finger="${finger}" files="${files[1:]}" i="${i + 1}"/>
    </xacro:if>
  </xacro:macro>

  <!-- The fingertip: link ${finger}_tip in the Allegro tip frame, fixed to the distal link. -->
  <xacro:macro name="fingertip" params="finger">
    <xacro:property name="t" value="${kin['tip']}"/>
    <link name="${finger}_tip">
      <xacro:if value="${bool(t['visual'])}">
        <visual>
          <geometry><mesh filename="${t['visual']}"/></geometry>
          <material name="silicone"/>
        </visual>
        <xacro:tip_hulls finger="${finger}" files="${t['hulls']}"/>
      </xacro:if>
      <xacro:unless value="${bool(t['visual'])}">
        <visual>
          <origin xyz="0 0 ${t['stock_z']}" rpy="0 0 0"/>
          <geometry><cylinder radius="${t['stock_radius']}" length="${t['stock_length']}"/></geometry>
          <material name="white"/>
        </visual>
        <visual>
          <geometry><sphere radius="${t['stock_radius']}"/></geometry>
          <material name="white"/>
        </visual>
        <collision name="${finger}_tip_collision_0">
          <geometry><sphere radius="${t['stock_radius']}"/></geometry>
        </collision>
        <collision name="${finger}_tip_collision_1">
          <origin xyz="0 0 ${t['stock_z']}" rpy="0 0 0"/>
          <geometry><cylinder radius="${t['stock_radius']}" length="${t['stock_length']}"/></geometry>
        </collision>
      </xacro:unless>
      <inertial>
        <origin xyz="${t['com']}" rpy="0 0 0"/>
        <mass value="${t['mass']}"/>
        <inertia ixx="${t['ixx']}" iyy="${t['iyy']}" izz="${t['izz']}" ixy="${t['ixy']}" ixz="${t['ixz']}" iyz="${t['iyz']}"/>
      </inertial>
    </link>
    <joint name="${finger}_tip_joint" type="fixed">
      <parent link="${finger}_distal"/>
      <child link="${finger}_tip"/>
      <origin xyz="0 0 ${kin['tip_offsets'][finger]}" rpy="0 0 0"/>
    </joint>
  </xacro:macro>

  <xacro:macro name="finger" params="f">
    <xacro:finger_link name="${f}_base" parent="palm"/>
    <xacro:finger_link name="${f}_proximal" parent="${f}_base"/>
    <xacro:finger_link name="${f}_medial" parent="${f}_proximal"/>
    <xacro:finger_link name="${f}_distal" parent="${f}_medial"/>
    <xacro:fingertip finger="${f}"/>
  </xacro:macro>

  <xacro:box_link name="palm"/>
  <xacro:finger f="ff"/>
  <xacro:finger f="mf"/>
  <xacro:finger f="rf"/>
  <xacro:finger f="th"/>

  <!-- Read by MuJoCo's URDF compiler, ignored by ROS tools. -->
  <mujoco>
    <compiler balanceinertia="true" discardvisual="false" fusestatic="false"/>
  </mujoco>
</robot>
