# A UR5 on a 2-axis linear base (gantry carriage): prismatic x, prismatic y, then the UR5's
# chain exactly as models/ur5.yaml (from its URDF, base_link to tool0). 8 joints: the
# closed-form IK locks the two linear axes (free joints 1, 2: _ikine_free takes qfree[2])
# and solves the UR5 (three parallel axes) for each value of them.
kingen: 1
name: gantry_ur5
description: "UR5 on a 2-axis linear base (x, y), 0.1 m carriage plate"
source: "models/ur5.yaml (UR5 URDF) on two prismatic axes"
ets: |
  Tx(q1)
  Ty(q2) Tz(0.1)
  Tz(0.089159) Rz(q3)
  Ty(0.13585) Ry(pi/2) Ry(q4)
  Ty(-0.1197) Tz(0.425) Ry(q5)
  Tz(0.39225) Ry(pi/2) Ry(q6)
  Ty(0.093) Rz(q7)
  Tz(0.09465) Ry(q8) Ty(0.0823) Rx(-pi/2)
qlim:
  - [0, 2.0]  # x axis (m)
  - [-0.5, 0.5]  # y axis (m)
  - [-6.28318530718, 6.28318530718]  # shoulder_pan_joint
  - [-6.28318530718, 6.28318530718]  # shoulder_lift_joint
  - [-3.14159265359, 3.14159265359]  # elbow_joint
  - [-6.28318530718, 6.28318530718]  # wrist_1_joint
  - [-6.28318530718, 6.28318530718]  # wrist_2_joint
  - [-6.28318530718, 6.28318530718]  # wrist_3_joint
