# The arm of pitch4.yaml written another way: modified DH, a mounting base and a tool,
# joint offsets and flipped joints, a 0.015 m lateral offset of the elbow along the
# pitch axes. Not the same numbers as pitch4: the same class (yaw + three parallel pitch
# axes) must be recognised from the geometry.
kingen: 1
name: pitch4_mdh
description: 4-DOF yaw-pitch arm, modified DH with base, tool, offsets and flips
source: "written for the yaw-pitch IK class (issue 11, item 3)"
units: m
base: {t: [0.3, -0.1, 0.05], rpy: [0, 0, 30deg]}
tool: "Tz(0.04) Ry(90deg) Rz(20deg)"
dh:
  convention: modified
  links:
    - {theta: q1, d: 0.12,  a: 0,    alpha: 0,     offset: 0.3}
    - {theta: q2, d: 0,     a: 0.02, alpha: -pi/2, offset: -1.2}
    - {theta: q3, d: 0.015, a: 0.21, alpha: 0,     offset: 0.4}
    - {theta: q4, d: 0,     a: 0.17, alpha: pi,    flip: true}
configs:
  qz: [0, 0, 0, 0]
