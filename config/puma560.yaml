# PUMA 560, standard DH (Spong eq. 3.10), spherical wrist.
# Source: B. Armstrong, O. Khatib, J. Burdick, "The explicit dynamic model and inertial
# parameters of the PUMA 560 arm", ICRA 1986, as tabulated in P. Corke's Robotics Toolbox
# (Puma560 model, with the shoulder height d1 = 0.6718 m); limits from the same model.
robot:
  name: puma560
  convention: standard
  units: {length: m, angle: deg}
  base_frame: base_link
  description: PUMA 560 6-DOF arm with a spherical wrist
joints:
  - {name: joint1, type: revolute, a: 0, alpha: 90, d: 0.6718, theta: 0,
     limits: {lower: -160, upper: 160}, frame: link1}
  - {name: joint2, type: revolute, a: 0.4318, alpha: 0, d: 0, theta: 0,
     limits: {lower: -110, upper: 110}, frame: link2}
  - {name: joint3, type: revolute, a: 0.0203, alpha: -90, d: 0.15005, theta: 0,
     limits: {lower: -135, upper: 135}, frame: link3}
  - {name: joint4, type: revolute, a: 0, alpha: 90, d: 0.4318, theta: 0,
     limits: {lower: -266, upper: 266}, frame: link4}
  - {name: joint5, type: revolute, a: 0, alpha: -90, d: 0, theta: 0,
     limits: {lower: -100, upper: 100}, frame: link5}
  - {name: joint6, type: revolute, a: 0, alpha: 0, d: 0, theta: 0,
     limits: {lower: -266, upper: 266}, frame: link6}
