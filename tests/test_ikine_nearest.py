"""`<name>_ikine_nearest(T, q_prev, q)` for every closed-form model, in C double, C float,
Python and numpy: the solution equals the brute-force nearest among `ikine`'s rows
(computed here by enumerating 2π shifts), reproduces its target, recovers q from a noisy
and 2π-shifted q_prev, follows Cartesian lines and circles without jumps (where
`ikine_config` jumps from π to −π), and fails with NaN on unreachable or invalid input."""

from __future__ import annotations

import math
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

import kingen
from kingen.codegen import emit
from kingen.kinematics.ikine.solution import target_of, task
from kingen.model import sampling
from kingen.verify import check, harness, reference

from helpers import ROOT, load_model

PI = math.pi
CLOSED = ["cobra600", "irb140", "leg", "mid35", "pitch4", "pitch4_mdh", "pitch5", "planar2r",
          "planar3r", "planar_rp", "puma560", "puma560_ets", "puma560_pedestal", "so101",
          "stanford", "ur5"]
LANGS = ["C", "C float", "Python", "numpy"]
# FK of a solution against its target; q against the expected one; singular below
TOL = {"double": {"fk": 1e-10, "q": 1e-9, "recover": 1e-6, "singular": 1e-6},
       "float": {"fk": check.FLOAT_IK_TOLERANCE, "q": 1e-4, "recover": 1e-3,
                 "singular": 1e-4}}
_built: dict[str, tuple[harness.Built, harness.Built]] = {}
_tmp = tempfile.TemporaryDirectory(prefix="kingen-nearest-")


def built(name: str) -> tuple[harness.Built, harness.Built]:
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


def real(lang: str) -> str:
    return "float" if lang == "C float" else "double"


def nearest(name: str, lang: str, X: np.ndarray, P: np.ndarray) -> np.ndarray:
    """ikine_nearest of every target row of X from the q_prev rows of P: (M, N); the C's
    status must be 0 exactly for the rows it fills."""
    b, bf = built(name)
    n = b.robot.n
    if lang.startswith("C"):
        (q,), status = harness.call(bf if lang == "C float" else b, "ikine_nearest", [X, P],
                                    [(n,)])
        assert np.array_equal(status != 0, np.isnan(q).any(axis=1)), "status vs NaN"
        assert np.all(np.isnan(q).any(axis=1) == np.isnan(q).all(axis=1)), "partial NaN"
        return q
    if lang == "Python":
        return np.array([b.py.ikine_nearest(list(x), list(p)) for x, p in zip(X, P, strict=True)],
                        dtype=float)
    return b.py.ikine_nearest_batch(X, P)


def all_rows(name: str, lang: str, X: np.ndarray) -> np.ndarray:
    """ikine (all rows) of the same language: (M, NSOL, N)."""
    b, bf = built(name)
    sol = b.solution
    if lang.startswith("C"):
        return harness.call(bf if lang == "C float" else b, "ikine", [X],
                            [(sol.nsol, b.robot.n)])[0][0]
    if lang == "Python":
        return np.array([b.py.ikine(list(x)) for x in X], dtype=float)
    return b.py.ikine_batch(X)


def limits(robot, precision: str) -> np.ndarray:
    """(N, 2) joint limits, ±inf where unlimited, rounded as the code of `precision`
    spells them."""
    lim = np.array([(-np.inf, np.inf) if v is None else v for v in robot.limits()], float)
    return lim.astype(np.float32).astype(float) if precision == "float" else lim


