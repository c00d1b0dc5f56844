"""dh_kinematics: Denavit-Hartenberg kinematics (Spong, Hutchinson & Vidyasagar, ch. 2-3).

The core (``transforms``, ``robot``, ``kinematics``, ``ik``) is numpy plus one native
extension compiled at install time (``dh_kinematics._native``, sources in ``native/``) and
never imports rclpy; ``dh_kinematics.ros`` is the thin ROS 2 layer on top of it.
"""

__version__ = '0.1.0'
