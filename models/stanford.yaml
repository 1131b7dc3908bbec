# Stanford arm (RRPRRR): prismatic third joint, spherical wrist. Standard DH.
kingen: 1
name: stanford
manufacturer: Victor Scheinman
description: Stanford arm
source: "../shared/oracle/Stanford.json (roboticstoolbox-python 1.5.0 Stanford)"
units: m
dh:
  convention: standard
  links:
    - {theta: q1, d: 0.412, a: 0, alpha: -pi/2, qlim: [-170deg, 170deg]}
    - {theta: q2, d: 0.154, a: 0, alpha: pi/2,  qlim: [-170deg, 170deg]}
    - {type: P, theta: -pi/2, d: q3, a: 0.0203, alpha: 0, qlim: [0.3048, 1.27]}
    - {theta: q4, d: 0, a: 0, alpha: -pi/2, qlim: [-170deg, 170deg]}
    - {theta: q5, d: 0, a: 0, alpha: pi/2,  qlim: [-90deg, 90deg]}
    - {theta: q6, d: 0, a: 0, alpha: 0,     qlim: [-170deg, 170deg]}
configs:
  qz: [0, 0, 0, 0, 0, 0]
