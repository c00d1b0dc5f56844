# Example parameters for dh_kinematics_node (--ros-args --params-file config/params.yaml).
dh_kinematics:
  ros__parameters:
    robot_config: ur5e          # shipped robot name or a path to a robot YAML file
    frame_prefix: ""
    publish_tf: true
    publish_frequency: 0.0      # Hz cap; 0 = publish on every joint state message
    ignore_timestamp: false
    tool_frame: ""              # override the robot file's tool_frame name
    default_ik_timeout: 0.05    # s
    default_position_tolerance: 1.0e-6     # m
    default_orientation_tolerance: 1.0e-6  # rad
