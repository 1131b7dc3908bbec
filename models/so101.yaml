# Imported from so101.urdf by `kingen import` (kingen 0.1.0): the chain from link base_link to link gripper_frame_link.
# Each line of `ets` is one URDF joint: its origin (translation, then R = Rz(yaw) Ry(pitch) Rx(roll))
# and its motion. Edit freely; `kingen MODEL.yaml` reads it as any model.
kingen: 1
name: so101
description: "so101_new_calib from its URDF, base_link to gripper_frame_link"
source: "URDF so101.urdf"
urdf:
  file: "so101.urdf"
  sha256: 80dc2c1029838e94687580eab3c1308ce11a0af67fa383362d44564071bf8c34
  base: "base_link"
  tip: "gripper_frame_link"
  joints: ["shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll"]
ets: |
  Tx(0.0388353) Ty(-8.97657e-09) Tz(0.0624) Rz(-pi) Rx(pi) Rz(q1)
  Tx(-0.0303992) Ty(-0.0182778) Tz(-0.0542) Ry(-pi/2) Rx(-pi/2) Rz(q2)
  Tx(-0.11257) Ty(-0.028) Tz(1.73763e-16) Rz(pi/2) Rz(q3)
  Tx(-0.1349) Ty(0.0052) Tz(3.62355e-17) Rz(-pi/2) Rz(q4)
  Tx(5.55112e-17) Ty(-0.0611) Tz(0.0181) Rz(pi) Ry(0.0486795) Rx(pi/2) Rz(q5) Tx(-0.0079) Ty(-0.000218121) Tz(-0.0981274) Ry(pi)
qlim:
  - [-1.91986, 1.91986]  # shoulder_pan
  - [-1.74533, 1.74533]  # shoulder_lift
  - [-1.69, 1.69]  # elbow_flex
  - [-1.65806, 1.65806]  # wrist_flex
  - [-2.74385, 2.84121]  # wrist_roll
