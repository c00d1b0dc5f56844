# Stand-in: the fields of Jazzy's moveit_msgs/msg/RobotState (moveit_msgs 2.6.0).
sensor_msgs/JointState joint_state
sensor_msgs/MultiDOFJointState multi_dof_joint_state
AttachedCollisionObject[] attached_collision_objects
bool is_diff
