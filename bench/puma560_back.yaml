# The Puma 560 (models/puma560.yaml, d1 = 0, d3 = 0.15) written from the tool back: each
# standard DH link's inverse Rx(-alpha) Tx(-a) Tz(-d) Rz(-theta), in reverse order, so that
# joint k here is the Puma's joint 7 - k and axes 1-3 meet. The closed form is found by
# chain inversion: `python bench/ikine_bench.py --model bench/puma560_back.yaml`.
kingen: 1
name: puma560_back
description: Puma 560 read from the tool back (a wrist-first arm, for the benchmark)
ets: "Rz(-q1) Rx(pi/2) Rz(-q2) Rx(-pi/2) Tz(-0.4318) Rz(-q3) Rx(pi/2) Tx(-0.0203)
      Tz(-0.15) Rz(-q4) Tx(-0.4318) Rz(-q5) Rx(-pi/2) Rz(-q6)"
qlim: [[-266deg, 266deg], [-100deg, 100deg], [-110deg, 170deg], [-225deg, 45deg],
       [-45deg, 225deg], [-160deg, 160deg]]
