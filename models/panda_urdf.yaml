# Imported from panda.urdf by `kingen import` (kingen 0.1.0): the chain from link panda_link0 to link panda_hand_tcp.
# Each line of `ets` is one URDF joint: its origin (translation, then R = Rz(yaw) Ry(pitch) Rx(roll))
# and its motion. Edit freely; `kingen MODEL.yaml` reads it as any model.
kingen: 1
name: panda_urdf
description: "panda from its URDF, panda_link0 to panda_hand_tcp"
source: "URDF panda.urdf"
urdf:
  file: "panda.urdf"
  sha256: 63792d2679f22c4e41cda2c4d9d903644e628970ad0656b9eec8485113941555
  base: "panda_link0"
  tip: "panda_hand_tcp"
  joints: ["panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5", "panda_joint6", "panda_joint7"]
ets: |
  Tz(0.333) Rz(q1)
  Rx(-pi/2) Rz(q2)
  Ty(-0.316) Rx(pi/2) Rz(q3)
  Tx(0.0825) Rx(pi/2) Rz(q4)
  Tx(-0.0825) Ty(0.384) Rx(-pi/2) Rz(q5)
  Rx(pi/2) Rz(q6)
  Tx(0.088) Rx(pi/2) Rz(q7) Tz(0.107) Rz(-pi/4) Tz(0.1034)
qlim:
  - [-2.8973, 2.8973]  # panda_joint1
  - [-1.7628, 1.7628]  # panda_joint2
  - [-2.8973, 2.8973]  # panda_joint3
  - [-3.0718, -0.0698]  # panda_joint4
  - [-2.8973, 2.8973]  # panda_joint5
  - [-0.0175, 3.7525]  # panda_joint6
  - [-2.8973, 2.8973]  # panda_joint7