def brute_force(robot, rows: np.ndarray, P: np.ndarray, lim: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each sample: every valid row of `rows` (M, K, N) with each revolute joint moved
    by 2πk, |k| ≤ 6, enumerated; candidates outside `lim` dropped; per row the nearest P
    in the sum of squares. Returns the best candidate (M, N; NaN if none), the distance of
    every row (M, K; inf if none) and the candidates (M, K, N)."""
    M, K, N = rows.shape
    rev = np.array([c == "R" for c in robot.structure])
    cand = np.full(rows.shape, np.nan)
    for j in range(N):
        shifts = np.arange(-6, 7) * 2 * PI if rev[j] else np.zeros(1)
        v = rows[:, :, j, None] + shifts  # (M, K, S)
        inside = (v >= lim[j, 0]) & (v <= lim[j, 1])
        dist = np.where(inside & ~np.isnan(v), np.abs(v - P[:, None, j, None]), np.inf)
        k = np.argmin(dist, axis=2)
        pick = np.take_along_axis(v, k[..., None], axis=2)[..., 0]
        cand[:, :, j] = np.where(np.isfinite(np.min(dist, axis=2)), pick, np.nan)
    d = np.where(np.isnan(cand).any(axis=2), np.inf, ((cand - P[:, None, :]) ** 2).sum(axis=2))
    best = np.full((M, N), np.nan)
    has = np.isfinite(d).any(axis=1)
    best[has] = cand[has, np.argmin(d[has], axis=1)]
    return best, d, cand


def sigma_min(robot, sol, q: np.ndarray) -> float:
    """Smallest singular value of the central-difference Jacobian of the task (the part
    of the pose the IK solves) of the reference FK."""
    h = 1e-6
    step = h * np.eye(robot.n)
    T = reference.fkine(robot, np.vstack([q + step, q - step]))
    J = ((task(sol, T[:robot.n]) - task(sol, T[robot.n:])) / (2 * h)).T
    return float(np.linalg.svd(J, compute_uv=False)[-1])


def targets(sol, poses: np.ndarray) -> np.ndarray:
    return np.array([target_of(sol, T) for T in poses])


def shifted_prev(robot, Q: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """q_prev: q plus noise of 1e-5, and on half of the revolute joints 2π·k added where q
    + 2πk stays within the limits (k = ±1; unlimited joints ±1 or ±2)."""
    P = Q + rng.uniform(-1e-5, 1e-5, Q.shape)
    for j, (kind, lim) in enumerate(zip(robot.structure, robot.limits(), strict=True)):
        if kind == "R":
            k = rng.choice([-2, -1, 1, 2] if lim is None else [-1, 1], size=len(Q))
            v = Q[:, j] + 2 * PI * k
            use = rng.random(len(Q)) < 0.5
            if lim is not None:
                use &= (v >= lim[0]) & (v <= lim[1])
            P[use, j] += 2 * PI * k[use]
    return P


def expected(robot, Q: np.ndarray, P: np.ndarray, lim: np.ndarray, margin: float
             ) -> np.ndarray:
    """q moved by 2πk per revolute joint to the value nearest q_prev; NaN rows where that
    is not inside the limits by `margin` (a solution on a limit may be computed just
    outside it)."""
    rev = np.array([c == "R" for c in robot.structure])
    E = Q.copy()
    E[:, rev] += 2 * PI * np.round((P[:, rev] - Q[:, rev]) / (2 * PI))
    inside = ((E >= lim[:, 0] + margin) & (E <= lim[:, 1] - margin)).all(axis=1)
    E[~inside] = np.nan
    return E


def regular_q(robot, sol) -> np.ndarray:
    """The middle of the limits, revolute joints moved off it by 0.3 to 0.7 rad (the
    middle is often singular: a stretched elbow, q5 = 0), checked to be regular."""
    q = np.array(robot.joint_limits()).mean(axis=1)
    offsets = np.array([0.3, 0.5, -0.4, 0.6, 0.5, 0.7])[:robot.n]
    q += np.where(np.array([c == "R" for c in robot.structure]), offsets, 0.0)
    assert sigma_min(robot, sol, q) > 0.02
    return q


def test_every_closed_form_model_has_ikine_nearest():
    """The committed output: a header with `_ikine(` has `_ikine_nearest(`, and CLOSED
    lists exactly those models."""
    have = []
    for header in sorted((ROOT / "generated").glob("*/*.h")):
        text = header.read_text(encoding="utf-8")
        name = header.stem
        if f"int {name}_ikine(" in text:
            have.append(name)
            assert f"int {name}_ikine_nearest(" in text, name
            assert "def ikine_nearest(" in (header.parent / f"{name}.py").read_text()
            assert "def ikine_nearest_batch(" in (header.parent / f"{name}.py").read_text()
    assert have == CLOSED


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("name", CLOSED)
def test_nearest_is_the_brute_force_nearest_and_recovers_q(name, lang):
    """300 configurations (20 % of revolute joints at 0, ±π/2, π), q_prev = q + noise
    + 2π shifts: the solution is the brute-force nearest of ikine's rows, reproduces its
    target, lies within the limits, and is q (shifted toward q_prev) away from
    singularities."""
    b, _ = built(name)
    robot, sol = b.robot, b.solution
    tol = TOL[real(lang)]
    rng = np.random.default_rng(sum(map(ord, name)))
    Q = sampling.with_degenerate(robot, 300, seed=int(rng.integers(1 << 30)))
    P = shifted_prev(robot, Q, rng)
    X = targets(sol, reference.fkine(robot, Q))
    got = nearest(name, lang, X, P)
    lim = limits(robot, real(lang))
    best, d, cand = brute_force(robot, all_rows(name, lang, X), P, lim)
    found = ~np.isnan(got).any(axis=1)
    np.testing.assert_array_equal(found, ~np.isnan(best).any(axis=1))
    assert found.mean() > 0.6
    # the brute-force nearest, or (a tie) a candidate as near: the same row up to 2π on
    # revolute joints (a joint exactly π from q_prev has two nearest representatives,
    # which float rounding may order either way: mid35's q6 = π/2 against q_prev −π/2)
    far = np.abs(got - best).max(axis=1) > tol["q"]
    rev = np.array([c == "R" for c in robot.structure])
    for m in np.nonzero(found & far)[0]:
        dg = ((got[m] - P[m]) ** 2).sum()
        assert dg <= d[m].min() + tol["q"], (m, got[m], best[m])
        gap = cand[m] - got[m]
        gap[:, rev] = (gap[:, rev] + PI) % (2 * PI) - PI
        assert np.nanmin(np.abs(gap).max(axis=1)) <= tol["q"], (m, got[m], cand[m])
    assert (found & far).sum() <= 0.02 * len(Q)
    # within the limits, and reproducing the target
    assert ((got[found] >= lim[:, 0]) & (got[found] <= lim[:, 1])).all()
    fk = task(sol, reference.fkine(robot, got[found]))
    want = task(sol, reference.fkine(robot, Q[found]))
    assert np.abs(fk - want).max() <= tol["fk"]
    # q recovered, shifted toward q_prev, unless singular
    E = expected(robot, Q, P, lim, 1e-4 if real(lang) == "float" else 1e-8)
    rec = (np.abs(got - E) <= tol["recover"]).all(axis=1)
    res = np.full(len(Q), np.inf)
    res[found] = np.abs(fk - want).max(axis=1)
    for m in np.nonzero(~np.isnan(E).any(axis=1) & ~rec)[0]:
        # singular, or q as far as its own residual allows to first order (|δq| ≤ |δx|/σ,
        # ×10): float rows of an arm whose roots come from a quartic carry 1e-6 residuals,
        # so near the wrist singularity q moves by 1e-3; another branch is O(1) away
        s = sigma_min(robot, sol, Q[m])
        assert s < tol["singular"] or np.abs(got[m] - E[m]).max() <= 10 * res[m] / s, \
            (m, Q[m], P[m], got[m], s, res[m])
    assert rec.mean() > 0.6
    # some joints followed q_prev by a turn, where the limits allow |q| > π
    turns = np.array([c == "R" and (v is None or v[1] > PI + 0.1 or v[0] < -PI - 0.1)
                      for c, v in zip(robot.structure, robot.limits(), strict=True)])
    if turns.any():
        assert (np.abs(got[rec][:, turns]) > PI + 0.01).any()


def start(robot, sol) -> tuple[np.ndarray, int, float]:
    """A start q0 for the paths: within the limits by 0.35 rad (prismatic: 20 % of the
    range), task Jacobian well conditioned (σ_min ≥ 0.05); the joint c rotated along the
    path (the first or last revolute joint whose limits let it cross π, set to π − 0.8,
    else the last revolute joint at its lower limit + 0.35) and its travel."""
    lim = np.array(robot.joint_limits(), float)
    span = lim[:, 1] - lim[:, 0]
    margin = np.where(np.array([c == "R" for c in robot.structure]), 0.35, 0.2 * span)
    rev = [j for j, c in enumerate(robot.structure) if c == "R"]

    def crosses(j: int) -> bool:
        lj = robot.limits()[j]
        return lj is None or lj[1] >= PI + 0.9

    crossing = [j for j in (rev[0], rev[-1]) if crosses(j)]
    c = crossing[0] if crossing else rev[-1]
    rng = np.random.default_rng(7)
    for _ in range(200):
        q0 = rng.uniform(lim[:, 0] + margin, lim[:, 1] - margin)
        q0[c] = PI - 0.8 if crossing else lim[c, 0] + 0.35
        if sigma_min(robot, sol, q0) >= 0.05:
            return q0, c, 1.6
    raise AssertionError("no well-conditioned start")


def path(robot, sol, q0: np.ndarray, c: int, travel: float, shape: str, steps: int = 200
         ) -> np.ndarray:
    """Poses along a Cartesian path: the arm's start pose rotated rigidly about joint c's
    axis by `travel` (FK of q0 + s·travel on joint c), translated in the world frame along
    a line (5 % of the reach along x) or a circle (radius 3 % of the reach in x-y, back to
    its start at s = 1)."""
    s = np.linspace(0.0, 1.0, steps + 1)
    Qc = np.repeat(q0[None], len(s), axis=0)
    Qc[:, c] += s * travel
    poses = reference.fkine(robot, Qc)
    dim = 2 if robot.planar else 3
    reach = max(float(np.linalg.norm(poses[0][:dim, -1])), 0.1)
    move = np.zeros((len(s), dim))
    if shape == "line":
        move[:, 0] = 0.05 * reach * s
    else:
        r = 0.03 * reach
        move[:, 0] = r * (np.cos(2 * PI * s) - 1)
        move[:, 1] = r * np.sin(2 * PI * s)
    poses[:, :dim, -1] += move
    return poses


def follow(name: str, lang: str, poses: np.ndarray, q0: np.ndarray) -> np.ndarray:
    """ikine_nearest along the poses, each step seeded with the previous solution."""
    sol = built(name)[0].solution
    X = targets(sol, poses)
    out, prev = [], q0
    for x in X:
        q = nearest(name, lang, x[None], prev[None])[0]
        assert not np.isnan(q).any(), f"step {len(out)} failed"
        out.append(q)
        prev = q
    return np.array(out)


@pytest.mark.parametrize("shape", ["line", "circle"])
@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("name", CLOSED)
def test_paths_have_no_jumps(name, lang, shape):
    """A Cartesian line and circle of 200 steps (the tool rotated 1.6 rad about a joint
    axis, crossing π where the limits allow, 8 mrad a step): every step solved, no joint
    moving more than 0.05 (rad or m) in a step, every pose reproduced, and the circle
    (back to its start translation) ending at q0 + 1.6 on the rotated joint."""
    b, _ = built(name)
    robot, sol = b.robot, b.solution
    tol = TOL[real(lang)]
    q0, c, travel = start(robot, sol)
    poses = path(robot, sol, q0, c, travel, shape)
    Q = follow(name, lang, poses, q0)
    assert np.abs(np.diff(np.vstack([q0, Q]), axis=0)).max() <= 0.05
    assert np.abs(task(sol, reference.fkine(robot, Q)) - task(sol, poses)).max() <= tol["fk"]
    if shape == "circle":
        end = q0.copy()
        end[c] += travel
        np.testing.assert_allclose(Q[-1], end, atol=tol["recover"])


def test_puma_ikine_config_jumps_where_ikine_nearest_does_not():
    """The firmware's case: along the Puma's circle q6 crosses π; ikine_config (the start's
    configuration) jumps by 2π there, ikine_nearest moves 8 mrad a step and ends at
    q6 = π + 0.8 (beyond π, within the limit of 266°)."""
    b, _ = built("puma560")
    robot, sol = b.robot, b.solution
    q0, c, travel = start(robot, sol)
    assert c == 5 and q0[5] == PI - 0.8
    poses = path(robot, sol, q0, c, travel, "circle")
    X = targets(sol, poses)
    rows = all_rows("puma560", "C", X[:1])[0]
    config = int(np.argmin(np.abs(rows - q0).max(axis=1)))
    (Qc,), status = harness.call(b, "ikine_config", [X], [(robot.n,)], extra=(config,))
    assert not status.any()
    assert np.abs(np.diff(Qc[:, 5])).max() > 2 * PI - 0.1  # from π to −π
    Q = follow("puma560", "C", poses, q0)
    assert np.abs(np.diff(Q, axis=0)).max() < 0.02
    assert abs(Q[-1, 5] - (PI + 0.8)) < 1e-9


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("name", ["puma560", "planar2r", "leg", "cobra600"])
def test_unreachable_and_invalid_input_fail_with_nan(name, lang):
    """A target 1 km away, a NaN in the target, and a NaN or Inf in q_prev: failure (C
    status nonzero) and q all NaN; a valid row beside them in one batch is still solved."""
    b, _ = built(name)
    robot, sol = b.robot, b.solution
    q = regular_q(robot, sol)
    T = reference.fkine(robot, q[None])[0]
    far = T.copy()
    far[0, -1] = 1e3
    bad = T.copy()
    bad[0, -1] = math.nan
    X = targets(sol, np.array([far, bad, T, T, T]))
    P = np.array([q, q, [math.nan] * robot.n, [math.inf] + [0.0] * (robot.n - 1), q])
    got = nearest(name, lang, X, P)
    assert np.isnan(got[:4]).all()
    assert np.abs(got[4] - q).max() < 1e-6  # the arm's own q, q_prev = q


@pytest.mark.parametrize("lang", LANGS)
@pytest.mark.parametrize("name, joint, value", [("stanford", 2, 0.2), ("planar_rp", 1, 0.05)])
def test_solutions_outside_the_limits_are_not_returned(name, lang, joint, value):
    """A prismatic joint below its lower limit: ikine solves the target, ikine_nearest
    has no solution within the limits and fails."""
    b, _ = built(name)
    robot, sol = b.robot, b.solution
    q = regular_q(robot, sol)
    q[joint] = value
    X = targets(sol, reference.fkine(robot, q[None]))
    rows = all_rows(name, lang, X)[0]
    assert (~np.isnan(rows).any(axis=1)).any()
    assert np.isnan(nearest(name, lang, X, q[None])).all()


def test_revolute_limit_unwrapping_on_the_puma():
    """Puma q2 is limited to [−45°, 225°] and q6 to ±266°: ikine returns q2 = 200° as
    −160° and q6 = 250° as −110° (within_limits rejects that row); ikine_nearest from
    q_prev = q gives q itself."""
    b, _ = built("puma560")
    robot, sol = b.robot, b.solution
    deg = PI / 180
    q = np.array([10, 200, -60, 20, 30, 250]) * deg
    X = targets(sol, reference.fkine(robot, q[None]))
    for lang in LANGS:
        rows = all_rows("puma560", lang, X)[0]
        wrapped = q.copy()
        wrapped[[1, 5]] -= 2 * PI
        assert np.nanmin(np.abs(rows - wrapped).max(axis=1)) < TOL[real(lang)]["recover"]
        got = nearest("puma560", lang, X, q[None])[0]
        np.testing.assert_allclose(got, q, atol=TOL[real(lang)]["recover"])


def test_python_checks_the_length_of_q_prev():
    b, _ = built("planar2r")
    with pytest.raises(ValueError, match="q_prev"):
        b.py.ikine_nearest([0.6, 0.7], [0.0, 0.0, 0.0])


def test_batch_takes_one_q_prev_for_every_target():
    b, _ = built("planar2r")
    robot, sol = b.robot, b.solution
    Q = np.array([[0.3, 1.0], [0.4, 1.1], [0.5, 0.9]])
    X = targets(sol, reference.fkine(robot, Q))
    got = b.py.ikine_nearest_batch(X, [0.4 + 2 * PI, 1.0])
    want = Q.copy()
    want[:, 0] += 2 * PI
    np.testing.assert_allclose(got, want, atol=1e-12)


@pytest.mark.parametrize("compiler", ["g++", "clang++"])
@pytest.mark.parametrize("name", ["puma560", "stanford", "planar_rp", "leg"])
def test_compiles_as_cpp(name, compiler, tmp_path):
    """The double and float C compile warning-free as C++ (strict flags less the C-only
    ones)."""
    assert shutil.which(compiler), f"{compiler} is required"
    robot = load_model(name)
    files = kingen.generate(robot, ["c"], ["double", "float"])
    emit.write_files(files, tmp_path)
    flags = ["-x", "c++", "-std=c++11", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow",
             "-Wconversion", "-Wdouble-promotion", "-Wmissing-declarations", "-Werror"]
    for stem in (name, f"{name}_f"):
        run = subprocess.run([compiler, *flags, "-c", str(tmp_path / f"{stem}.c"), "-o",
                              str(tmp_path / f"{stem}.o")], capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
