"""Closed-form IK by chain inversion ("wrist first" 6R arms): axes 1–3 meeting in a point, or
axes 3, 4, 5 parallel with axes 1 and 2 meeting. The arms are written backwards by hand
here (each link's inverse, Rx(−α) Tx(−a) Tz(−d) Rz(−θ), in reverse order), independently of
kingen's inversion; their FK is checked against the inverse of the forward arm's, their IK
against the roboticstoolbox oracle's Puma solutions, and by the random check (10,000
configurations, 20 % of joints at 0, ±π/2, π) in C double, C float and Python;
unreachable targets give NaN; the generated C compiles warning-free."""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

import kingen
from kingen.cli import main
from kingen.codegen import emit
from kingen.kinematics.ikine.inverted import invert
from kingen.model import sampling
from kingen.verify import check, harness, ikine, reference

from helpers import DATA, ORACLE, build_closed_form, dh

PI = math.pi
STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion",
          "-Wdouble-promotion", "-Wstrict-prototypes", "-Wmissing-prototypes", "-Werror"]

# the Puma 560 on its pedestal (the oracle's DH table) written from the tool back: joint k
# here is the Puma's joint 7 − k, limits in that order
PUMA_BACK = """kingen: 1
name: puma_back
ets: "Rz(-q1) Rx(pi/2) Rz(-q2) Rx(-pi/2) Tz(-0.4318) Rz(-q3) Rx(pi/2) Tx(-0.0203)
      Tz(-0.15005) Rz(-q4) Tx(-0.4318) Rz(-q5) Rx(-pi/2) Tz(-0.67183) Rz(-q6)"
qlim: [[-266deg, 266deg], [-100deg, 100deg], [-110deg, 170deg], [-225deg, 45deg],
       [-45deg, 225deg], [-160deg, 160deg]]
"""
# a wrist-first arm of its own layout: modified DH, axes 1–3 meet 0.3 above the base
# frame, joints 4 and 5 parallel; offsets on q3 and q5, flips on q2 and q6, a base and a tool
WRIST_FIRST_MDH = (DATA / "wristfirst_mdh.yaml").read_text(encoding="utf-8")
# the UR5 (Universal Robots' standard DH table) written from the tool back: axes 3, 4, 5
# parallel, axes 1 and 2 meeting
UR5 = (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823)  # d1, a2, a3, d4, d5, d6
UR5_BACK = """kingen: 1
name: ur5_back
ets: "Tz(-0.0823) Rz(-q1) Rx(pi/2) Tz(-0.09465) Rz(-q2) Rx(-pi/2) Tz(-0.10915) Rz(-q3)
      Tx(0.39225) Rz(-q4) Tx(0.425) Rz(-q5) Rx(-pi/2) Tz(-0.089159) Rz(-q6)"
"""
MODELS = {"puma back": PUMA_BACK, "modified DH wrist first": WRIST_FIRST_MDH,
          "ur5 back": UR5_BACK}
WRIST = "spherical wrist (axes 1–3 meet, chain inverted)"
PARALLEL = "three parallel axes (axes 3–5 parallel, axes 1 and 2 meet, chain inverted)"
CLASSES = {"puma back": WRIST, "modified DH wrist first": WRIST, "ur5 back": PARALLEL}

_tmp = tempfile.TemporaryDirectory(prefix="kingen-inv-")
_built: dict[str, harness.Built] = {}


def robot_of(key: str) -> kingen.Robot:
    return kingen.load_text(MODELS[key], "model.yaml")


def built(key: str) -> harness.Built:
    if key not in _built:
        robot = robot_of(key)
        _built[key] = build_closed_form(robot, Path(_tmp.name) / str(len(_built)))
    return _built[key]


def forward(links, q) -> np.ndarray:
    T = np.eye(4)
    for th, (d, a, al) in zip(q, links, strict=True):
        T = T @ dh(th, d, a, al)
    return T


PUMA_LINKS = [(0.67183, 0, PI / 2), (0, 0.4318, 0), (0.15005, 0.0203, -PI / 2),
              (0.4318, 0, PI / 2), (0, 0, -PI / 2), (0, 0, 0)]
