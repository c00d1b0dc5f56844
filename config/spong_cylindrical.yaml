# Three-link cylindrical robot: Spong Example 3.2 (Table 3.2): d1 = 0.5 m fixed,
# alpha2 = -90 deg, joints 2 (vertical) and 3 (radial) prismatic.
robot:
  name: spong_cylindrical
  convention: standard
  units: {length: m, angle: deg}
  base_frame: base_link
  description: Cylindrical RPP robot of Spong Example 3.2
joints:
  - {name: joint1, type: revolute, a: 0, alpha: 0, d: 0.5, theta: 0,
     limits: {lower: -180, upper: 180}, frame: link1}
  - {name: joint2, type: prismatic, a: 0, alpha: -90, d: 0, theta: 0,
     limits: {lower: 0, upper: 1.0}, frame: link2}
  - {name: joint3, type: prismatic, a: 0, alpha: 0, d: 0, theta: 0,
     limits: {lower: 0.1, upper: 0.8}, frame: link3}
