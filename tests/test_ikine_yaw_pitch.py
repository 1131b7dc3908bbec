"""Yaw-pitch closed-form IK (issue 11, item 3): 4R arms with a yaw axis and three parallel
pitch axes, and 5R arms adding a wrist roll, recognised from the geometry (pitch4 in
standard DH, the same class in modified DH with base, tool, offsets and flips, pitch5 as
an ETS, and the SO-101 from its URDF), checked on the task they solve, with the emitted
`ikine_residual` against an angle computed here from the numpy reference FK."""

from __future__ import annotations

import importlib.metadata
import math
import re
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import kingen
import kingen.cli
from kingen.kinematics.ikine import IKError, derive
from kingen.kinematics.ikine.solution import task
from kingen.model import sampling
from kingen.verify import harness, ikine, reference
from kingen.verify import urdf as vurdf

from helpers import ROOT, float_report

SO101_URDF = ROOT / "models" / "so101.urdf"
PIN_SO101 = Path(str(importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/so_arm_description/urdf/so101.urdf")))
_tmp = tempfile.TemporaryDirectory(prefix="kingen-yawpitch-")
CLASS4, CLASS5 = "yaw + parallel pitch", "yaw + parallel pitch + roll"


def so101() -> kingen.Robot:
    """The SO-101 from its URDF, whose angles are written 1.5708 and 3.14159: read as
    π/2 and π by their written digits, as by default (axis 5 is 3.7e-6 rad off square as
    written)."""
    return kingen.load(SO101_URDF, tip="gripper_frame_link")


def robot_of(key: str) -> kingen.Robot:
    if key == "so101":
        return so101()
    return kingen.load(ROOT / "models" / f"{key.removesuffix('_yaml')}.yaml")


KEYS = ["pitch4", "pitch4_mdh", "pitch5", "so101"]
_built: dict[str, harness.Built] = {}


def built(key: str) -> harness.Built:
    if key not in _built:
        robot = robot_of(key)
        _built[key] = harness.build(robot, kingen.generate(robot, ["c", "python"]),
                                    Path(_tmp.name) / key, kingen.closed_form(robot))
    return _built[key]


@pytest.mark.parametrize("key, cls", [("pitch4", CLASS4), ("pitch4_mdh", CLASS4),
                                      ("pitch5", CLASS5), ("so101", CLASS5),
                                      ("so101_yaml", CLASS5)])
def test_recognised_from_the_geometry(key, cls):
    sol = kingen.closed_form(robot_of(key))
    assert sol is not None and (sol.cls, sol.nsol, sol.branches) == (cls, 4, ["shoulder",
                                                                             "elbow"])


def test_so101_as_written_is_refused_with_the_failed_condition():
    """Literal (--no-snap), 1.5708 for π/2 tilts axis 5 by 3.7e-6 rad: not square to the
    pitch axes, so the numerical IK only."""
    with pytest.raises(IKError, match=r"axis 5 is not perpendicular .* 0\.00021\d*° off"):
        derive(kingen.load(SO101_URDF, tip="gripper_frame_link", snap=False))
    text = (ROOT / "models" / "so101.yaml").read_text()
    literal = text.replace("(pi)", "(3.14159)").replace("(-pi)", "(-3.14159)").replace(
        "(pi/2)", "(1.5708)").replace("(-pi/2)", "(-1.5708)")
    assert "pi" not in literal.split("ets: |")[1]
    with pytest.raises(IKError, match=r"axis 5 is not perpendicular"):
        derive(kingen.model.parse.load_text(literal + "snap: false\n", "so101.yaml"))
    # as written, by default: the same exact model as models/so101.yaml and the URDF
    snapped = kingen.model.parse.load_text(literal, "so101.yaml")
    assert len(snapped.snaps) == 9 and snapped.chain == so101().chain


def test_so101_yaml_and_urdf_are_one_model_and_import_round_trips(tmp_path):
    """models/so101.yaml (written by `kingen import`, angles snapped as exact) is the
    URDF's model: the same chain, and `kingen import` writes it again byte for byte."""
    yaml_model = kingen.load(ROOT / "models" / "so101.yaml")
    urdf_model = so101()
    assert yaml_model.chain == urdf_model.chain and not yaml_model.snaps
    assert len(urdf_model.snaps) == 14
    out = tmp_path / "so101.yaml"
    assert kingen.cli.main(["import", str(SO101_URDF), "--tip", "gripper_frame_link",
                            "--name", "so101", "-o", str(out)]) == 0
    assert out.read_text() == (ROOT / "models" / "so101.yaml").read_text()


def test_so101_urdf_on_the_command_line_emits_the_closed_form(tmp_path, capsys):
    """`kingen models/so101.urdf` emits the yaw-pitch closed form (so101_ikine) and its
    note states what snapping moves: the position difference against the literal URDF
    agrees with Pinocchio's FK of the URDF as written against the numpy reference of the
    snapped model (a few 1e-6 m), the orientation is ~1.6e-5 rad."""
    pin = pytest.importorskip("pinocchio")
    status = kingen.cli.main([str(SO101_URDF), "--tip", "gripper_frame_link", "--name",
                              "so101", "--lang", "c", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert status == 0, err
    assert "closed-form IK: yaw + parallel pitch + roll, 4 solutions" in err
    assert "so101_ikine(" in (tmp_path / "o" / "so101.h").read_text()
    m = re.search(r"read 14 decimal values as exact .* literal URDF: (\S+) m in position, "
                  r"(\S+) rad in orientation over 1001 configurations", err)
    assert m, err
    robot = so101()
    model = pin.buildModelFromUrdf(str(SO101_URDF))
    data = model.createData()
    tip = model.getFrameId("gripper_frame_link")
    idx = [model.joints[model.getJointId(j)].idx_q for j in robot.urdf.joints]
    Q = vurdf.samples(robot)
    P = []
    for q in Q:
        v = pin.neutral(model)
        v[idx] = q
        pin.framesForwardKinematics(model, data, v)
        P.append(data.oMf[tip].homogeneous)
    dp, dr = vurdf.pose_difference(reference.fkine(robot, Q), np.array(P))
    assert 1e-6 < dp < 1e-5 and 1e-5 < dr < 3e-5
    assert float(m.group(1)) == pytest.approx(dp, rel=0.05)
    assert float(m.group(2)) == pytest.approx(dr, rel=0.05)


def test_so101_yaml_fk_of_ik_against_the_numpy_reference():
    """The closed form of models/so101.yaml, in its generated Python (numpy batch): FK of
    every solution by the numpy reference of the (snapped, exact) model reproduces the
    task of the target to 1e-10, on 2,000 targets."""
    b = built("so101_yaml")
    Q = sampling.uniform(b.robot, 2000, 3)
    X = reference.fkine(b.robot, Q)
    S = b.py.ikine_batch(X.reshape(len(X), -1))
    rows = [(m, row) for m in range(len(Q)) for row in S[m] if not np.isnan(row).any()]
    assert len(rows) >= 2 * len(Q)
    got = reference.fkine(b.robot, np.array([r for _, r in rows]))
    want = X[[m for m, _ in rows]]
    assert np.abs(task(b.solution, got) - task(b.solution, want)).max() < 1e-10


def test_not_in_the_class_says_why():
    text = (ROOT / "models" / "pitch4.yaml").read_text().replace(
        "a: 0.16, alpha: 0", "a: 0.16, alpha: 0.3")
    with pytest.raises(IKError, match="axes 2, 3, 4 are not parallel"):
        derive(kingen.model.parse.load_text(text))


@pytest.mark.parametrize("key", KEYS)
def test_random_check_every_language(key):
    """10,000 configurations with 20 % of joints at 0, ±π/2, π plus 1,000 uniform ones:
    every valid row reproduces the task (position, orientation up to the yaw) to 1e-10,
    q recovered unless singular, in C ikine / ikine_config, Python, numpy, and
    ikine_nearest."""
    b = built(key)
    Q = sampling.uniform(b.robot, 1000, 1)
    rows = ikine.check_rows(b, Q)
    assert len(rows) == 14 and all(r.samples == 11000 for r in rows)
    bad = [r for r in rows if not r.ok]
    assert not bad, "\n".join(map(str, bad))


@pytest.mark.parametrize("key", ["pitch4_mdh", "so101"])
def test_float_code(key):
    robot = robot_of(key)
    files = kingen.generate(robot, ["c"], reals=["float"])
    report = float_report(robot, files)  # pitch4_mdh's is test_float's
    assert report.ok, report.table()


@pytest.mark.parametrize("key", KEYS)
def test_unreachable_targets_are_nan(key):
    b = built(key)
    n = b.robot.n
    T = reference.fkine(b.robot, [[0.3, 0.5, -0.7, 0.4, 0.2][:n]])[0]
    far = T.copy()
    far[:3, 3] = (3.0, 0.5, 0.2)  # beyond the reach
    x = far.reshape(1, -1)
    for S in (ikine.c_ikine(b, b.solution, x)[0], ikine.c_ikine_config(b, b.solution, x)[0],
              np.array(b.py.ikine(list(x[0])), dtype=float), b.py.ikine_batch(x)[0]):
        assert S.shape == (4, n) and np.isnan(S).all()


def rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """The angle of Raᵀ Rb (batched) from the chordal distance: ‖Rb − Ra‖_F = 2√2 sin(θ/2)."""
    d = np.linalg.norm(Rb - Ra, axis=(-2, -1))
    return 2 * np.arcsin(np.minimum(1.0, d / math.sqrt(8)))


def perturbed(robot, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Targets fkine(q) with the orientation turned by a random rotation (up to 1 rad)
    about a random axis: the task is usually still reachable, T is not."""
    rng = np.random.default_rng(seed)
    Q = sampling.uniform(robot, count, seed)
    T = reference.fkine(robot, Q)
    for m in range(count):
        k = rng.normal(size=3)
        k /= np.linalg.norm(k)
        a = rng.uniform(0, 1.0)
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        T[m, :3, :3] = T[m, :3, :3] @ (np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * K @ K)
    return Q, T


@pytest.mark.parametrize("key", KEYS)
def test_residual_against_an_independent_angle(key):
    """ikine_residual(T, q) (C, Python, numpy) equals the rotation angle between the
    reference fkine(q) and T (computed here from the half-angle formulas), on perturbed
    targets: the solved rows still reproduce the task exactly, and the residual says
    how far T is; on FK targets it is 0 on the configuration of the target."""
    b = built(key)
    robot, sol = b.robot, b.solution
    Q, T = perturbed(robot, 300, 5)
    X = T.reshape(len(T), -1)
    S = ikine.c_ikine(b, sol, X)
    rows, targets = [], []
    for m in range(len(T)):
        for row in S[m][~np.isnan(S[m]).any(axis=1)]:
            rows.append(row)
            targets.append(X[m])
    rows, targets = np.array(rows), np.array(targets)
    assert len(rows) > 300
    got = reference.fkine(robot, rows)
    want = task(sol, targets.reshape(-1, 4, 4))
    assert np.abs(task(sol, got) - want).max() < 1e-10  # the task (not T) is solved exactly
    angle = rotation_angle(got[:, :3, :3], targets.reshape(-1, 4, 4)[:, :3, :3])
    assert angle.max() > 0.3  # T itself is missed: the residual has something to say
    _, c = harness.call(b, "ikine_residual", [targets, rows], [])
    py = np.array([b.py.ikine_residual(list(t), list(q)) for t, q in zip(targets, rows,
                                                                         strict=True)])
    nb = b.py.ikine_residual_batch(targets, rows)
    for r in (c, py, nb):
        np.testing.assert_allclose(r, angle, atol=1e-9)
    # on FK targets: 0 where the row is the target's configuration
    X0 = reference.fkine(robot, Q).reshape(len(Q), -1)
    _, zero = harness.call(b, "ikine_residual", [X0, Q], [])
    assert np.abs(zero).max() < 1e-7
    bad = Q.copy()
    bad[0, 1] = np.nan
    assert math.isnan(b.py.ikine_residual(list(X0[0]), list(bad[0])))


def test_so101_fk_of_ik_against_pinocchio():
    """Targets from Pinocchio's FK of the SO-101 URDF (as written: 1.5708, 3.14159);
    kingen's IK of the snapped model, FK of every solution by Pinocchio: the difference is
    the snapping alone, at most the sum of the angles snapped (14 of them, 2.9e-5 rad) in
    the task's direction components, and that times the reach (< 1 m) in position."""
    pin = pytest.importorskip("pinocchio")
    b = built("so101")
    robot = b.robot
    model = pin.buildModelFromUrdf(str(PIN_SO101))
    data = model.createData()
    tip = model.getFrameId("gripper_frame_link")
    base = model.getFrameId("base_link") if model.existFrame("base_link") else None
    idx = [model.joints[model.getJointId(j)].idx_q for j in robot.urdf.joints]

    def pin_fk(q):
        v = pin.neutral(model)
        v[idx] = q
        pin.framesForwardKinematics(model, data, v)
        M = data.oMf[tip] if base is None else data.oMf[base].inverse() * data.oMf[tip]
        return M.homogeneous

    Q = sampling.uniform(robot, 200, 9)
    X = np.array([pin_fk(q).reshape(-1) for q in Q])
    S = ikine.c_ikine(b, b.solution, X)
    worst, count = 0.0, 0
    for m in range(len(Q)):
        valid = S[m][~np.isnan(S[m]).any(axis=1)]
        assert len(valid)
        for row in valid:
            got = pin_fk(row)
            T = X[m].reshape(4, 4)
            worst = max(worst, float(np.abs(got[:3, 3] - T[:3, 3]).max()),
                        float(np.abs(task(b.solution, got[None]) - task(b.solution, T[None]))
                              .max()))
            count += 1
    snapped = sum(abs(float(sp.sympify(s.literal)) - float(sp.sympify(s.exact)))
                  for s in robot.snaps)
    assert len(robot.snaps) == 14 and snapped < 3e-5
    print(f"\nSO-101 FK(IK) by Pinocchio: {count} solutions, worst {worst:.2e} "
          f"(bound {snapped:.2e})")
    assert count >= 400 and worst < snapped


@pytest.mark.parametrize("key", ["pitch5", "so101"])
def test_strict_compile(key, tmp_path):
    """The generated C (double and float) compiles warning-free under gcc (and clang)."""
    robot = robot_of(key)
    files = kingen.generate(robot, ["c"], reals=["double", "float"])
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion",
             "-Wdouble-promotion", "-Wstrict-prototypes", "-Wmissing-prototypes", "-Werror"]
    compilers = ["gcc"] + (["clang"] if subprocess.run(["which", "clang"],
                                                       capture_output=True).returncode == 0
                           else [])
    sources = sorted(p.name for p in tmp_path.glob("*.c"))
    assert len(sources) == 2  # double and float
    for cc in compilers:  # both sources in one invocation, each its own translation unit
        run = subprocess.run([cc, *flags, "-c", *sources], cwd=tmp_path,
                             capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
    assert any("ikine_residual" in t for t in files.values())
