"""Closed-form IK of 6R arms whose axes 3, 4, 5 meet in a point (and, by chain inversion,
axes 2, 3, 4): class recognised from the geometry (a standard-DH model, a modified-DH one
with offsets, flips, base and tool, and the model written backwards by hand here), the
random check (10,000 configurations, 20 % of joints at 0, ±π/2, π, every valid row through
the numpy reference to 1e-10, q recovered unless singular) in C, Python and numpy, float
C, unreachable targets NaN, the runtime degeneracies (axes 1 and 6 parallel, q6 = π), the
quartic's root finder against numpy.roots, and the one message of a near miss."""

from __future__ import annotations

import math
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

import kingen
from kingen.cli import main
from kingen.codegen import emit
from kingen.kinematics.guards import poly4_roots
from kingen.model import sampling
from kingen.verify import check, harness, ikine, reference
from kingen.verify.batch import check_batch

from helpers import ROOT, build_closed_form, dh

PI = math.pi
STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion",
          "-Wdouble-promotion", "-Wstrict-prototypes", "-Wmissing-prototypes", "-Werror"]
MID = "three axes meeting (axes 3–5 meet in a point)"
MID_INVERTED = "three axes meeting (axes 2–4 meet in a point, chain inverted)"

# models/mid35.yaml written from the tool back by hand (each link's inverse Rx(−α) Tx(−a)
# Tz(−d) Rz(−θ), in reverse order, the tool's inverse first): joint k is mid35's 7 − k,
# so its axes 2, 3, 4 meet
MID_BACK = """kingen: 1
name: mid24_back
ets: "Rx(-10deg) Tz(-0.05) Tz(-0.1) Rz(-q1) Rx(-pi/2) Tx(-0.08) Tz(-0.5) Rz(-q2) Rx(pi/2)
      Rz(-q3) Rx(-pi/2) Tz(-0.1) Rz(-q4) Tx(-0.6) Rz(-q5) Rx(-pi/2) Tx(-0.15) Tz(-0.4)
      Rz(-q6)"
qlim: [[-270deg, 270deg], [-270deg, 270deg], [-120deg, 120deg], [-170deg, 170deg],
       [-120deg, 120deg], [-170deg, 170deg]]
"""
# not mid35's numbers or layout: modified DH, a flip on q2, offsets on q3 and q6, axes 3–5
# meeting at the origin of frame 3, a base and a tool
MID_MDH = """kingen: 1
name: mid35_mdh
dh:
  convention: modified
  links:
    - {d: 0.3}
    - {alpha: pi/2, a: 0.1, d: -0.05, flip: true}
    - {a: 0.55, d: 0.08, offset: 0.3}
    - {alpha: -pi/2}
    - {alpha: pi/2, d: 0.45, qlim: [-270deg, 270deg]}
    - {alpha: -pi/2, a: 0.07, d: 0.1, offset: -0.4}
base: "Tz(0.5) Rz(30deg) Tx(0.1)"
tool: "Tx(0.01) Tz(0.1) Ry(-30deg)"
"""
# mid35 without its shoulder offset: axes 1 and 2 meet, q6 and q2 by acos (no quartic)
MID_MEET = (ROOT / "models" / "mid35.yaml").read_text().replace(
    "name: mid35", "name: mid35_meet").replace("a: 0.15, alpha: pi/2", "a: 0, alpha: pi/2")
MODELS = {"mid35": None, "modified DH, offsets, flips": MID_MDH, "backward (axes 2-4)": MID_BACK,
          "axes 1 and 2 meet": MID_MEET}
CLASSES = {"mid35": MID, "modified DH, offsets, flips": MID, "backward (axes 2-4)": MID_INVERTED,
           "axes 1 and 2 meet": MID}
BRANCHES = {"mid35": ["root bit 0", "root bit 1", "wrist"],
            "modified DH, offsets, flips": ["root bit 0", "root bit 1", "wrist"],
            "backward (axes 2-4)": ["root bit 0", "root bit 1", "base wrist"],
            "axes 1 and 2 meet": ["joint 6", "joint 2", "wrist"]}
# standard DH of models/mid35.yaml, (d, a, alpha), written here
MID35_LINKS = [(0.4, 0.15, PI / 2), (0, 0.6, 0), (0.1, 0, PI / 2), (0, 0, -PI / 2),
               (0.5, 0.08, PI / 2), (0.1, 0, 0)]

_tmp = tempfile.TemporaryDirectory(prefix="kingen-mid-")
_built: dict[str, harness.Built] = {}


def robot_of(key: str) -> kingen.Robot:
    if MODELS[key] is None:
        return kingen.load(ROOT / "models" / f"{key}.yaml")
    return kingen.load_text(MODELS[key], "model.yaml")


def built(key: str) -> harness.Built:
    if key not in _built:
        robot = robot_of(key)
        _built[key] = build_closed_form(robot, Path(_tmp.name) / str(len(_built)))
    return _built[key]


