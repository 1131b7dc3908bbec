# Planar polar arm: a revolute base and a prismatic link along the arm.
kingen: 1
name: planar_rp
description: planar RP (polar) arm
source: "../shared/docs/kinematics-reference.md (structure strings: RP)"
units: m
planar: true
ets: "Rz(q1) Tx(q2)"
qlim: [[-pi, pi], [0.1, 1]]
configs:
  qz: [0, 0.5]
