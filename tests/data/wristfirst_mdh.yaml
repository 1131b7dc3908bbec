# A wrist-first arm of its own layout (tests/test_ikine_inverted.py, bench/gen_scale.py):
# modified DH, axes 1-3 meet 0.3 above the base frame, joints 4 and 5 parallel; offsets on
# q3 and q5, flips on q2 and q6, a base and a tool.
kingen: 1
name: wristfirst_mdh
dh:
  convention: modified
  links:
    - {d: 0.3, qlim: [-170deg, 170deg]}
    - {alpha: -pi/2, flip: true}
    - {alpha: pi/2, d: 0.05, offset: 0.4}
    - {alpha: -pi/2, a: 0.4, d: 0.1}
    - {a: 0.35, d: -0.08, offset: -0.3}
    - {alpha: pi/2, a: 0.05, d: 0.12, flip: true, qlim: [-200deg, 200deg]}
base: "Tz(0.4) Rx(20deg) Ty(0.1)"
tool: {t: [0.01, 0.02, 0.1], rpy: [0.2, -0.1, 0.3]}
