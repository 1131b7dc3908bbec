# The UR5 (Universal Robots' standard DH table) written from the tool back: axes 3, 4, 5
# parallel and axes 1, 2 meeting; found by chain inversion:
# `python bench/ikine_bench.py --model bench/ur5_back.yaml`.
kingen: 1
name: ur5_back
description: UR5 read from the tool back (for the benchmark)
ets: "Tz(-0.0823) Rz(-q1) Rx(pi/2) Tz(-0.09465) Rz(-q2) Rx(-pi/2) Tz(-0.10915) Rz(-q3)
      Tx(0.39225) Rz(-q4) Tx(0.425) Rz(-q5) Rx(-pi/2) Tz(-0.089159) Rz(-q6)"
