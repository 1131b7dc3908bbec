"""The free-joint class with two free joints (8-joint arms, two joints locked at the inputs
qfree[0], qfree[1]): a UR5 on a 2-axis linear base (models/gantry_ur5.yaml: free joints
1, 2, three parallel axes), a Puma 560 in modified DH on a lift with a tool slide, a base and
a tool (prismatic joints 2 and 8 free, spherical wrist), a UR5 on a 2R base (revolute
free joints) and the Panda on a lift (free joints 1, 5, chain inverted).
`_ikine_free(T, qfree[2], q)` in C double, C float, Python and numpy, judged with the numpy
reference FK and with FKs written here from the ETS and the DH table on
10,000 random configurations (20 % of the revolute joints at 0, ±π/2, π; the free joints
sampled too); unreachable and invalid input gives NaN rows; the default pair search, the
model key, the CLI option and the message when no pair leaves a solvable 6-joint chain."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

import kingen
from kingen import traj
from kingen.cli import main
from kingen.kinematics.ikine.free import default_pairs
from kingen.model import sampling
from kingen.verify import harness, reference
from kingen.verify import ikine as vik

from helpers import ROOT, load_model

PI = math.pi
_tmp = tempfile.TemporaryDirectory(prefix="kingen-free2-")
_built: dict[str, tuple[harness.Built, harness.Built]] = {}

# A Puma 560 in modified DH (Craig's table) on a lift along axis 1 (joint 2) with a tool
# slide along the last axis (joint 8), a mounting base and a tool, an offset and a flip:
# the prismatic joints are not first, and the class must be found from the geometry.
LIFT_PUMA = """\
kingen: 1
name: lift_puma_mdh
description: Puma 560 (modified DH) on a lift, with a tool slide
units: m
base: {t: [0.2, -0.3, 0.1], rpy: [0, 0, 30deg]}
tool: "Tz(0.05) Rx(10deg)"
dh:
  convention: modified
  links:
    - {theta: q1, d: 0.3, a: 0, alpha: 0, offset: 0.2, qlim: [-160deg, 160deg]}
    - {type: P, theta: 0, d: q2, a: 0, alpha: 0, qlim: [0, 0.5]}
    - {theta: q3, d: 0, a: 0, alpha: -pi/2, qlim: [-45deg, 225deg]}
    - {theta: q4, d: 0.15005, a: 0.4318, alpha: 0, flip: true, qlim: [-225deg, 45deg]}
    - {theta: q5, d: 0.4318, a: 0.0203, alpha: -pi/2, qlim: [-110deg, 170deg]}
    - {theta: q6, d: 0, a: 0, alpha: pi/2, qlim: [-100deg, 100deg]}
    - {theta: q7, d: 0, a: 0, alpha: -pi/2, qlim: [-266deg, 266deg]}
    - {type: P, theta: 0, d: q8, a: 0, alpha: 0, qlim: [0, 0.2]}
"""
# (alpha_{i-1}, a_{i-1}, d_i, theta offset, prismatic, flip) of LIFT_PUMA, for the FK below
LIFT_PUMA_MDH = [(0, 0, 0.3, 0.2, False, False), (0, 0, 0, 0, True, False),
                 (-PI / 2, 0, 0, 0, False, False), (0, 0.4318, 0.15005, 0, False, True),
                 (-PI / 2, 0.0203, 0.4318, 0, False, False), (PI / 2, 0, 0, 0, False, False),
                 (-PI / 2, 0, 0, 0, False, False), (0, 0, 0, 0, True, False)]

# A UR5 on a 2R base (two vertical revolute axes 0.5 m and 0.4 m apart, as a SCARA's):
# revolute free joints, named by the model key.
SCARA_UR5 = """\
kingen: 1
name: scara_ur5
description: UR5 on a 2R base
free_joint: [2, 1]
ets: |
  Rz(q1) Tx(0.5)
  Rz(q2) Tx(0.4) Tz(0.1)
  Tz(0.089159) Rz(q3)
  Ty(0.13585) Ry(pi/2) Ry(q4)
  Ty(-0.1197) Tz(0.425) Ry(q5)
  Tz(0.39225) Ry(pi/2) Ry(q6)
  Ty(0.093) Rz(q7)
  Tz(0.09465) Ry(q8) Ty(0.0823) Rx(-pi/2)
