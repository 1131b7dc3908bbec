# Three-link planar arm.
kingen: 1
name: planar3r
description: planar 3R arm, unit links
source: "../shared/oracle/Planar3.json (roboticstoolbox-python Planar3)"
units: m
planar: true
parameters: {a1: 1, a2: 1, a3: 1}
ets: "Rz(q1) Tx(a1) Rz(q2) Tx(a2) Rz(q3) Tx(a3)"
configs:
  qz: [0, 0, 0]
