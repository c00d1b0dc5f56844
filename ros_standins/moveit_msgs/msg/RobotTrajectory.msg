# Stand-in: the fields of Jazzy's moveit_msgs/msg/RobotTrajectory (moveit_msgs 2.6.0).
trajectory_msgs/JointTrajectory joint_trajectory
trajectory_msgs/MultiDOFJointTrajectory multi_dof_joint_trajectory
