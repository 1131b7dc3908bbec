# ABB IRB 140, standard DH (first link offset a1 = 0.07).
kingen: 1
name: irb140
manufacturer: ABB
description: IRB 140
source: "../shared/oracle/IRB140.json (roboticstoolbox-python 1.5.0 IRB140)"
units: m
dh:
  convention: standard
  links:
    - {theta: q1, d: 0.352, a: 0.07, alpha: -pi/2, qlim: [-180deg, 180deg]}
    - {theta: q2, d: 0,     a: 0.36, alpha: 0,     qlim: [-100deg, 100deg]}
    - {theta: q3, d: 0,     a: 0,    alpha: -pi/2, qlim: [-220deg, 60deg]}
    - {theta: q4, d: 0.38,  a: 0,    alpha: pi/2,  qlim: [-200deg, 200deg]}
    - {theta: q5, d: 0,     a: 0,    alpha: -pi/2, qlim: [-120deg, 120deg]}
    - {theta: q6, d: 0.065, a: 0,    alpha: 0,     qlim: [-400deg, 400deg]}
configs:
  qz: [0, 0, 0, 0, 0, 0]
  qr: [0, -pi/2, pi/2, 0, pi/2, -pi/2]
  qd: [0, -pi/2, pi, 0, 0, -pi/2]
