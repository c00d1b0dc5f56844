"""ROS 2 layer: the only part of dh_kinematics that imports rclpy or message types."""
