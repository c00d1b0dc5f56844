# Stand-in: the fields of Jazzy's moveit_msgs/msg/AttachedCollisionObject (moveit_msgs 2.6.0).
string link_name
CollisionObject object
string[] touch_links
trajectory_msgs/JointTrajectory detach_posture
float64 weight
