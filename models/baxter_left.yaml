# Rethink Robotics Baxter, left arm (7R, redundant), standard DH.
kingen: 1
name: baxter_left
manufacturer: Rethink Robotics
description: Baxter left arm
source: "../shared/docs/kinematics-reference.md (Other robots: Baxter left arm); ../shared/oracle/Baxter_left.json"
units: m
dh:
  convention: standard
  links:
    - {theta: q1, d: 0.27,  a: 0.069, alpha: -pi/2}
    - {theta: q2, d: 0,     a: 0,     alpha: pi/2, offset: pi/2}
    - {theta: q3, d: 0.364, a: 0.069, alpha: -pi/2}
    - {theta: q4, d: 0,     a: 0,     alpha: pi/2}
    - {theta: q5, d: 0.374, a: 0.01,  alpha: -pi/2}
    - {theta: q6, d: 0,     a: 0,     alpha: pi/2}
    - {theta: q7, d: 0.28,  a: 0,     alpha: 0}
base: {t: [0.064614, 0.25858, 0.119], rpy: [0, 0, 45deg]}
configs:
  qz: [0, 0, 0, 0, 0, 0, 0]
  qr: [0, -pi/2, -pi/2, 0, 0, 0, 0]
  qs: [0, 0, -pi/2, 0, 0, 0, 0]
  qn: [0, pi/4, pi/2, 0, pi/4, 0, 0]
