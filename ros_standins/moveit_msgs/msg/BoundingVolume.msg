# Stand-in: the fields of Jazzy's moveit_msgs/msg/BoundingVolume (moveit_msgs 2.6.0).
shape_msgs/SolidPrimitive[] primitives
geometry_msgs/Pose[] primitive_poses
shape_msgs/Mesh[] meshes
geometry_msgs/Pose[] mesh_poses
