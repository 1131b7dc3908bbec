"""Closed-form IK of 6R arms with three consecutive parallel axes (the UR family): class
recognised from the geometry, 8 solutions checked against an independent DH forward
kinematics written here, Hawkins's closed form (ur_kinematics) written here from the
paper, Pinocchio on the URDFs, and the random check (10,000 configurations, 20 %
degenerate) in C, Python and numpy; unreachable targets give NaN."""

from __future__ import annotations

import importlib.metadata
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

import kingen
from kingen.model import sampling
from kingen.verify import check, harness, ikine, reference

from helpers import ROOT, build_closed_form, dh

PI = math.pi
URDF_DIR = Path(str(importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/ur_description/urdf")))

# standard DH (Universal Robots' published tables): d1, a2, a3, d4, d5, d6
UR = {"ur3": (0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819),
      "ur5": (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
      "ur10": (0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922)}


def dh_text(name: str, alpha: str = "pi/2") -> str:
    d1, a2, a3, d4, d5, d6 = UR[name]
    return f"""kingen: 1
name: {name}_dh
dh:
  convention: standard
  links:
    - {{d: {d1}, alpha: {alpha}}}
    - {{a: {a2}}}
    - {{a: {a3}}}
    - {{d: {d4}, alpha: {alpha}}}
    - {{d: {d5}, alpha: -{alpha}}}
    - {{d: {d6}}}
"""


MODELS = {f"{n} DH": dh_text(n) for n in UR}
MODELS["ur3 DH, alpha as decimals"] = dh_text("ur3", "1.5707963267948966")
# not UR's numbers or layout: a1, d2, d3 nonzero, offsets on q2 and q5, flips on q3 and
# q6, a base and a tool
MODELS["generic: offsets, flips, base, tool"] = """kingen: 1
name: par_odd
dh:
  convention: standard
  links:
    - {d: 0.2, a: 0.05, alpha: pi/2}
    - {d: 0.03, a: -0.5, offset: 0.4}
    - {d: -0.02, a: -0.3, flip: true}
    - {d: 0.12, alpha: pi/2, offset: 0.5}
    - {d: 0.1, alpha: -pi/2, offset: 0.7}
    - {d: 0.07, flip: true, offset: pi}
base: "Tz(0.5) Rz(30deg) Tx(0.1)"
tool: {t: [0.01, 0.02, 0.1], rpy: [0.2, -0.1, 0.3]}
"""
MODELS["modified DH, permuted"] = """kingen: 1
name: par_mdh
dh:
  convention: modified
  links:
    - {d: 0.1}
    - {alpha: -pi/2, d: 0.1}
    - {a: 0.45}
    - {a: 0.4, d: -0.1}
    - {alpha: -pi/2, d: 0.11}
    - {alpha: pi/2, d: 0.09}
"""

_tmp = tempfile.TemporaryDirectory(prefix="kingen-par-")
_built: dict[str, harness.Built] = {}


def robot_of(key: str) -> kingen.Robot:
    if key.startswith("urdf "):
        return kingen.load(URDF_DIR / f"{key[5:]}_robot.urdf", base="base_link", tip="tool0")
    if key == "models/ur5.yaml":
        return kingen.load(ROOT / "models" / "ur5.yaml")
    return kingen.load_text(MODELS[key], "model.yaml")


def built(key: str) -> harness.Built:
    if key not in _built:
        robot = robot_of(key)
        _built[key] = build_closed_form(robot, Path(_tmp.name) / str(len(_built)))
    return _built[key]


def dh_links(name: str) -> list[tuple[float, float, float]]:
    d1, a2, a3, d4, d5, d6 = UR[name]
    return [(d1, 0, PI / 2), (0, a2, 0), (0, a3, 0), (d4, 0, PI / 2), (d5, 0, -PI / 2),
            (d6, 0, 0)]


def dh_fkine(name: str, q) -> np.ndarray:
    T = np.eye(4)
    for th, (d, a, al) in zip(q, dh_links(name), strict=True):
        T = T @ dh(th, d, a, al)
    return T


def hawkins(name: str, T: np.ndarray) -> list[np.ndarray]:
    """The UR closed form of Hawkins (2013), 'Analytic inverse kinematics for the Universal
    Robots UR-5/UR-10 arms', written from the paper: its real solutions (up to 8)."""
    d1, a2, a3, d4, d5, d6 = UR[name]
    out = []
    p5 = T[:3, 3] - d6 * T[:3, 2]  # the point where axes 5 and 6 meet
    for s1 in (1, -1):
        q1 = (math.atan2(p5[1], p5[0]) + s1 * math.acos(d4 / math.hypot(p5[0], p5[1]))
              + PI / 2)
        c1, n1 = math.cos(q1), math.sin(q1)
        for s5 in (1, -1):
            q5 = s5 * math.acos((T[0, 3] * n1 - T[1, 3] * c1 - d4) / d6)
            n5 = math.sin(q5)
            q6 = math.atan2((-T[0, 1] * n1 + T[1, 1] * c1) / n5,
                            (T[0, 0] * n1 - T[1, 0] * c1) / n5)
            # T14 = A1⁻¹ T (A5 A6)⁻¹: its origin is on axis 4, in the plane of axes 2-4
            T14 = (np.linalg.inv(dh(q1, d1, 0, PI / 2)) @ T
                   @ np.linalg.inv(dh(q5, d5, 0, -PI / 2) @ dh(q6, d6, 0, 0)))
            x, y = T14[0, 3], T14[1, 3]
            c3 = (x * x + y * y - a2 * a2 - a3 * a3) / (2 * a2 * a3)
            if abs(c3) > 1:  # the planar 2R cannot reach: no elbow solution here
                continue
            for s3 in (1, -1):
                q3 = s3 * math.acos(c3)
                q2 = math.atan2(y, x) - math.atan2(a3 * math.sin(q3), a2 + a3 * math.cos(q3))
                q234 = math.atan2(T14[1, 0], T14[0, 0])
                out.append(np.array([q1, q2, q3, q234 - q2 - q3, q5, q6]))
    return out


def wrapped(d):
    return (np.asarray(d) + PI) % (2 * PI) - PI


@pytest.mark.parametrize("key", list(MODELS) + ["models/ur5.yaml"])
def test_recognised_from_the_geometry(key):
    sol = kingen.solve_ik(robot_of(key))
    assert (sol.cls, sol.nsol, sol.target) == ("three parallel axes", 8, "T16")
    assert sol.branches == ["shoulder", "wrist", "elbow"]


@pytest.mark.parametrize("name", list(UR))
def test_eight_solutions_match_hawkins_and_an_independent_fk(name):
    b = built(f"{name} DH")
    rng = np.random.default_rng(11)
    total = 0
    for q in rng.uniform(-PI, PI, (40, 6)):
        T = dh_fkine(name, q)
        S = ikine.c_ikine(b, b.solution, T.reshape(1, -1))[0]
        valid = S[~np.isnan(S).any(axis=1)]
        for row in valid:
            np.testing.assert_allclose(dh_fkine(name, row), T, atol=1e-10)
        ref = [h for h in hawkins(name, T) if not np.isnan(h).any()]
        assert all(np.abs(dh_fkine(name, h) - T).max() < 1e-9 for h in ref)  # the formula
        assert len(valid) == len(ref) and len(ref) in (2, 4, 6, 8)
        for h in ref:  # the same solutions, in some order
            assert min(np.abs(wrapped(row - h)).max() for row in valid) < 1e-9
        assert min(np.abs(wrapped(row - q)).max() for row in valid) < 1e-9
        total += len(ref)
    assert total > 6 * 40  # most poses have all 8


@pytest.mark.parametrize("key", list(MODELS))
def test_random_check_every_language(key):
    """10,000 configurations (20 % of joints at 0, ±π/2, π) plus 1,000 uniform ones for
    the UR tables (models/ur5.yaml gets the same through test_codegen's check), 2,200 for
    the variants: residual ≤ 1e-10 for every valid row, q recovered unless singular, in
    C (ikine and ikine_config), Python and numpy; and ikine_nearest in C, Python and numpy
    (within the limits, no farther from q_prev than q away from singularities)."""
    b = built(key)
    count = 1000 if key.startswith("ur") else 200
    Q = sampling.uniform(b.robot, count, 1)
    rows = ikine.check_rows(b, Q)
    assert len(rows) == 14 and all(r.samples == 11 * count for r in rows)
    bad = [r for r in rows if not r.ok]
    assert not bad, "\n".join(map(str, bad))
    solved = [r for r in rows if r.function == "ikine" and r.language == "C"][0]
    assert "recovered" in solved.note


@pytest.mark.parametrize("key", ["ur5 DH", "models/ur5.yaml"])
def test_unreachable_targets_are_nan(key):
    b = built(key)
    sol = b.solution
    T = reference.fkine(b.robot, [[0.3, -1.0, 1.2, 0.4, 0.9, 0.2]])[0]
    far, axis = T.copy(), T.copy()
    far[:3, 3] = (3.0, 0.5, 0.2)  # beyond the reach
    axis[:2, 3] = 0.0  # p5 near axis 1, closer than the shoulder offset: no q1
    axis[:3, 3] += 0.08 * T[:3, 2]
    for X in (far, axis):
        x = X.reshape(1, -1)
        out = {"C": ikine.c_ikine(b, sol, x)[0], "C config": ikine.c_ikine_config(b, sol, x)[0],
               "Python": np.array(b.py.ikine(list(x[0])), dtype=float),
               "numpy": b.py.ikine_batch(x)[0]}
        for lang, S in out.items():
            assert S.shape == (8, 6) and np.isnan(S).all(), lang
    ok = ikine.c_ikine(b, sol, T.reshape(1, -1))[0]
    assert not np.isnan(ok).any()  # the same orientation, reachable: all 8


@pytest.mark.parametrize("lang", ["C", "Python", "numpy"])
def test_wrist_singularity_is_finite_and_exact(lang):
    """q5 = 0 (axis 6 along axes 2–4): ψ and q6 are one rotation; the solver picks a split
    whose planar 2R is reachable, even for the stretched arm (q3 = 0)."""
    b = built("ur5 DH")
    for q in ([0.3, -0.7, 0.0, 0.4, 0.0, 1.1], [1.0, 0.2, 0.5, -1.5, PI, -2.0]):
        T = dh_fkine("ur5", q)
        x = T.reshape(1, -1)
        S = {"C": ikine.c_ikine(b, b.solution, x)[0],
             "Python": np.array(b.py.ikine(list(x[0])), dtype=float),
             "numpy": b.py.ikine_batch(x)[0]}[lang]
        valid = S[~np.isnan(S).any(axis=1)]
        assert len(valid) >= 2
        for row in valid:
            np.testing.assert_allclose(dh_fkine("ur5", row), T, atol=1e-10)


def test_float_code():
    robot = robot_of("ur3 DH, alpha as decimals")
    files = kingen.generate(robot, ["c"], reals=["float"])
    report = check.check_float(robot, files, kingen.closed_form(robot))
    assert report.ok, report.table()
    assert any(r.function == "ikine residual" for r in report.rows)


@pytest.mark.parametrize("name", ["ur3", "ur5", "ur10"])
def test_urdf_fk_of_ik_against_pinocchio(name):
    pin = pytest.importorskip("pinocchio")
    path = URDF_DIR / f"{name}_robot.urdf"
    robot = kingen.load(path, base="base_link", tip="tool0")
    b = built(f"urdf {name}")
    assert b.solution.cls == "three parallel axes" and b.solution.nsol == 8
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    base, tool = model.getFrameId("base_link"), model.getFrameId("tool0")
    idx = [model.joints[model.getJointId(j)].idx_q for j in robot.urdf.joints]
    assert all(model.joints[model.getJointId(j)].nq == 1 for j in robot.urdf.joints)

    def pin_fk(q):
        v = pin.neutral(model)
        v[idx] = q
        pin.framesForwardKinematics(model, data, v)
        return (data.oMf[base].inverse() * data.oMf[tool]).homogeneous

    rng = np.random.default_rng(7)
    Q = rng.uniform(-PI, PI, (300, 6))
    X = np.array([pin_fk(q).reshape(-1) for q in Q])
    S = ikine.c_ikine(b, b.solution, X)
    count = 0
    for m in range(len(Q)):
        valid = S[m][~np.isnan(S[m]).any(axis=1)]
        for row in valid:
            np.testing.assert_allclose(pin_fk(row), X[m].reshape(4, 4), atol=1e-10)
            count += 1
        # the original configuration is among them (kingen's recovery tolerance)
        assert min(np.abs(wrapped(row - Q[m])).max() for row in valid) < 1e-6
    assert count > 6 * 300  # most poses have all 8 (the UR3 here: 2,072 of 2,400)


def test_neither_class_names_both_conditions():
    """Axes 2, 3, 4 parallel but 5 and 6 apart (a5 ≠ 0): the UR closed form does not apply."""
    text = dh_text("ur5").replace("{d: 0.09465, alpha: -pi/2}",
                                  "{d: 0.09465, a: 0.03, alpha: -pi/2}")
    with pytest.raises(kingen.IKError, match=r"axes 4, 5, 6 do not meet in one point: .*; "
                       r"axes 2, 3, 4 are parallel but axes 5 and 6 do not meet: closest "
                       r"approach 0.03 m"):
        kingen.kinematics.ikine.derive(kingen.load_text(text, "m.yaml"))
