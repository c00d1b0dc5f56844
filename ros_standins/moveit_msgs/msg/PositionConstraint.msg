# Stand-in: the fields of Jazzy's moveit_msgs/msg/PositionConstraint (moveit_msgs 2.6.0).
std_msgs/Header header
string link_name
geometry_msgs/Vector3 target_point_offset
BoundingVolume constraint_region
float64 weight
