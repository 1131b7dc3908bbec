# Puma 560 with its 0.67183 m pedestal, as modelled by roboticstoolbox-python 1.5.0.
kingen: 1
name: puma560_pedestal
manufacturer: Unimation
description: Puma 560 on its pedestal (d1 = 0.67183, d3 = 0.15005)
source: "../shared/oracle/Puma560.json (roboticstoolbox-python 1.5.0 Puma560)"
units: m
dh:
  convention: standard
  links:
    - {theta: q1, d: 0.67183, a: 0,      alpha: pi/2,  qlim: [-160deg, 160deg]}
    - {theta: q2, d: 0,       a: 0.4318, alpha: 0,     qlim: [-45deg, 225deg]}
    - {theta: q3, d: 0.15005, a: 0.0203, alpha: -pi/2, qlim: [-225deg, 45deg]}
    - {theta: q4, d: 0.4318,  a: 0,      alpha: pi/2,  qlim: [-110deg, 170deg]}
    - {theta: q5, d: 0,       a: 0,      alpha: -pi/2, qlim: [-100deg, 100deg]}
    - {theta: q6, d: 0,       a: 0,      alpha: 0,     qlim: [-266deg, 266deg]}
configs:
  qz: [0, 0, 0, 0, 0, 0]
  qr: [0, pi/2, -pi/2, 0, 0, 0]
  qs: [0, 0, -pi/2, 0, 0, 0]
  qn: [0, pi/4, -pi, 0, pi/4, 0]
