<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>object_recognition_msgs</name>
  <version>2.0.0</version>
  <description>
    Stand-in for ROS 2 Jazzy's object_recognition_msgs where no ROS install provides it (PyPI
    wheels only): ObjectType only (what moveit_msgs' CollisionObject needs), with the real
    fields, so the wire type and type hash are the same. Built by dh_kinematics' set-up only
    when object_recognition_msgs is missing.
  </description>
  <maintainer email="dh-kinematics@example.com">dh_kinematics maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
