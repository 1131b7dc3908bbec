# KUKA LBR iiwa 14 R820 (7R, SRS: shoulder, elbow, spherical wrist), standard DH,
# SI units (metres, radians).
kingen: 1
name: iiwa14
manufacturer: KUKA
description: LBR iiwa 14 R820
source: "KUKA LBR iiwa 14 R820 specification (link lengths 0.36, 0.42, 0.4, 0.126 m; axis ranges)"
units: m
dh:
  convention: standard
  links:
    - {theta: q1, d: 0.36,  a: 0, alpha: -pi/2, qlim: [-170deg, 170deg]}
    - {theta: q2, d: 0,     a: 0, alpha: pi/2,  qlim: [-120deg, 120deg]}
    - {theta: q3, d: 0.42,  a: 0, alpha: pi/2,  qlim: [-170deg, 170deg]}
    - {theta: q4, d: 0,     a: 0, alpha: -pi/2, qlim: [-120deg, 120deg]}
    - {theta: q5, d: 0.4,   a: 0, alpha: -pi/2, qlim: [-170deg, 170deg]}
    - {theta: q6, d: 0,     a: 0, alpha: pi/2,  qlim: [-120deg, 120deg]}
    - {theta: q7, d: 0.126, a: 0, alpha: 0,     qlim: [-175deg, 175deg]}
configs:
  qz: [0, 0, 0, 0, 0, 0, 0]
  qr: [0, pi/6, 0, -pi/2, 0, pi/3, 0]
