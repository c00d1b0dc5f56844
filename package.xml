<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dh_kinematics</name>
  <version>0.1.0</version>
  <description>
    Denavit-Hartenberg kinematics node: loads a robot's DH table from YAML, publishes every frame
    transform T_i^0 as /tf and poses, and serves forward and inverse kinematics.
  </description>
  <maintainer email="dh-kinematics@example.com">dh_kinematics maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- the native extension (native/, C++17) is compiled by setup.py against these -->
  <build_depend>python3-dev</build_depend>
  <build_depend>python3-numpy</build_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>moveit_msgs</exec_depend>
  <exec_depend>shape_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>dh_kinematics_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>xacro</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
