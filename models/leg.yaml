# Robot leg, x forward and z down (the DHFactor leg example).
kingen: 1
name: leg
description: 3-joint robot leg
source: "../shared/docs/kinematics-reference.md (DH factorisation: robot leg, L1 = L2 = 0.1)"
units: m
parameters: {L1: 0.1, L2: 0.1}
ets: "Rz(q1) Rx(q2) Ty(L1) Rx(q3) Tz(L2)"
configs:
  qz: [0, 0, 0]
