# Hyper-redundant planar arm: 10 revolute joints, 0.1 m links.
kingen: 1
name: hyper
description: hyper-redundant planar arm, 10 links
source: "../shared/oracle/Hyper.json (roboticstoolbox-python 1.5.0 Hyper, N = 10, a = 0.1)"
units: m
planar: true
dh:
  convention: standard
  links:
    - {a: 0.1}
    - {a: 0.1}
    - {a: 0.1}
    - {a: 0.1}
    - {a: 0.1}
    - {a: 0.1}
    - {a: 0.1}
    - {a: 0.1}
    - {a: 0.1}
    - {a: 0.1}
configs:
  qz: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
