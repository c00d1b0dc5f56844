# Stanford arm, standard DH: Spong Example 3.5 (Table 3.4): a_i = 0 throughout,
# alpha = -90, 90, 0, -90, 90, 0 deg, joint 3 prismatic. Lengths d1, d2, d6 and the stroke of
# joint 3 as in P. Corke's Robotics Toolbox Stanford model (after R. Paul, 1981).
robot:
  name: stanford_arm
  convention: standard
  units: {length: m, angle: deg}
  base_frame: base_link
  description: Stanford arm (RRPRRR) with a spherical wrist
joints:
  - {name: joint1, type: revolute, a: 0, alpha: -90, d: 0.412, theta: 0,
     limits: {lower: -170, upper: 170}, frame: link1}
  - {name: joint2, type: revolute, a: 0, alpha: 90, d: 0.154, theta: 0,
     limits: {lower: -170, upper: 170}, frame: link2}
  - {name: joint3, type: prismatic, a: 0, alpha: 0, d: 0, theta: 0,
     limits: {lower: 0.3048, upper: 1.27}, frame: link3}
  - {name: joint4, type: revolute, a: 0, alpha: -90, d: 0, theta: 0,
     limits: {lower: -170, upper: 170}, frame: link4}
  - {name: joint5, type: revolute, a: 0, alpha: 90, d: 0, theta: 0,
     limits: {lower: -90, upper: 90}, frame: link5}
  - {name: joint6, type: revolute, a: 0, alpha: 0, d: 0.263, theta: 0,
     limits: {lower: -170, upper: 170}, frame: link6}
