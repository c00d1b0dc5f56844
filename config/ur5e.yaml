# Universal Robots UR5e, standard DH (Spong eq. 3.10).
# Source: Universal Robots, "DH parameters for calculations of kinematics and dynamics"
# (universal-robots.com/articles/ur/application-installation/dh-parameters-for-calculations-of-kinematics-and-dynamics/);
# joint ranges +-360 deg and speeds 180 deg/s from the UR5e technical specifications.
robot:
  name: ur5e
  convention: standard
  units: {length: m, angle: deg}
  base_frame: base_link
  tool: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
  tool_frame: tool0
  description: UR5e 6-DOF collaborative arm (three parallel axes, non-spherical wrist)
joints:
  - {name: shoulder_pan_joint, type: revolute, a: 0, alpha: 90, d: 0.1625, theta: 0,
     limits: {lower: -360, upper: 360, velocity: 180}, frame: shoulder_link}
  - {name: shoulder_lift_joint, type: revolute, a: -0.425, alpha: 0, d: 0, theta: 0,
     limits: {lower: -360, upper: 360, velocity: 180}, frame: upper_arm_link}
  - {name: elbow_joint, type: revolute, a: -0.3922, alpha: 0, d: 0, theta: 0,
     limits: {lower: -180, upper: 180, velocity: 180}, frame: forearm_link}
  - {name: wrist_1_joint, type: revolute, a: 0, alpha: 90, d: 0.1333, theta: 0,
     limits: {lower: -360, upper: 360, velocity: 180}, frame: wrist_1_link}
  - {name: wrist_2_joint, type: revolute, a: 0, alpha: -90, d: 0.0997, theta: 0,
     limits: {lower: -360, upper: 360, velocity: 180}, frame: wrist_2_link}
  - {name: wrist_3_joint, type: revolute, a: 0, alpha: 0, d: 0.0996, theta: 0,
     limits: {lower: -360, upper: 360, velocity: 180}, frame: wrist_3_link}