"""

# The Panda (models/panda.yaml's modified DH and tool) on a lift along its axis 1: the
# default search frees the lift and the elbow (joints 1, 5), whose locked chain's axes 1–3
# (the Panda's shoulder) meet: solved read from the tool back, two free symbols carried
# through the chain inversion.
LIFT_PANDA = """\
kingen: 1
name: lift_panda
description: Panda on a lift
units: m
dh:
  convention: modified
  links:
    - {type: P, theta: 0, d: q1, a: 0, alpha: 0, qlim: [0, 1.5]}
    - {theta: q2, d: 0.333, a: 0,       alpha: 0,     qlim: [-2.8973, 2.8973]}
    - {theta: q3, d: 0,     a: 0,       alpha: -pi/2, qlim: [-1.7628, 1.7628]}
    - {theta: q4, d: 0.316, a: 0,       alpha: pi/2,  qlim: [-2.8973, 2.8973]}
    - {theta: q5, d: 0,     a: 0.0825,  alpha: pi/2,  qlim: [-3.0718, -0.0698]}
    - {theta: q6, d: 0.384, a: -0.0825, alpha: -pi/2, qlim: [-2.8973, 2.8973]}
    - {theta: q7, d: 0,     a: 0,       alpha: pi/2,  qlim: [-0.0175, 3.7525]}
    - {theta: q8, d: 0.107, a: 0.088,   alpha: pi/2,  qlim: [-2.8973, 2.8973]}
tool: "Tz(0.103) Rz(-45deg)"
"""


def _rot(axis: str, a: np.ndarray) -> np.ndarray:
    """(M, 4, 4) rotations about a coordinate axis by the angles a (M,)."""
    c, s = np.cos(a), np.sin(a)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    out = np.tile(np.eye(4), (len(a), 1, 1))
    out[:, i, i], out[:, i, j], out[:, j, i], out[:, j, j] = c, -s, s, c
    return out


def _trans(axis: str, d: np.ndarray) -> np.ndarray:
    out = np.tile(np.eye(4), (len(d), 1, 1))
    out[:, "xyz".index(axis), 3] = d
    return out


def _ets_fk(lines: list[list[tuple[str, object]]], Q: np.ndarray) -> np.ndarray:
    """FK of an ETS given as (kind, value) with value a joint index (int) or a constant
    (float): the product of elementary transforms, written independently of kingen."""
    T = np.tile(np.eye(4), (len(Q), 1, 1))
    for kind, v in (e for line in lines for e in line):
        x = Q[:, v] if isinstance(v, int) else np.full(len(Q), float(v))
        T = T @ (_trans if kind[0] == "T" else _rot)(kind[1], x)
    return T


def _ur5(first: int) -> list[list[tuple[str, object]]]:
    """The UR5's ETS of models/ur5.yaml, its joints numbered from `first` (0-based)."""
    j = first
    return [[("Tz", 0.089159), ("Rz", j)],
            [("Ty", 0.13585), ("Ry", PI / 2), ("Ry", j + 1)],
            [("Ty", -0.1197), ("Tz", 0.425), ("Ry", j + 2)],
            [("Tz", 0.39225), ("Ry", PI / 2), ("Ry", j + 3)],
            [("Ty", 0.093), ("Rz", j + 4)],
            [("Tz", 0.09465), ("Ry", j + 5), ("Ty", 0.0823), ("Rx", -PI / 2)]]


def gantry_fk(Q: np.ndarray) -> np.ndarray:
    return _ets_fk([[("Tx", 0)], [("Ty", 1), ("Tz", 0.1)], *_ur5(2)], Q)


def scara_fk(Q: np.ndarray) -> np.ndarray:
    return _ets_fk([[("Rz", 0), ("Tx", 0.5)], [("Rz", 1), ("Tx", 0.4), ("Tz", 0.1)],
                    *_ur5(2)], Q)


