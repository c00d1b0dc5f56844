# Stand-in: the fields of Jazzy's moveit_msgs/msg/Constraints (moveit_msgs 2.6.0).
string name
JointConstraint[] joint_constraints
PositionConstraint[] position_constraints
OrientationConstraint[] orientation_constraints
VisibilityConstraint[] visibility_constraints
