# SCARA (RRPR), standard DH: Spong Example 3.3 (Table 3.3): a1, a2 with alpha2 = 180 deg,
# prismatic joint 3 (d3) and the tool roll theta4 with offset d4. Link lengths and stroke
# chosen like a 650 mm-reach SCARA (e.g. Epson G6-65x: 325 + 325 mm, 200 mm stroke).
robot:
  name: scara
  convention: standard
  units: {length: mm, angle: deg}
  base_frame: base_link
  base: {xyz: [0, 0, 400], rpy: [0, 0, 0]}
  world_frame: world
  description: SCARA RRPR arm of Spong Example 3.3
joints:
  - {name: joint1, type: revolute, a: 325, alpha: 0, d: 0, theta: 0,
     limits: {lower: -152, upper: 152, velocity: 420}, frame: link1}
  - {name: joint2, type: revolute, a: 325, alpha: 180, d: 0, theta: 0,
     limits: {lower: -147.5, upper: 147.5, velocity: 720}, frame: link2}
  - {name: joint3, type: prismatic, a: 0, alpha: 0, d: 0, theta: 0,
     limits: {lower: 0, upper: 200, velocity: 1100}, frame: link3}
  - {name: joint4, type: revolute, a: 0, alpha: 0, d: 50, theta: 0,
     limits: {lower: -360, upper: 360, velocity: 2000}, frame: link4}
