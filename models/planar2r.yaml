# Two-link planar arm.
kingen: 1
name: planar2r
description: planar 2R arm, unit links
source: "../shared/docs/kinematics-reference.md (planar examples, a1 = a2 = 1); ../shared/oracle/Planar2.json"
units: m
planar: true
parameters: {a1: 1, a2: 1}
ets: "Rz(q1) Tx(a1) Rz(q2) Tx(a2)"
configs:
  qz: [0, 0]
  q3040: [30deg, 40deg]
