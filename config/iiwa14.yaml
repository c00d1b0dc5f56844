# KUKA LBR iiwa 14 R820, standard DH (7 DOF, redundant).
# Source: link lengths d_bs = 0.36, d_se = 0.42, d_ew = 0.40, d_wf = 0.126 m and the twist sequence
# -90, 90, 90, -90, -90, 90, 0 deg as in C. Faria et al., "Position-based kinematics for 7-DoF
# serial manipulators with global configuration control, joint limit and singularity
# avoidance", Mechanism and Machine Theory 121 (2018); joint ranges and speeds from KUKA's
# LBR iiwa specification (LBR iiwa 14 R820).
robot:
  name: iiwa14
  convention: standard
  units: {length: m, angle: deg}
  base_frame: iiwa_link_0
  tool: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
  tool_frame: iiwa_link_ee
  description: KUKA LBR iiwa 14 R820 7-DOF arm
joints:
  - {name: iiwa_joint_1, type: revolute, a: 0, alpha: -90, d: 0.36, theta: 0,
     limits: {lower: -170, upper: 170, velocity: 85}, frame: iiwa_link_1}
  - {name: iiwa_joint_2, type: revolute, a: 0, alpha: 90, d: 0, theta: 0,
     limits: {lower: -120, upper: 120, velocity: 85}, frame: iiwa_link_2}
  - {name: iiwa_joint_3, type: revolute, a: 0, alpha: 90, d: 0.42, theta: 0,
     limits: {lower: -170, upper: 170, velocity: 100}, frame: iiwa_link_3}
  - {name: iiwa_joint_4, type: revolute, a: 0, alpha: -90, d: 0, theta: 0,
     limits: {lower: -120, upper: 120, velocity: 75}, frame: iiwa_link_4}
  - {name: iiwa_joint_5, type: revolute, a: 0, alpha: -90, d: 0.40, theta: 0,
     limits: {lower: -170, upper: 170, velocity: 130}, frame: iiwa_link_5}
  - {name: iiwa_joint_6, type: revolute, a: 0, alpha: 90, d: 0, theta: 0,
     limits: {lower: -120, upper: 120, velocity: 135}, frame: iiwa_link_6}
  - {name: iiwa_joint_7, type: revolute, a: 0, alpha: 0, d: 0.126, theta: 0,
     limits: {lower: -175, upper: 175, velocity: 135}, frame: iiwa_link_7}
