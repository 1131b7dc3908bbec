"""The free-joint class (7-joint arms, one joint locked at the input qfree): the KUKA LBR
iiwa 14 (SRS) locked at joint 3 is a spherical-wrist 6R. `_ikine_free(T, qfree, q)` in C
double, C float, Python and numpy, judged with the numpy reference FK on 10,000 random
configurations (20 % of joints at 0, ±π/2, π) at qfree = their own value; unreachable
and invalid input gives NaN rows; `_ikine_nearest` against a dense scan of the free joint,
and along Cartesian lines and circles; the model key, the CLI option and the messages."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

import kingen
from kingen.cli import main
from kingen.codegen.lower import ikine_free as lower_free
from kingen.kinematics.ikine.free import locked_robot
from kingen.model import sampling
from kingen.verify import harness, reference
from kingen.verify import ikine as vik

from helpers import ROOT, load_model

PI = math.pi
_tmp = tempfile.TemporaryDirectory(prefix="kingen-free-")
_built: dict[str, tuple[harness.Built, harness.Built]] = {}


def built(name: str = "iiwa14") -> tuple[harness.Built, harness.Built]:
    """(double C + Python, float C) of a model."""
    if name not in _built:
        robot = load_model(name)
        sol = kingen.closed_form(robot)
        files = kingen.generate(robot, ["c", "python"], ["double", "float"])
        work = Path(_tmp.name) / name
        b = harness.build(robot, files, work, sol)
        ffi, lib = harness.compile_c(files, f"{name}_f", work / "f")
        _built[name] = (b, harness.Built(robot, ffi, lib, real="float", solution=sol))
    return _built[name]


def solve(lang: str, X: np.ndarray, QF: np.ndarray) -> np.ndarray:
    b, bf = built()
    if lang == "C":
        return vik.c_ikine_free(b, b.solution, X, QF)
    if lang == "C float":
        return vik.c_ikine_free(bf, b.solution, X, QF)
    if lang == "Python":
        return np.array([b.py.ikine_free(list(x), q) for x, q in zip(X, QF, strict=True)])
    return b.py.ikine_free_batch(X, QF)


def nearest(lang: str, X: np.ndarray, P: np.ndarray) -> np.ndarray:
    b, bf = built()
    if lang.startswith("C"):
        return vik.c_ikine_nearest(bf if lang == "C float" else b, b.solution, X, P)
    return np.array([b.py.ikine_nearest(list(x), list(p)) for x, p in zip(X, P, strict=True)])


def test_iiwa_locks_joint_3_by_default():
    """The first joint whose locking leaves a solvable 6R, in the order 3, 7, 1, …: for
    the SRS iiwa, joint 3 (joints 5–7 then form the spherical wrist)."""
    sol = kingen.solve_ik(load_model("iiwa14"))
    assert sol.free == (2,) and sol.nsol == 8
    assert sol.cls == "free joint 3 (spherical wrist)"
    # the locked chain has 6 joints and joint 3's rotation as a constant in qfree
    locked = locked_robot(load_model("iiwa14"), (2,))
    assert locked.n == 6 and "Rz(qfree)" in str(locked.chain)


@pytest.mark.parametrize("lang", ["C", "C float", "Python", "numpy"])
def test_ikine_free_on_10000_configurations(lang):
    """qfree = the configuration's own joint 3: every valid row reproduces its target (numpy
    reference FK; 1e-10, float 1e-3), holds qfree as given, q is among the rows unless the
    locked chain is singular there, and at least 85 % of samples are recovered."""
    b, _ = built()
    robot, sol = b.robot, b.solution
    count = 10_000 if lang != "Python" else 1_000
    Q = sampling.with_degenerate(robot, count, seed=41)
    X = reference.fkine(robot, Q).reshape(len(Q), -1)
    S = solve(lang, X, Q[:, 2])
    ok = ~np.isnan(S).any(axis=2)
    assert ok.sum() > 7 * len(Q)
    # the free joint is returned as given, every valid row reproduces the target
    given = Q[:, 2].astype(np.float32) if lang == "C float" else Q[:, 2]  # as passed
    np.testing.assert_array_equal(S[ok][:, 2], np.repeat(given, 8)[ok.ravel()])
    got = reference.fkine(robot, S[ok])
    want = np.repeat(reference.fkine(robot, Q), 8, axis=0)[ok.ravel()]
    tol = 1e-3 if lang == "C float" else 1e-10
    assert np.abs(got - want).max() <= tol
    d = (S - Q[:, None, :] + PI) % (2 * PI) - PI
    recovered = (np.abs(d) <= (1e-3 if lang == "C float" else 1e-6)).all(axis=2).any(axis=1)
    assert recovered.mean() > 0.85
    if lang != "C float":
        # not recovered: the locked chain (joint 3 given) is singular there, by its own
        # 6-column central-difference Jacobian of the reference FK
        miss = np.nonzero(~recovered)[0]
        singular = vik.at_singularity(robot, sol, Q[miss])
        assert singular.all(), Q[miss[~singular]][:3]


@pytest.mark.parametrize("lang", ["C", "C float", "Python", "numpy"])
def test_unreachable_and_invalid_input_give_nan_rows(lang):
    """Targets 1 km away at qfree over [-π, π], a valid target with a NaN, Inf or huge
    qfree, and a target that is not a rigid transform: every row NaN (C: return 0)."""
    b, _ = built()
    far = np.repeat(vik.far_targets(b.solution), 5, axis=0)
    qf = np.tile(np.linspace(-PI, PI, 5), 3)
    assert np.isnan(solve(lang, far, qf)).all()
    T = reference.fkine(b.robot, np.array([[0.1, 0.5, 0.3, -1.0, 0.2, 0.7, 0.1]]))
    good = T.reshape(1, -1)
    bad = good.copy()
    bad[0, 0] = 2.0  # not orthonormal
    X = np.vstack([good, good, good, bad])
    S = solve(lang, X, np.array([math.nan, math.inf, 1e6, 0.3]))
    assert np.isnan(S).all()
    assert not np.isnan(solve(lang, good, np.array([0.3]))).all()


def scan(b: harness.Built, x: np.ndarray, p: np.ndarray, half: float, step: float) -> float:
    """The least squared distance to p over the rows of ikine_free(x, qf) within the limits
    (revolute joints moved by 2πk toward p, by enumeration), qf on a grid of `step` over
    p[2] ± half: an independent scan of what ikine_nearest searches."""
    robot = b.robot
    lim = np.array(robot.joint_limits(), float)
    grid = p[2] + np.arange(-half, half + step / 2, step)
    S = vik.c_ikine_free(b, b.solution, np.repeat(x[None], len(grid), axis=0), grid)
    rows = S.reshape(-1, robot.n)
    rows = rows[~np.isnan(rows).any(axis=1)]
    # every row at once (rows, joints, shifts k = -2..2)
    shifts = rows[:, :, None] + 2 * PI * np.arange(-2, 3)[None, None, :]
    shifts[(shifts < lim[None, :, :1]) | (shifts > lim[None, :, 1:])] = np.nan
    dist = np.nanmin((shifts - p[None, :, None]) ** 2, axis=2, initial=math.inf)
    return float(np.min(dist.sum(axis=1), initial=math.inf))


@pytest.mark.parametrize("lang", ["C", "C float", "Python"])
def test_nearest_beats_a_dense_scan_of_the_free_joint(lang):
    """q_prev = q + 0.02 rad noise on 40 well-conditioned configurations: ikine_nearest
    reproduces the target, lies within the limits, and is no farther from q_prev than the
    best row of ikine_free on a 2e-4 rad grid of the free joint over q_prev[2] ± 0.1."""
    b, _ = built()
    robot = b.robot
    rng = np.random.default_rng(5)
    lim = np.array(robot.joint_limits(), float)
    Q = rng.uniform(lim[:, 0] + 0.3, lim[:, 1] - 0.3, (200, 7))
    Q = Q[~vik.at_singularity(robot, b.solution, Q, 0.05)][:40]
    P = Q + rng.uniform(-0.02, 0.02, Q.shape)
    X = reference.fkine(robot, Q).reshape(len(Q), -1)
    got = nearest(lang, X, P)
    assert not np.isnan(got).any()
    assert ((got >= lim[:, 0] - 1e-6) & (got <= lim[:, 1] + 1e-6)).all()
    tol = 1e-3 if lang == "C float" else 1e-10
    assert np.abs(reference.fkine(robot, got) - reference.fkine(robot, Q)).max() <= tol
    d_got = ((got - P) ** 2).sum(axis=1)
    for m in range(len(Q)):
        assert d_got[m] <= scan(b, X[m], P[m], 0.1, 2e-4) * (1 + 1e-6) + (
            1e-6 if lang == "C float" else 1e-12), m


def start(robot, sol) -> np.ndarray:
    """A start within the limits by 0.4 rad, the locked chain well conditioned."""
    lim = np.array(robot.joint_limits(), float)
    rng = np.random.default_rng(3)
    for _ in range(500):
        q0 = rng.uniform(lim[:, 0] + 0.4, lim[:, 1] - 0.4)
        if not vik.at_singularity(robot, sol, q0[None], 0.08)[0]:
            return q0
    raise AssertionError("no well-conditioned start")


@pytest.mark.parametrize("shape", ["line", "circle"])
@pytest.mark.parametrize("lang", ["C", "C float", "Python"])
def test_paths_have_no_jumps(lang, shape):
    """A Cartesian line (0.2 m along x) and circle (radius 0.08 m in x-y) of 200 steps at
    the start orientation: every step solved from the previous one, every pose reproduced,
    no joint moving more than 0.05 rad in a step (1 mm and 2.5 mm steps: 20–50 rad/m is
    far above this arm's joint speed per tool speed away from singularities), the circle
    back at its start pose with joint 3 within 0.05 rad of where it began."""
    b, _ = built()
    robot, sol = b.robot, b.solution
    q0 = start(robot, sol)
    s = np.linspace(0.0, 1.0, 201)
    poses = np.repeat(reference.fkine(robot, q0[None]), len(s), axis=0)
    if shape == "line":
        poses[:, 0, 3] += 0.2 * s
    else:
        poses[:, 0, 3] += 0.08 * (np.cos(2 * PI * s) - 1)
        poses[:, 1, 3] += 0.08 * np.sin(2 * PI * s)
    out, prev = [], q0
    for T in poses:
        q = nearest(lang, T.reshape(1, -1), prev[None])[0]
        assert not np.isnan(q).any(), f"step {len(out)} failed"
        out.append(q)
        prev = q
    Q = np.array(out)
    tol = 1e-3 if lang == "C float" else 1e-10
    assert np.abs(reference.fkine(robot, Q) - poses).max() <= tol
    assert np.abs(np.diff(np.vstack([q0, Q]), axis=0)).max() <= 0.05
    if shape == "circle":
        assert abs(Q[-1, 2] - q0[2]) <= 0.05


def test_nearest_bounded_work_and_invalid_q_prev():
    """ikine_nearest's documented bound on ikine_free calls, and NaN (status 1) for a
    NaN q_prev or an unreachable target."""
    b, _ = built()
    assert lower_free.max_calls() == 29
    assert b.py.MAX_FREE_CALLS == 29
    header = (Path(_tmp.name) / "iiwa14").rglob("iiwa14.h")
    assert any("at most 29 calls of iiwa14_ikine_free" in h.read_text() for h in header)
    T = reference.fkine(b.robot, np.zeros((1, 7))).reshape(1, -1)
    P = np.zeros((1, 7))
    P[0, 4] = math.nan
    for lang in ("C", "Python"):
        assert np.isnan(nearest(lang, T, P)).all()
        assert np.isnan(nearest(lang, vik.far_targets(b.solution)[:1], np.zeros((1, 7)))).all()


def test_free_joint_option_and_model_key(capsys, tmp_path):
    """--free-joint K (1-based) and `free_joint: K` pick the locked joint; joint 1 of the
    iiwa also leaves a spherical-wrist 6R, joint 7 one whose axes 1–3 meet (chain
    inversion), joint 4 none; the refusals of bad values are located usage errors."""
    iiwa = str(ROOT / "models" / "iiwa14.yaml")
    assert main(["ik", iiwa, "--free-joint", "1"]) == 0
    assert "free joint 1 (spherical wrist)" in capsys.readouterr().out
    assert main(["ik", iiwa, "--free-joint", "7"]) == 0
    assert "free joint 7 (spherical wrist (axes 1–3 meet, chain inverted))" in \
        capsys.readouterr().out
    # the elbow locked: the shoulder-to-wrist distance is fixed, no closed form
    assert main(["ik", iiwa, "--free-joint", "4"]) == 3
    err = capsys.readouterr().err
    assert "free joint 4" in err and "joint 4 locked (chain axes 1–6 = joints 1, 2, 3, 5, 6, " \
        "7)" in err and "iiwa14_ikine_num" in err
    assert main(["ik", iiwa, "--free-joint", "8"]) == 2
    assert "--free-joint must name a revolute joint 1 … 7" in capsys.readouterr().err
    assert main(["ik", str(ROOT / "models" / "puma560.yaml"), "--free-joint", "3"]) == 2
    assert "spatial 7-joint arms" in capsys.readouterr().err
    text = (ROOT / "models" / "iiwa14.yaml").read_text()
    robot = kingen.load_text(text + "free_joint: 1\n", "iiwa_free1.yaml")
    assert robot.free_joint == (0,) and kingen.kinematics.ikine.derive(robot).free == (0,)
    assert kingen.solve_ik(robot).free == (0,)
    lines = text.count("\n") + 1
    with pytest.raises(kingen.ModelError, match=rf"iiwa_bad.yaml:{lines}:.*free_joint must be"):
        kingen.load_text(text + "free_joint: 0\n", "iiwa_bad.yaml")
    puma = (ROOT / "models" / "puma560.yaml").read_text()
    with pytest.raises(kingen.ModelError, match="free_joint is for spatial 7-joint arms"):
        kingen.load_text(puma + "free_joint: 3\n", "puma_free.yaml")


def test_offset_wrist_7r_message_says_why_for_every_joint(capsys):
    """No locked joint of Baxter's arm leaves a solvable 6R (its wrist axes miss by
    0.01 m): one message naming each joint tried, exit status 3."""
    baxter = str(ROOT / "models" / "baxter_left.yaml")
    assert main(["ik", baxter]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "7-joint arm: locking any one joint leaves a 6-joint chain outside" in err
    for k in (3, 7, 1, 2, 4, 5, 6):
        assert f"joint {k} locked" in err
    assert "closest approach 0.01 m" in err and "baxter_left_ikine_num" in err


def test_panda_locks_joint_7_and_inverts_the_chain():
    """The Panda locked at joint 7 (He & Liu 2021) leaves a 6R whose axes 1–3 meet: the
    chain inversion solves it. 2,000 configurations at qfree = their own q7: every valid
    row reproduces its target (numpy reference), q is recovered unless singular."""
    robot = load_model("panda")
    sol = kingen.solve_ik(robot)
    assert sol.free == (6,) and sol.nsol == 8 and "chain inverted" in sol.cls
    files = kingen.generate(robot, ["c"])
    b = harness.build(robot, files, Path(_tmp.name) / "panda", sol)
    Q = sampling.with_degenerate(robot, 2000, seed=43)
    X = reference.fkine(robot, Q).reshape(len(Q), -1)
    S = vik.c_ikine_free(b, sol, X, Q[:, 6])
    ok = ~np.isnan(S).any(axis=2)
    assert ok.any(axis=1).mean() > 0.95
    got = reference.fkine(robot, S[ok])
    assert np.abs(got - np.repeat(reference.fkine(robot, Q), 8, axis=0)[ok.ravel()]).max() \
        <= 1e-10
    st = vik.evaluate(sol, Q, S)
    assert st.wrong == 0 and st.recovered > 0.8 * len(Q)


def test_generation_note_names_the_free_functions(capsys, tmp_path):
    assert main([str(ROOT / "models" / "iiwa14.yaml"), "--lang", "c", "--out",
                 str(tmp_path / "iiwa14")]) == 0
    notes = [ln for ln in capsys.readouterr().err.splitlines() if "note:" in ln]
    assert len(notes) == 1
    assert "free joint 3 (spherical wrist), 8 solutions for each value of joint 3" in notes[0]
    assert "iiwa14_ikine_free" in notes[0] and "iiwa14_ikine_nearest" in notes[0]
    h = (tmp_path / "iiwa14" / "iiwa14.h").read_text()
    assert "int iiwa14_ikine_free(const double T[16], double qfree, " \
        "double q[IIWA14_NSOL][IIWA14_DOF]);" in h
    assert "int iiwa14_ikine(" not in h
