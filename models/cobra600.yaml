# Adept (Omron) Cobra 600 SCARA, standard DH.
kingen: 1
name: cobra600
manufacturer: Omron Adept
description: Cobra 600 SCARA (RRPR)
source: "../shared/docs/kinematics-reference.md (Other robots: Cobra 600); ../shared/oracle/Cobra600.json"
units: m
dh:
  convention: standard
  links:
    - {theta: q1, d: 0.387, a: 0.325, alpha: 0,  qlim: [-50deg, 50deg]}
    - {theta: q2, d: 0,     a: 0.275, alpha: pi, qlim: [-88deg, 88deg]}
    - {type: P, theta: 0, d: q3, a: 0, alpha: 0, qlim: [0, 0.21]}
    - {theta: q4, d: 0,     a: 0,     alpha: 0,  qlim: [-360deg, 360deg]}
configs:
  qz: [0, 0, 0, 0]
