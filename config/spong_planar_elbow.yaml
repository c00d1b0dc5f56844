# Two-link planar elbow manipulator: Spong Example 3.1 (Table 3.1), a1 = 1 m, a2 = 0.8 m.
robot:
  name: spong_planar_elbow
  convention: standard
  units: {length: m, angle: deg}
  base_frame: base_link
  description: Planar 2R arm of Spong Example 3.1
joints:
  - {name: joint1, type: revolute, a: 1.0, alpha: 0, d: 0, theta: 0,
     limits: {lower: -180, upper: 180}, frame: link1}
  - {name: joint2, type: revolute, a: 0.8, alpha: 0, d: 0, theta: 0,
     limits: {lower: -180, upper: 180}, frame: link2}
