# Unimation Puma 560, standard DH, SI units (metres, radians).
kingen: 1
name: puma560
manufacturer: Unimation
description: Puma 560, textbook kinematic parameters (d1 = 0, d3 = 0.15)
source: "Corke, Robotics, Vision and Control, ch. 7; ../shared/docs/kinematics-reference.md (Puma 560 DH table)"
units: m
dh:
  convention: standard
  links:
    - {theta: q1, d: 0,      a: 0,      alpha: pi/2,  qlim: [-160deg, 160deg]}
    - {theta: q2, d: 0,      a: 0.4318, alpha: 0,     qlim: [-45deg, 225deg]}
    - {theta: q3, d: 0.15,   a: 0.0203, alpha: -pi/2, qlim: [-225deg, 45deg]}
    - {theta: q4, d: 0.4318, a: 0,      alpha: pi/2,  qlim: [-110deg, 170deg]}
    - {theta: q5, d: 0,      a: 0,      alpha: -pi/2, qlim: [-100deg, 100deg]}
    - {theta: q6, d: 0,      a: 0,      alpha: 0,     qlim: [-266deg, 266deg]}
configs:
  qz: [0, 0, 0, 0, 0, 0]
  qr: [0, pi/2, -pi/2, 0, 0, 0]
  qs: [0, 0, -pi/2, 0, 0, 0]
  qn: [0, pi/4, pi, 0, pi/4, 0]
