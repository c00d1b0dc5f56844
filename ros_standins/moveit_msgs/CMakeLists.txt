cmake_minimum_required(VERSION 3.8)
project(moveit_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(object_recognition_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(shape_msgs REQUIRED)
find_package(std_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/AttachedCollisionObject.msg"
  "msg/BoundingVolume.msg"
  "msg/CollisionObject.msg"
  "msg/Constraints.msg"
  "msg/JointConstraint.msg"
  "msg/MoveItErrorCodes.msg"
  "msg/OrientationConstraint.msg"
  "msg/PositionConstraint.msg"
  "msg/PositionIKRequest.msg"
  "msg/RobotState.msg"
  "msg/RobotTrajectory.msg"
  "msg/VisibilityConstraint.msg"
  "srv/GetCartesianPath.srv"
  "srv/GetPositionFK.srv"
  "srv/GetPositionIK.srv"
  DEPENDENCIES builtin_interfaces geometry_msgs object_recognition_msgs sensor_msgs shape_msgs
    std_msgs trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