def mid35_fkine(q) -> np.ndarray:
    T = np.eye(4)
    for th, (d, a, al) in zip(q, MID35_LINKS, strict=True):
        T = T @ dh(th, d, a, al)
    c, s = math.cos(math.radians(10)), math.sin(math.radians(10))
    return T @ np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0.05], [0, 0, 0, 1]])


def wrapped(d):
    return (np.asarray(d) + PI) % (2 * PI) - PI


@pytest.mark.parametrize("key", list(MODELS))
def test_recognised_from_the_geometry(key):
    sol = kingen.solve_ik(robot_of(key))
    assert (sol.cls, sol.nsol, sol.target) == (CLASSES[key], 8, "T16")
    assert sol.branches == BRANCHES[key]
    assert sorted(s.joint for s in sol.steps if s.joint is not None) == list(range(6))


def test_models_are_the_arms_written_here():
    """mid35's FK is the DH table written here; the backward arm's is its inverse."""
    Q = sampling.with_degenerate(robot_of("mid35"), 200, 3)
    want = np.array([mid35_fkine(q) for q in Q])
    assert np.abs(reference.fkine(robot_of("mid35"), Q) - want).max() < 1e-12
    back = reference.fkine(robot_of("backward (axes 2-4)"), Q[:, ::-1])
    assert np.abs(back - np.linalg.inv(want)).max() < 1e-12


@pytest.mark.parametrize("key", list(MODELS))
def test_random_check_every_language(key):
    """2,200 configurations for mid35 (2,000 with 20 % of joints at 0, ±π/2, π, and 200
    uniform; test_codegen runs `kingen models/mid35.yaml --check`'s 11,022), 660 for the
    variants: every valid row reproduces its target to 1e-10 through the numpy reference,
    q recovered unless singular, in C (ikine, ikine_config), Python and numpy;
    ikine_nearest in C, Python and numpy."""
    b = built(key)
    count = 200 if key == "mid35" else 60
    Q = sampling.uniform(b.robot, count, 1)
    rows = ikine.check_rows(b, Q)
    assert len(rows) == 14 and all(r.samples == 11 * count for r in rows)
    bad = [r for r in rows if not r.ok]
    assert not bad, "\n".join(map(str, bad))
    solved = [r for r in rows if r.function == "ikine" and r.language == "C"][0]
    assert solved.max_error <= 1e-10 and "recovered" in solved.note


@pytest.mark.parametrize("q", [[0.3, 0, 0, PI / 2, 0, 0.7], [0.3, 0, PI, -PI / 2, PI, PI],
                               [0.4, -0.3, 1.1, 0.7, -0.5, PI], [0, PI / 2, 0, PI / 2, 0, 0],
                               [1.2, 0.3, -0.8, 0.6, 2.0, -PI / 2]])
def test_degenerate_runtime_geometry_is_exact(q):
    """Axis 6 parallel to axis 1 (the first two: the q6-circle's (z, w) image is a segment
    traced twice), and q6 = π or ±π/2 (a root of the plain tan(q6/2) quartic at infinity):
    still every row exact and q among the rows, in C, Python and numpy (FK written here)."""
    b = built("mid35")
    T = mid35_fkine(q)
    x = T.reshape(1, -1)
    out = {"C": ikine.c_ikine(b, b.solution, x)[0],
           "Python": np.array(b.py.ikine(list(x[0])), dtype=float),
           "numpy": b.py.ikine_batch(x)[0]}
    for lang, S in out.items():
        rows = S[~np.isnan(S).any(axis=1)]
        assert len(rows) >= 2, lang
        err = max(np.abs(mid35_fkine(r) - T).max() for r in rows)
        assert err < 1e-10, (lang, err)
        d = np.abs(wrapped(rows - np.array(q))).max(axis=1).min()
        assert d < 1e-7, (lang, d)


@pytest.mark.parametrize("key", ["mid35", "backward (axes 2-4)"])
def test_unreachable_targets_are_nan(key):
    b = built(key)
    T = reference.fkine(b.robot, [[0.3, -1.0, 1.2, 0.4, 0.9, 0.2]])[0]
    far = T.copy()
    far[:3, 3] = (3.0, 0.5, 0.2)  # beyond the reach
    x = far.reshape(1, -1)
    out = {"C": ikine.c_ikine(b, b.solution, x)[0],
           "C config": ikine.c_ikine_config(b, b.solution, x)[0],
           "Python": np.array(b.py.ikine(list(x[0])), dtype=float),
           "numpy": b.py.ikine_batch(x)[0]}
    for lang, S in out.items():
        assert S.shape == (8, 6) and np.isnan(S).all(), lang
    ok = ikine.c_ikine(b, b.solution, T.reshape(1, -1))[0]
    assert (~np.isnan(ok).any(axis=1)).sum() >= 2


