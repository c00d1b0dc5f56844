# Franka Emika Panda, modified (Craig) DH: a and alpha of joint i are a_{i-1}, alpha_{i-1}.
# Source: Franka Control Interface documentation, "Robot and interface specifications"
# (frankaemika.github.io/docs/control_parameters.html): DH table, joint limits and maximum
# joint velocities; the flange (d = 0.107 m) is the tool frame.
robot:
  name: panda
  convention: modified
  units: {length: m, angle: rad}
  base_frame: panda_link0
  tool: {xyz: [0, 0, 0.107], rpy: [0, 0, 0]}
  tool_frame: panda_link8
  description: Franka Emika Panda 7-DOF arm (flange as tool frame)
joints:
  - {name: panda_joint1, type: revolute, a: 0, alpha: 0, d: 0.333, theta: 0,
     limits: {lower: -2.8973, upper: 2.8973, velocity: 2.1750}, frame: panda_link1}
  - {name: panda_joint2, type: revolute, a: 0, alpha: -1.5707963267948966, d: 0, theta: 0,
     limits: {lower: -1.7628, upper: 1.7628, velocity: 2.1750}, frame: panda_link2}
  - {name: panda_joint3, type: revolute, a: 0, alpha: 1.5707963267948966, d: 0.316, theta: 0,
     limits: {lower: -2.8973, upper: 2.8973, velocity: 2.1750}, frame: panda_link3}
  - {name: panda_joint4, type: revolute, a: 0.0825, alpha: 1.5707963267948966, d: 0, theta: 0,
     limits: {lower: -3.0718, upper: -0.0698, velocity: 2.1750}, frame: panda_link4}
  - {name: panda_joint5, type: revolute, a: -0.0825, alpha: -1.5707963267948966, d: 0.384,
     theta: 0, limits: {lower: -2.8973, upper: 2.8973, velocity: 2.6100}, frame: panda_link5}
  - {name: panda_joint6, type: revolute, a: 0, alpha: 1.5707963267948966, d: 0, theta: 0,
     limits: {lower: -0.0175, upper: 3.7525, velocity: 2.6100}, frame: panda_link6}
  - {name: panda_joint7, type: revolute, a: 0.088, alpha: 1.5707963267948966, d: 0, theta: 0,
     limits: {lower: -2.8973, upper: 2.8973, velocity: 2.6100}, frame: panda_link7}
