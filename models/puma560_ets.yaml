# Puma 560 written from its drawing as an ETS (the DHFactor example).
kingen: 1
name: puma560_ets
manufacturer: Unimation
description: Puma 560 as an elementary transform sequence
source: "../shared/docs/kinematics-reference.md (DH factorisation: Puma written from its drawing); Corke 2007, IEEE T-RO 23(3)"
units: m
parameters:
  L1: 0
  L2: -0.2337
  L3: 0.4318
  L4: 0.0203
  L5: 0.0837
  L6: 0.4318
ets: "Tz(L1) Rz(q1) Ry(q2) Ty(L2) Tz(L3) Ry(q3) Tx(L4) Ty(L5) Tz(L6) Rz(q4) Ry(q5) Rz(q6)"
qlim: [[-160deg, 160deg], [-225deg, 45deg], [-45deg, 225deg], [-110deg, 170deg],
       [-100deg, 100deg], [-266deg, 266deg]]
configs:
  qz: [0, 0, 0, 0, 0, 0]
