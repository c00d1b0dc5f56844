# Stand-in: the fields of Jazzy's moveit_msgs/msg/JointConstraint (moveit_msgs 2.6.0).
string joint_name
float64 position
float64 tolerance_above
float64 tolerance_below
float64 weight
