# A 5-joint hobby arm as an ETS: base yaw, three parallel pitch joints, and a wrist roll
# about the approach axis; the gripper point 0.07 m out along the roll axis.
kingen: 1
name: pitch5
description: 5-DOF yaw-pitch-pitch-pitch-roll arm (ETS)
source: "written for the yaw-pitch IK class (issue 11, item 3)"
units: m
ets: "Tz(0.1) Rz(q1) Tx(0.02) Ry(q2) Tz(0.22) Ry(-q3) Tx(0.18) Tz(0.01) Ry(q4) Tx(0.05) Rx(q5) Tx(0.07)"
configs:
  qz: [0, 0, 0, 0, 0]
