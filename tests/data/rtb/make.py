"""Write tests/data/rtb/traj.json: roboticstoolbox-python's trajectories for the inputs
tests/test_traj.py gives kingen.traj (an independent oracle, stored so that the tests
need no toolbox).

Run in an environment with roboticstoolbox-python (it pins its own numpy and scipy):
    python -m venv rtb && rtb/bin/pip install roboticstoolbox-python==1.5.0
    rtb/bin/python tests/data/rtb/make.py
"""

import json
from pathlib import Path

import numpy as np
import roboticstoolbox as rtb
from spatialmath import SE3

out = {"version": rtb.__version__}

# quintic and trapezoidal: scalar profiles (the toolbox's quintic is its jtraj per joint)
for name, args, kw in [("quintic_rest", (0.3, -1.2, np.linspace(0, 1, 51)), {}),
                       ("quintic_vel", (0.3, -1.2, np.linspace(0, 2, 41)),
                        {"qd0": 0.5, "qdf": -1.0}),
                       ("trapezoidal", (0.2, 1.7, 61), {}),
                       ("trapezoidal_V", (0.2, 1.7, np.linspace(0, 3, 61)), {"V": 0.8})]:
    f = rtb.quintic if name.startswith("quintic") else rtb.trapezoidal
    tr = f(*args, **kw)
    out[name] = {"t": np.asarray(tr.t).tolist(), "q": np.asarray(tr.q).ravel().tolist(),
                 "qd": np.asarray(tr.qd).ravel().tolist(),
                 "qdd": np.asarray(tr.qdd).ravel().tolist()}

q0, qf = np.array([0.1, -0.4, 1.2]), np.array([1.0, 0.6, -0.3])
tr = rtb.jtraj(q0, qf, np.linspace(0, 1.5, 31), qd0=[0.2, 0, -0.1], qd1=[0, 0.3, 0])
out["jtraj"] = {"t": tr.t.tolist(), "q": tr.q.tolist(), "qd": tr.qd.tolist(),
                "qdd": tr.qdd.tolist()}

# the walker's foot cycle (the textbook's via points and segment times, no blend)
xf, xb, y, zu, zd = 50, -50, 50, 20, 50
path = np.array([[xf, y, zd], [xb, y, zd], [xb, y, zu], [xf, y, zu], [xf, y, zd]]) * 1e-3
tr = rtb.mstraj(path, 0.01, 0, tsegment=[0, 3, 0.25, 0.5, 0.25], q0=path[0])
out["walker"] = {"path": path.tolist(), "t": tr.t.tolist(), "q": tr.q.tolist()}

T0 = SE3(0.4, -0.2, 0.3) * SE3.RPY(0.1, 0.2, 0.3)
T1 = SE3(-0.1, 0.5, 0.6) * SE3.RPY(-1.0, 0.4, 2.5)
out["ctraj"] = {"T0": T0.A.tolist(), "T1": T1.A.tolist(),
                "T": [T.A.tolist() for T in rtb.ctraj(T0, T1, 11)]}

Path(__file__).with_name("traj.json").write_text(json.dumps(out) + "\n")
