# Universal Robots UR10e, standard DH (Spong eq. 3.10).
# Source: Universal Robots, "DH parameters for calculations of kinematics and dynamics";
# joint ranges and speeds from the UR10e technical specifications (base/shoulder 120 deg/s).
robot:
  name: ur10e
  convention: standard
  units: {length: m, angle: deg}
  base_frame: base_link
  tool: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
  tool_frame: tool0
  description: UR10e 6-DOF collaborative arm
joints:
  - {name: shoulder_pan_joint, type: revolute, a: 0, alpha: 90, d: 0.1807, theta: 0,
     limits: {lower: -360, upper: 360, velocity: 120}, frame: shoulder_link}
  - {name: shoulder_lift_joint, type: revolute, a: -0.6127, alpha: 0, d: 0, theta: 0,
     limits: {lower: -360, upper: 360, velocity: 120}, frame: upper_arm_link}
  - {name: elbow_joint, type: revolute, a: -0.57155, alpha: 0, d: 0, theta: 0,
     limits: {lower: -180, upper: 180, velocity: 180}, frame: forearm_link}
  - {name: wrist_1_joint, type: revolute, a: 0, alpha: 90, d: 0.17415, theta: 0,
     limits: {lower: -360, upper: 360, velocity: 180}, frame: wrist_1_link}
  - {name: wrist_2_joint, type: revolute, a: 0, alpha: -90, d: 0.11985, theta: 0,
     limits: {lower: -360, upper: 360, velocity: 180}, frame: wrist_2_link}
  - {name: wrist_3_joint, type: revolute, a: 0, alpha: 0, d: 0.11655, theta: 0,
     limits: {lower: -360, upper: 360, velocity: 180}, frame: wrist_3_link}