def lift_puma_fk(Q: np.ndarray) -> np.ndarray:
    """Modified DH (Craig): T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i), between
    the base (Tx 0.2, Ty -0.3, Tz 0.1, Rz 30°) and the tool (Tz 0.05, Rx 10°)."""
    M = len(Q)
    T = _trans("x", np.full(M, 0.2)) @ _trans("y", np.full(M, -0.3)) \
        @ _trans("z", np.full(M, 0.1)) @ _rot("z", np.full(M, PI / 6))
    for i, (alpha, a, d, off, prismatic, flip) in enumerate(LIFT_PUMA_MDH):
        q = -Q[:, i] if flip else Q[:, i]
        theta = np.full(M, off) if prismatic else q + off
        dd = q + d if prismatic else np.full(M, d)
        T = T @ _rot("x", np.full(M, alpha)) @ _trans("x", np.full(M, a)) \
            @ _rot("z", theta) @ _trans("z", dd)
    return T @ _trans("z", np.full(M, 0.05)) @ _rot("x", np.full(M, PI / 18))


def built(name: str = "gantry_ur5") -> tuple[harness.Built, harness.Built]:
    """(double C + Python, float C) of a model (a shipped one, or a text of this file)."""
    if name not in _built:
        texts = {"lift_puma_mdh": LIFT_PUMA, "scara_ur5": SCARA_UR5, "lift_panda": LIFT_PANDA}
        robot = (kingen.load_text(texts[name], f"{name}.yaml") if name in texts
                 else load_model(name))
        sol = kingen.closed_form(robot)
        files = kingen.generate(robot, ["c", "python"], ["double", "float"])
        work = Path(_tmp.name) / name
        b = harness.build(robot, files, work, sol)
        ffi, lib = harness.compile_c(files, f"{name}_f", work / "f")
        _built[name] = (b, harness.Built(robot, ffi, lib, real="float", solution=sol))
    return _built[name]


def solve(lang: str, X: np.ndarray, QF: np.ndarray, name: str = "gantry_ur5") -> np.ndarray:
    b, bf = built(name)
    if lang == "C":
        return vik.c_ikine_free(b, b.solution, X, QF)
    if lang == "C float":
        return vik.c_ikine_free(bf, b.solution, X, QF)
    if lang == "Python":
        return np.array([b.py.ikine_free(list(x), list(q)) for x, q in zip(X, QF, strict=True)])
    return b.py.ikine_free_batch(X, QF)


def test_gantry_frees_its_linear_axes_by_default():
    """The pairs are tried prismatic joints first: for the gantry, joints 1 and 2 (the UR5
    left is a three-parallel-axes 6R); 28 pairs at most, (1, 2) first."""
    robot = load_model("gantry_ur5")
    pairs = default_pairs(robot)
    assert len(pairs) == 28 == len(set(pairs)) and pairs[0] == (0, 1)
    # then joint 1 with the revolute joints in the one-free order 3, 7, (1, 2,) 4, 5, 6, then
    # 8, and so on: 1-based (1, 3), (1, 7), (1, 4), (1, 5), (1, 6), (1, 8), (2, 3)
    assert pairs[1:8] == [(0, 2), (0, 6), (0, 3), (0, 4), (0, 5), (0, 7), (1, 2)]
    assert pairs[13:15] == [(2, 6), (2, 3)]
    sol = kingen.solve_ik(robot)
    assert sol.free == (0, 1) and sol.nsol == 8
    assert sol.cls == "free joints 1, 2 (three parallel axes)"


