# Franka Emika Panda (7R), modified (Craig) DH, with its flange-to-hand tool.
kingen: 1
name: panda
manufacturer: Franka Emika
description: Panda
source: "../shared/oracle/Panda.json (roboticstoolbox-python 1.5.0 Panda)"
units: m
dh:
  convention: modified
  links:
    - {theta: q1, d: 0.333, a: 0,       alpha: 0,     qlim: [-2.8973, 2.8973]}
    - {theta: q2, d: 0,     a: 0,       alpha: -pi/2, qlim: [-1.7628, 1.7628]}
    - {theta: q3, d: 0.316, a: 0,       alpha: pi/2,  qlim: [-2.8973, 2.8973]}
    - {theta: q4, d: 0,     a: 0.0825,  alpha: pi/2,  qlim: [-3.0718, -0.0698]}
    - {theta: q5, d: 0.384, a: -0.0825, alpha: -pi/2, qlim: [-2.8973, 2.8973]}
    - {theta: q6, d: 0,     a: 0,       alpha: pi/2,  qlim: [-0.0175, 3.7525]}
    - {theta: q7, d: 0.107, a: 0.088,   alpha: pi/2,  qlim: [-2.8973, 2.8973]}
tool: "Tz(0.103) Rz(-45deg)"
configs:
  qz: [0, 0, 0, 0, 0, 0, 0]
  qr: [0, -0.3, 0, -2.2, 0, 2.0, pi/4]
