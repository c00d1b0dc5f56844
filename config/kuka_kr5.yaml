# KUKA KR 5 (sixx R650-class), standard DH (Spong eq. 3.10), spherical wrist with a shoulder
# offset: alpha_6 = 180 deg and negative d_4, d_6 as tabulated.
# Source: P. Corke, robotics-toolbox-python, roboticstoolbox/models/DH/KR5.py (its DH table
# and joint limits).
robot:
  name: kuka_kr5
  convention: standard
  units: {length: m, angle: deg}
  base_frame: base_link
  description: KUKA KR5 6-DOF industrial arm (shoulder offset, spherical wrist)
joints:
  - {name: joint1, type: revolute, a: 0.18, alpha: -90, d: 0.4, theta: 0,
     limits: {lower: -155, upper: 155}, frame: link1}
  - {name: joint2, type: revolute, a: 0.6, alpha: 0, d: 0, theta: 0,
     limits: {lower: -180, upper: 65}, frame: link2}
  - {name: joint3, type: revolute, a: 0.12, alpha: 90, d: 0, theta: 0,
     limits: {lower: -15, upper: 158}, frame: link3}
  - {name: joint4, type: revolute, a: 0, alpha: -90, d: -0.62, theta: 0,
     limits: {lower: -350, upper: 350}, frame: link4}
  - {name: joint5, type: revolute, a: 0, alpha: 90, d: 0, theta: 0,
     limits: {lower: -130, upper: 130}, frame: link5}
  - {name: joint6, type: revolute, a: 0, alpha: 180, d: -0.115, theta: 0,
     limits: {lower: -350, upper: 350}, frame: link6}
