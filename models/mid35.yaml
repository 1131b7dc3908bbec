# A 6R arm whose axes 3, 4 and 5 meet in one point (an elbow roll-pitch pair before a long
# forearm roll), with a shoulder offset, a lateral offset and a tool: standard DH, SI units.
kingen: 1
name: mid35
description: 6R arm with axes 3, 4, 5 meeting (Pieper, middle), shoulder offset 0.15 m
source: "kingen test model: a plausible layout, not a product"
units: m
dh:
  convention: standard
  links:
    - {theta: q1, d: 0.4,  a: 0.15, alpha: pi/2,  qlim: [-170deg, 170deg]}
    - {theta: q2, d: 0,    a: 0.6,  alpha: 0,     qlim: [-120deg, 120deg]}
    - {theta: q3, d: 0.1,  a: 0,    alpha: pi/2,  qlim: [-170deg, 170deg]}
    - {theta: q4, d: 0,    a: 0,    alpha: -pi/2, qlim: [-120deg, 120deg]}
    - {theta: q5, d: 0.5,  a: 0.08, alpha: pi/2,  qlim: [-270deg, 270deg]}
    - {theta: q6, d: 0.1,  a: 0,    alpha: 0,     qlim: [-270deg, 270deg]}
tool: "Tz(0.05) Rx(10deg)"
configs:
  qz: [0, 0, 0, 0, 0, 0]
  qr: [0, pi/2, 0, pi/2, 0, 0]