UR5_LINKS = [(UR5[0], 0, PI / 2), (0, UR5[1], 0), (0, UR5[2], 0), (UR5[3], 0, PI / 2),
             (UR5[4], 0, -PI / 2), (UR5[5], 0, 0)]


def wrapped(d):
    return (np.asarray(d) + PI) % (2 * PI) - PI


@pytest.mark.parametrize("key", list(MODELS))
def test_recognised_from_the_geometry(key):
    sol = kingen.solve_ik(robot_of(key))
    assert (sol.cls, sol.nsol, sol.target) == (CLASSES[key], 8, "T16")
    want = (["tool shoulder", "elbow", "base wrist"] if CLASSES[key] == WRIST
            else ["tool shoulder", "base wrist", "elbow"])
    assert sol.branches == want
    assert sorted(s.joint for s in sol.steps if s.joint is not None) == list(range(6))


@pytest.mark.parametrize("key, links", [("puma back", PUMA_LINKS), ("ur5 back", UR5_LINKS)])
def test_backward_models_are_the_inverse_arms(key, links):
    """The hand-written backward arm: T_back(q) = T(reversed q)⁻¹ (DH written here)."""
    robot = robot_of(key)
    Q = sampling.with_degenerate(robot, 200, 3)
    got = reference.fkine(robot, Q)
    want = np.array([np.linalg.inv(forward(links, q[::-1])) for q in Q])
    assert np.abs(got - want).max() < 1e-12


def test_invert_gives_the_inverse_pose():
    """`invert`: FK of the inverted arm at reversed q is the inverse pose, limits reversed."""
    robot = robot_of("modified DH wrist first")
    inv = invert(robot)
    Q = sampling.with_degenerate(robot, 200, 4)
    got = reference.fkine(inv, Q[:, ::-1])
    assert np.abs(got - np.linalg.inv(reference.fkine(robot, Q))).max() < 1e-12
    assert inv.limits() == robot.limits()[::-1]
    assert invert(inv).limits() == robot.limits()


def test_oracle_puma_solutions_backwards():
    """The 54 oracle poses of the Puma (roboticstoolbox-python's ikine_a, 8 configurations
    each): the backward Puma at T⁻¹ gives the same 8 solutions, joints reversed."""
    data = json.loads((ORACLE / "Puma560.json").read_text())
    b = built("puma back")
    poses = data["ikine_a"]["poses"]
    X = np.array([np.linalg.inv(np.array(item["T"])).reshape(-1) for item in poses])
    S = ikine.c_ikine(b, b.solution, X)[:, :, ::-1]  # in the Puma's joint order
    compared = singular = 0
    for item, rows in zip(poses, S, strict=True):
        assert not np.isnan(rows).any()
        for want in map(np.array, item["sols"].values()):
            d = np.abs(wrapped(rows - want))
            if abs(math.sin(want[4])) < 1e-6:  # wrist singular: only q4 + q6 is defined
                singular += 1
                sums = np.abs(wrapped(rows[:, 3] + rows[:, 5] - want[3] - want[5]))
                assert np.min(np.maximum(d[:, [0, 1, 2, 4]].max(axis=1), sums)) < 1e-7
            else:
                assert d.max(axis=1).min() < 1e-7, (item["source"], want)
            compared += 1
    assert compared == 54 * 8 and singular < compared // 4


@pytest.mark.parametrize("key", list(MODELS))
def test_random_check_every_language(key):
    """11,000 configurations (10,000 with 20 % of joints at 0, ±π/2, π, and 1,000
    uniform): every valid row reproduces its target to 1e-10 through the numpy reference,
    q recovered unless singular, in C (ikine, ikine_config), Python and numpy; and
    ikine_nearest in C, Python and numpy."""
    b = built(key)
    Q = sampling.uniform(b.robot, 1000, 1)
    rows = ikine.check_rows(b, Q)
    assert len(rows) == 14 and all(r.samples == 11000 for r in rows)
    bad = [r for r in rows if not r.ok]
    assert not bad, "\n".join(map(str, bad))
    solved = [r for r in rows if r.function == "ikine" and r.language == "C"][0]
    assert solved.max_error <= 1e-10 and "recovered" in solved.note


@pytest.mark.parametrize("key", list(MODELS))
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