def test_float_code():
    robot = robot_of("mid35")
    files = kingen.generate(robot, ["c"], reals=["float"])
    report = check.check_float(robot, files, kingen.closed_form(robot), count=300)
    assert report.ok, report.table()
    assert any(r.function == "ikine residual" for r in report.rows)


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_strict_compile(compiler, tmp_path):
    assert shutil.which(compiler), f"{compiler} is required (.ci/run installs it)"
    robot = robot_of("mid35")
    files = kingen.generate(robot, ["c"], reals=["double", "float"])
    emit.write_files(files, tmp_path)
    for stem in (robot.name, f"{robot.name}_f"):
        subprocess.run([compiler, *STRICT, "-c", str(tmp_path / f"{stem}.c"), "-o",
                        str(tmp_path / f"{stem}.o")], check=True, capture_output=True, text=True)


def _quartics(rng: np.random.Generator, count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(coefficients, real roots ascending) of random quartics: 0, 2 or 4 real roots
    (scales 0.1 to 10, a complex pair otherwise), a double root, a tiny leading term."""
    out = []
    for k in range(count):
        n = (0, 2, 4)[k % 3]
        r = np.sort(rng.normal(size=n) * rng.choice([0.1, 1.0, 10.0]))
        p = np.poly(r) if n else np.array([1.0])
        for _ in range((4 - n) // 2):
            a, b = rng.normal(), abs(rng.normal()) + 0.05
            p = np.polymul(p, [1.0, -2 * a, a * a + b * b])
        out.append((p * rng.normal(), r))
    out.append((np.poly([-1.0, 0.5, 0.5, 2.0]), np.array([-1.0, 0.5, 0.5, 2.0])))
    out.append((np.poly([-3e3, -0.2, 0.1, 0.7]) / 3e3, np.array([-3e3, -0.2, 0.1, 0.7])))
    return out


def test_quartic_roots_against_numpy():
    """The root finder of the generated code (Python scalar and numpy batch, and the one
    the derivation evaluates with) against numpy.roots: every real root, ascending, NaN for
    the missing ones; a double root twice."""
    b = built("mid35")
    py = b.py
    cases = _quartics(np.random.default_rng(7), 300)
    C = np.array([c for c, _ in cases])
    mono = (C[:, 1:] / C[:, :1]).T
    crit = [py._kg_poly4_crit_batch(np.full(len(C), float(j)), *mono) for j in range(3)]
    for k in range(4):
        batch = py._kg_poly4_root_batch(np.full(len(C), float(k)), *mono, *crit)
        for n, ((c, want), got_b) in enumerate(zip(cases, batch, strict=True)):
            m = [float(v) for v in mono[:, n]]
            x = [py._kg_poly4_crit(float(j), *m) for j in range(3)]
            got = py._kg_poly4_root(float(k), *m, *x)
            ours = poly4_roots(*map(float, c))
            ours_k = ours[k] if k < len(ours) else math.nan
            if k < len(want):
                roots = np.roots(c)
                ref = np.sort(roots.real[np.abs(roots.imag) < 1e-6])[k]
                tol = 1e-6 if np.min(np.abs(np.diff(want))) < 1e-9 else 1e-9
                for v in (got, got_b, ours_k):
                    assert abs(v - ref) <= tol * max(1.0, abs(ref)), (c, k, v, ref)
            else:
                assert math.isnan(got) and math.isnan(got_b) and math.isnan(ours_k), (c, k)


def test_near_miss_names_the_condition(tmp_path, capsys):
    """mid35 with axes 4 and 5 0.01 m apart: one message naming every condition, the
    axes 3–5 one with its closest approach; `kingen ik` exits with status 3."""
    text = (ROOT / "models" / "mid35.yaml").read_text().replace(
        "- {theta: q4, d: 0,    a: 0,", "- {theta: q4, d: 0,    a: 0.01,")
    with pytest.raises(kingen.IKError) as err:
        kingen.kinematics.ikine.derive(kingen.load_text(text, "m.yaml"))
    forward, backward = err.value.message.split("; nor read from the tool back: ")
    assert forward.endswith("; axes 3, 4, 5 do not meet in one point: closest approach 0.01 m "
                            "between 4 and 5"), forward
    assert backward.endswith("; axes 2, 3, 4 do not meet in one point: closest approach "
                             "0.6 m between 2 and 3"), backward
    model = tmp_path / "mid_miss.yaml"
    model.write_text(text)
    assert main(["ik", str(model)]) == 3
    assert "axes 3, 4, 5 do not meet in one point" in capsys.readouterr().err


def test_batch_c():
    """`--batch`: the ikine kernel calls the same root finder (included in the batch file):
    its rows equal the scalar C's (angles modulo 2π), each valid row reproduces its target."""
    robot = robot_of("mid35")
    files = kingen.generate(robot, ["c"], batch=True)
    report = check_batch(robot, files, kingen.closed_form(robot), count=100)
    assert report.ok, report.table()
    assert any(r.function.startswith("ikine") for r in report.rows)