@pytest.mark.parametrize("lang", ["C", "C float", "Python", "numpy"])
def test_gantry_ikine_free_on_10000_configurations(lang):
    """qfree = the configuration's own joints 1, 2: every valid row reproduces its target
    (numpy reference FK and the ETS product written here; 1e-10, float 1e-3), holds qfree
    as given, q is among the rows unless the locked chain is singular there, and at least
    85 % of samples are recovered."""
    b, _ = built()
    robot, sol = b.robot, b.solution
    count = 10_000 if lang != "Python" else 1_000
    Q = sampling.with_degenerate(robot, count, seed=47)
    # the free joints are sampled too: uniform over their limits, not held anywhere
    assert np.ptp(Q[:, 0]) > 1.9 and np.ptp(Q[:, 1]) > 0.9
    X = reference.fkine(robot, Q).reshape(len(Q), -1)
    np.testing.assert_allclose(gantry_fk(Q), reference.fkine(robot, Q), atol=1e-12)
    S = solve(lang, X, Q[:, :2])
    ok = ~np.isnan(S).any(axis=2)
    assert ok.sum() > 6 * len(Q)
    given = Q[:, :2].astype(np.float32) if lang == "C float" else Q[:, :2]  # as passed
    np.testing.assert_array_equal(S[ok][:, :2], np.repeat(given, 8, axis=0)[ok.ravel()])
    tol = 1e-3 if lang == "C float" else 1e-10
    want = np.repeat(reference.fkine(robot, Q), 8, axis=0)[ok.ravel()]
    assert np.abs(reference.fkine(robot, S[ok]) - want).max() <= tol
    assert np.abs(gantry_fk(S[ok]) - want).max() <= tol
    d = S - Q[:, None, :]
    d[..., 2:] = (d[..., 2:] + PI) % (2 * PI) - PI
    recovered = (np.abs(d) <= (1e-3 if lang == "C float" else 1e-6)).all(axis=2).any(axis=1)
    assert recovered.mean() > 0.85
    if lang != "C float":
        miss = np.nonzero(~recovered)[0]
        singular = vik.at_singularity(robot, sol, Q[miss])
        assert singular.all(), Q[miss[~singular]][:3]


@pytest.mark.parametrize("lang", ["C", "C float", "Python", "numpy"])
def test_unreachable_and_invalid_input_give_nan_rows(lang):
    """Targets 1 km away at qfree pairs over [-1, 1]², a valid target with a NaN, Inf or
    huge value in either qfree, and a target that is not a rigid transform: every row NaN."""
    b, _ = built()
    far = np.repeat(vik.far_targets(b.solution), 4, axis=0)
    qf = np.tile([[-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0], [1.0, 1.0]], (3, 1))
    assert np.isnan(solve(lang, far, qf)).all()
    q = np.array([[0.5, 0.1, 0.3, -1.0, 1.2, 0.4, 0.9, 0.2]])
    good = reference.fkine(b.robot, q).reshape(1, -1)
    bad = good.copy()
    bad[0, 0] = 2.0  # not orthonormal
    X = np.vstack([good] * 6 + [bad])
    QF = np.array([[math.nan, 0.1], [0.5, math.nan], [math.inf, 0.1], [0.5, -math.inf],
                   [1e6, 0.1], [0.5, 1e6], [0.5, 0.1]])
    assert np.isnan(solve(lang, X, QF)).all()
    assert not np.isnan(solve(lang, good, q[:, :2])).all()


@pytest.mark.parametrize("name", ["lift_puma_mdh", "scara_ur5"])
def test_other_layouts_are_recognised_from_the_geometry(name):
    """The Puma on a lift in modified DH (prismatic joints 2 and 8, found first by the
    default search: spherical wrist) and the UR5 on a 2R base (revolute joints 1 and 2,
    the model key `free_joint: [2, 1]`: three parallel axes). 2,000 configurations in C
    at qfree = their own values: every valid row reproduces its target by the FK written
    here, q is recovered unless singular; the Python agrees with the C on 200."""
    b, _ = built(name)
    robot, sol = b.robot, b.solution
    free, cls, fk = {"lift_puma_mdh": ((1, 7), "spherical wrist", lift_puma_fk),
                     "scara_ur5": ((0, 1), "three parallel axes", scara_fk)}[name]
    assert sol.free == free and sol.nsol == 8
    assert sol.cls == f"free joints {free[0] + 1}, {free[1] + 1} ({cls})"
    Q = sampling.with_degenerate(robot, 2000, seed=53)
    np.testing.assert_allclose(fk(Q), reference.fkine(robot, Q), atol=1e-12)
    X = fk(Q).reshape(len(Q), -1)
    S = vik.c_ikine_free(b, sol, X, Q[:, list(free)])
    ok = ~np.isnan(S).any(axis=2)
    assert ok.any(axis=1).mean() > 0.9
    assert np.abs(fk(S[ok]) - np.repeat(fk(Q), 8, axis=0)[ok.ravel()]).max() <= 1e-10
    st = vik.evaluate(sol, Q, S)
    assert st.wrong == 0 and st.recovered > 0.8 * len(Q)
    py = solve("Python", X[:200], Q[:200, list(free)], name)
    np.testing.assert_allclose(py, S[:200], atol=1e-9)


