# A 4-joint education arm: base yaw, then three parallel pitch joints (shoulder, elbow,
# wrist pitch), standard DH, metres and radians.
kingen: 1
name: pitch4
description: 4-DOF yaw-pitch-pitch-pitch arm (base 0.12 m, links 0.20 m and 0.16 m, gripper 0.09 m)
source: "written for the yaw-pitch IK class (issue 11, item 3)"
units: m
dh:
  convention: standard
  links:
    - {theta: q1, d: 0.12, a: 0,    alpha: pi/2, qlim: [-170deg, 170deg]}
    - {theta: q2, d: 0,    a: 0.20, alpha: 0,    qlim: [-150deg, 150deg]}
    - {theta: q3, d: 0,    a: 0.16, alpha: 0,    qlim: [-160deg, 160deg]}
    - {theta: q4, d: 0,    a: 0.09, alpha: 0,    qlim: [-160deg, 160deg]}
configs:
  qz: [0, 0, 0, 0]
