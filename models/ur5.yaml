# Imported from ur5_robot.urdf by `kingen import` (kingen 0.1.0): the chain from link base_link to link tool0.
# Each line of `ets` is one URDF joint: its origin (translation, then R = Rz(yaw) Ry(pitch) Rx(roll))
# and its motion. Edit freely; `kingen MODEL.yaml` reads it as any model.
kingen: 1
name: ur5
description: "ur5 from its URDF, base_link to tool0"
source: "URDF ur5_robot.urdf"
urdf:
  file: "ur5_robot.urdf"
  sha256: cede880fc2a987ef9dd23bbcda3e0ad1e7b1df8b58d638d100cfbff8ebc806cb
  base: "base_link"
  tip: "tool0"
  joints: ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
ets: |
  Tz(0.089159) Rz(q1)
  Ty(0.13585) Ry(pi/2) Ry(q2)
  Ty(-0.1197) Tz(0.425) Ry(q3)
  Tz(0.39225) Ry(pi/2) Ry(q4)
  Ty(0.093) Rz(q5)
  Tz(0.09465) Ry(q6) Ty(0.0823) Rx(-pi/2)
qlim:
  - [-6.28318530718, 6.28318530718]  # shoulder_pan_joint
  - [-6.28318530718, 6.28318530718]  # shoulder_lift_joint
  - [-3.14159265359, 3.14159265359]  # elbow_joint
  - [-6.28318530718, 6.28318530718]  # wrist_1_joint
  - [-6.28318530718, 6.28318530718]  # wrist_2_joint
  - [-6.28318530718, 6.28318530718]  # wrist_3_joint