def test_chain_inverted_with_two_free_joints():
    """The Panda on a lift: free joints 1, 5 by default, the 6R left solved by chain
    inversion. 1,000 configurations in C at qfree = their own joints 1, 5: every valid row
    reproduces its target (numpy reference, 1e-10), none wrong, q recovered unless
    singular; unreachable targets give NaN rows."""
    b, _ = built("lift_panda")
    robot, sol = b.robot, b.solution
    assert sol.free == (0, 4)
    assert sol.cls == "free joints 1, 5 (spherical wrist (axes 1–3 meet, chain inverted))"
    Q = sampling.with_degenerate(robot, 1000, seed=59)
    X = reference.fkine(robot, Q).reshape(len(Q), -1)
    S = vik.c_ikine_free(b, sol, X, Q[:, [0, 4]])
    ok = ~np.isnan(S).any(axis=2)
    assert ok.any(axis=1).mean() > 0.9
    want = np.repeat(reference.fkine(robot, Q), 8, axis=0)[ok.ravel()]
    assert np.abs(reference.fkine(robot, S[ok]) - want).max() <= 1e-10
    st = vik.evaluate(sol, Q, S)
    assert st.wrong == 0 and st.recovered > 0.8 * len(Q)
    assert vik.free_reachability(b, "C").max_error == 0


