# One-link planar arm.
kingen: 1
name: planar1r
description: planar 1R arm, unit link
source: "../shared/docs/kinematics-reference.md (planar examples, a1 = 1)"
units: m
planar: true
parameters: {a1: 1}
ets: "Rz(q1) Tx(a1)"
configs:
  qz: [0]
  q30: [30deg]
