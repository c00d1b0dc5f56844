<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>moveit_msgs</name>
  <version>2.6.0</version>
  <description>
    Stand-in for ROS 2 Jazzy's moveit_msgs where no ROS install provides it (PyPI wheels only):
    only GetPositionIK, GetPositionFK and the messages they contain, with the real fields and
    constants of moveit_msgs 2.6.0, so the wire types and type hashes are the same. Built by
    dh_kinematics' set-up only when moveit_msgs is missing.
  </description>
  <maintainer email="dh-kinematics@example.com">dh_kinematics maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>object_recognition_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>shape_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