def test_no_pair_leaves_a_solvable_chain_message(capsys):
    """Baxter's arm (offset wrist) on a linear rail: no pair of its 8 joints leaves a
    6-joint chain in a closed-form class. One message naming each of the 28 pairs tried,
    in the documented order, exit status 3; within the derivation's budget."""
    text = (ROOT / "models" / "baxter_left.yaml").read_text()
    text = text.replace("name: baxter_left", "name: rail_baxter").replace(
        "  links:\n", "  links:\n    - {type: P, theta: 0, d: q0, a: 0, alpha: pi/2, "
        "qlim: [0, 1]}\n")
    for k in range(7, 0, -1):  # renumber q1 … q7 as q2 … q8
        text = text.replace(f"q{k}", f"q{k + 1}")
    text = text.replace("q0", "q1").split("configs:")[0]
    path = Path(_tmp.name) / "rail_baxter.yaml"
    path.write_text(text)
    robot = kingen.load(str(path))
    assert robot.structure == "PRRRRRRR"
    assert main(["ik", str(path)]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "8-joint arm: locking any pair of joints (28 pairs tried, prismatic joints " \
        "first)" in err
    assert err.count("locked (chain axes 1–6 = joints") == 28
    at = [err.index(f"joints {a + 1}, {b + 1} locked") for a, b in default_pairs(robot)]
    assert at == sorted(at)
    assert "closest approach 0.01 m" in err and "rail_baxter_ikine_num" in err


def test_free_joint_option_and_model_key(capsys):
    """--free-joint K1,K2 and `free_joint: [K1, K2]` pick the pair (in any order); a pair
    whose chain fits no class exits 3 naming it; bad values are located usage errors."""
    gantry = str(ROOT / "models" / "gantry_ur5.yaml")
    assert main(["ik", gantry, "--free-joint", "2,1"]) == 0
    assert "free joints 1, 2 (three parallel axes)" in capsys.readouterr().out
    assert main(["ik", gantry, "--free-joint", "1,3"]) == 3
    err = capsys.readouterr().err
    assert "8-joint arm, free joints 1, 3" in err and "joints 1, 3 locked (chain axes 1–6 " \
        "= joints 2, 4, 5, 6, 7, 8)" in err
    assert main(["ik", gantry, "--free-joint", "1"]) == 2
    assert "--free-joint of an 8-joint arm names two distinct joints, not 1" in \
        capsys.readouterr().err
    assert main(["ik", gantry, "--free-joint", "1,9"]) == 2
    assert "--free-joint must name joints 1 … 8" in capsys.readouterr().err
    assert main(["ik", str(ROOT / "models" / "iiwa14.yaml"), "--free-joint", "1,2"]) == 2
    assert "names one joint, not 1, 2" in capsys.readouterr().err
    text = (ROOT / "models" / "gantry_ur5.yaml").read_text()
    assert kingen.load_text(text + "free_joint: [2, 1]\n", "g.yaml").free_joint == (0, 1)
    lines = text.count("\n") + 1
    with pytest.raises(kingen.ModelError, match=rf"g.yaml:{lines}:.*names two distinct joints, "
                       "not 1, 1"):
        kingen.load_text(text + "free_joint: [1, 1]\n", "g.yaml")
    with pytest.raises(kingen.ModelError, match=rf"g.yaml:{lines}:.*must be a joint number "
                       "1 … 8, not '9'"):
        kingen.load_text(text + "free_joint: [1, 9]\n", "g.yaml")
    # one free joint stays a revolute one of a 7-joint arm
    iiwa = (ROOT / "models" / "iiwa14.yaml").read_text()
    assert kingen.load_text(iiwa + "free_joint: [3]\n", "i.yaml").free_joint == (2,)


def test_generation_note_and_signature(capsys, tmp_path):
    """The note names the class and the functions; the header declares
    `_ikine_free(const double T[16], const double qfree[2], double q[NSOL][DOF])` (and the
    float one with float), no plain `_ikine` and no `_ikine_nearest`."""
    assert main([str(ROOT / "models" / "gantry_ur5.yaml"), "--lang", "c", "--real", "both",
                 "--out", str(tmp_path / "g")]) == 0
    notes = [ln for ln in capsys.readouterr().err.splitlines() if "note:" in ln]
    assert len(notes) == 1
    assert "free joints 1, 2 (three parallel axes), 8 solutions for each value of joints 1 " \
        "and 2 (gantry_ur5_ikine_free with qfree[2]" in notes[0]
    h = (tmp_path / "g" / "gantry_ur5.h").read_text()
    assert "int gantry_ur5_ikine_free(const double T[16], const double qfree[2], " \
        "double q[GANTRY_UR5_NSOL][GANTRY_UR5_DOF]);" in h
    hf = (tmp_path / "g" / "gantry_ur5_f.h").read_text()
    assert "int gantry_ur5_f_ikine_free(const float T[16], const float qfree[2], " \
        "float q[GANTRY_UR5_F_NSOL][GANTRY_UR5_F_DOF]);" in hf
    assert "int gantry_ur5_ikine(" not in h and "int gantry_ur5_ikine_nearest(" not in h


def test_check_rows_of_two_free_joints():
    """kingen.check's IK rows for the gantry: ikine_free in C, Python and numpy on the
    10,000 + 1,000 samples within 1e-10 and no wrong row, 1 km targets all NaN, and no
    ikine_nearest rows (none is emitted)."""
    b, _ = built()
    rows = vik.check_rows(b, sampling.uniform(b.robot, 1000, 9))
    names = {(r.function, r.language) for r in rows}
    assert {("ikine_free", "C"), ("ikine_free", "Python"), ("ikine_free_batch", "Python/numpy"),
            ("ikine_free reachability", "C")} <= names
    assert not any("nearest" in r.function for r in rows)
    for r in rows:
        assert r.ok, r
        if r.function == "ikine_free":
            assert r.samples == 11_000


def test_path_holds_the_free_joints():
    """kingen.traj.ikine_path on the gantry (no _ikine_nearest for two free joints): a
    0.2 m line in x of 50 steps at a fixed orientation is followed in closed form with the
    linear axes held at their start (the UR5 reaches it), every pose reproduced (1e-10)."""
    robot = load_model("gantry_ur5")
    q0 = np.array([0.8, -0.1, 0.3, -1.2, 1.3, -0.4, 1.1, 0.2])
    Ts = np.repeat(reference.fkine(robot, q0[None]), 50, axis=0)
    Ts[:, 0, 3] += np.linspace(0.0, 0.2, 50)
    path = traj.ikine_path(robot, Ts, q0)
    assert path.method == "closed form" and path.failed == []
    np.testing.assert_array_equal(path.q[:, :2], np.repeat(q0[None, :2], 50, axis=0))
    assert np.abs(gantry_fk(path.q) - Ts).max() <= 1e-10
    assert np.abs(np.diff(path.q, axis=0)).max() < 0.1
