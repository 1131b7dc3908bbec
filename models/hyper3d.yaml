# Hyper-redundant spatial arm: 10 revolute joints, 0.1 m links, successive axes at 90 deg.
kingen: 1
name: hyper3d
description: hyper-redundant spatial arm, 10 links
source: "../shared/oracle/Hyper3d.json (roboticstoolbox-python 1.5.0 Hyper3d, N = 10, a = 0.1)"
units: m
dh:
  convention: standard
  links:
    - {a: 0.1, alpha: pi/2}
    - {a: 0.1, alpha: pi/2}
    - {a: 0.1, alpha: pi/2}
    - {a: 0.1, alpha: pi/2}
    - {a: 0.1, alpha: pi/2}
    - {a: 0.1, alpha: pi/2}
    - {a: 0.1, alpha: pi/2}
    - {a: 0.1, alpha: pi/2}
    - {a: 0.1, alpha: pi/2}
    - {a: 0.1, alpha: pi/2}
configs:
  qz: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