@pytest.mark.parametrize("key", ["puma back", "ur5 back"])
def test_float_code(key):
    robot = robot_of(key)
    files = kingen.generate(robot, ["c"], reals=["float"])
    report = check.check_float(robot, files, kingen.closed_form(robot))
    assert report.ok, report.table()
    assert any(r.function == "ikine residual" for r in report.rows)


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("key", list(MODELS))
def test_strict_compile(key, compiler, tmp_path):
    assert shutil.which(compiler), f"{compiler} is required (.ci/run installs it)"
    robot = robot_of(key)
    files = kingen.generate(robot, ["c"], reals=["double", "float"])
    emit.write_files(files, tmp_path)
    for stem in (robot.name, f"{robot.name}_f"):
        subprocess.run([compiler, *STRICT, "-c", str(tmp_path / f"{stem}.c"), "-o",
                        str(tmp_path / f"{stem}.o")], check=True, capture_output=True, text=True)


def test_cli_check_names_the_class(tmp_path, capsys):
    """`kingen MODEL --check` on the backward Puma: checked, written, the class noted."""
    model = tmp_path / "puma_back.yaml"
    model.write_text(PUMA_BACK)
    assert main([str(model), "--check", "--out", str(tmp_path / "out")]) == 0
    out, err = capsys.readouterr()
    assert "puma_back: ok" in out
    assert f"closed-form IK: {WRIST}, 8 solutions" in err
    assert (tmp_path / "out" / "puma_back.c").exists()


def test_neither_way_names_every_condition():
    """A Puma whose wrist axes miss by 0.0098 m (a5 = 0.0098): no class forward, and read
    backwards axes 1, 2, 3 do not meet (the shoulder: a2 = 0.4318 between axes 2 and 3, and
    axis 3 passes 0.4318 from axis 1 at q = 0) and axes 3, 4, 5 are not parallel; nor do
    axes 3, 4, 5 meet (axis 5 passes 0.4323 from axis 3) or axes 2, 3, 4 (0.4521 between 2
    and 4)."""
    text = """kingen: 1
name: puma_offset_wrist
dh:
  convention: standard
  links:
    - {d: 0, a: 0, alpha: pi/2}
    - {d: 0, a: 0.4318, alpha: 0}
    - {d: 0.15, a: 0.0203, alpha: -pi/2}
    - {d: 0.4318, a: 0, alpha: pi/2}
    - {d: 0, a: 0.0098, alpha: -pi/2}
    - {d: 0, a: 0, alpha: 0}
"""
    with pytest.raises(kingen.IKError) as err:
        kingen.kinematics.ikine.derive(kingen.load_text(text, "m.yaml"))
    msg = err.value.message
    forward, backward = msg.split("; nor read from the tool back: ")
    assert re.fullmatch(r"axes 4, 5, 6 do not meet in one point: closest approach 0.0098 m "
                        r"between [456] and 6: no spherical wrist; axes 2, 3, 4 are not "
                        r"parallel: 90° between 3 and 4; axes 3, 4, 5 do not meet in one "
                        r"point: closest approach 0.4323 m between 3 and 5", forward), forward
    assert re.fullmatch(r"axes 1, 2, 3 do not meet in one point: closest approach 0.4318 m "
                        r"between [12] and 3: no spherical wrist at the base; axes 3, 4, 5 "
                        r"are not parallel: 90° between (3 and 4|4 and 5); axes 2, 3, 4 do "
                        r"not meet in one point: closest approach 0.4521 m between 2 and 4",
                        backward), backward


def test_inverted_parallel_axes_condition_in_the_arms_numbering():
    """The backward UR5 with axes 1 and 2 apart by 0.03 m: the inverted UR condition is
    named for axes 3, 4, 5 and 1, 2 (not the inverted chain's 2, 3, 4 and 5, 6)."""
    text = UR5_BACK.replace("Rz(-q1) Rx(pi/2)", "Rz(-q1) Tx(0.03) Rx(pi/2)")
    with pytest.raises(kingen.IKError, match=r"nor read from the tool back: axes 1, 2, 3 do "
                       r"not meet in one point: .*; axes 3, 4, 5 are parallel but axes 1 and "
                       r"2 do not meet: closest approach 0.03 m"):
        kingen.kinematics.ikine.derive(kingen.load_text(text, "m.yaml"))
