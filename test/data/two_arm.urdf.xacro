<?xml version="1.0"?>
<!-- Two planar 2R arms on one base, made with a macro: properties, arguments, math, a
     conditional block and a mimic gripper joint. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="two_arm">
  <xacro:arg name="upper" default="0.4"/>
  <xacro:arg name="with_gripper" default="true"/>
  <xacro:property name="L1" value="$(arg upper)"/>
  <xacro:property name="L2" value="${$(arg reach) - L1}"/>
  <xacro:property name="lim">
    <limit lower="${-pi / 2}" upper="${pi / 2}" effort="10" velocity="2"/>
  </xacro:property>
  <link name="base"/>
  <xacro:macro name="arm" params="side y">
    <link name="${side}_upper"/>
    <link name="${side}_lower"/>
    <joint name="${side}_shoulder" type="revolute">
      <parent link="base"/><child link="${side}_upper"/>
      <origin xyz="0 ${y} 0.1" rpy="0 0 ${y * 0.5}"/><axis xyz="0 0 1"/>
      <xacro:insert_block name="lim"/>
    </joint>
    <joint name="${side}_elbow" type="revolute">
      <parent link="${side}_upper"/><child link="${side}_lower"/>
      <origin xyz="${L1} 0 0"/><axis xyz="0 0 1"/>
      <xacro:insert_block name="lim"/>
    </joint>
    <link name="${side}_tool"/>
    <joint name="${side}_flange" type="fixed">
      <parent link="${side}_lower"/><child link="${side}_tool"/><origin xyz="${L2} 0 0"/>
    </joint>
  </xacro:macro>
  <xacro:arm side="left" y="0.3"/>
  <xacro:arm side="right" y="-0.3"/>
  <xacro:if value="$(arg with_gripper)">
    <link name="finger_a"/><link name="finger_b"/>
    <joint name="finger_a_joint" type="prismatic">
      <parent link="left_tool"/><child link="finger_a"/><axis xyz="0 1 0"/>
      <limit lower="0" upper="0.04" effort="1" velocity="1"/>
    </joint>
    <joint name="finger_b_joint" type="prismatic">
      <parent link="left_tool"/><child link="finger_b"/><axis xyz="0 1 0"/>
      <limit lower="-0.04" upper="0" effort="1" velocity="1"/>
      <mimic joint="finger_a_joint" multiplier="-1" offset="0"/>
    </joint>
  </xacro:if>
</robot>
