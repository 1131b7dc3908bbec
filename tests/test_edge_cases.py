"""Numeric edge cases of the generated functions (issue 14, item 6), in C double, C float
(`--real float`) and Python (scalar and numpy batch): NaN or Inf in q gives NaN outputs
(and an error status where there is one), out-of-range numerical IK options are refused,
and every IK function applies the one target test of `<name>_target_valid`.

The code is rendered from the templates now (not the committed generated/), so a test
fails as soon as a template loses a guard.
"""

from __future__ import annotations

import functools
import math
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest

import kingen
from kingen.codegen.lower.ikine_num import (
    CONVERGED,
    INVALID_INPUT,
    TOL_RANGE,
    WEIGHT_MIN,
)
from kingen.verify import harness, ikine_num, reference

from helpers import ROOT

MODELS = ["puma560", "planar2r", "stanford"]  # spatial 6R, planar 2R, prismatic (RRPRRR)
REALS = ["double", "float"]
BAD = [math.nan, math.inf, -math.inf]
# the void functions of q and their outputs' element counts, per model
VOID = ("fkine", "jacob0", "jacobe", "fkine_jacob0")
FLT_MAX = float(np.finfo(np.float32).max)


@functools.cache
def built(name: str, real: str) -> harness.Built:
    """The model's C in `real` and (double) its Python, rendered from the templates."""
    robot = kingen.load(ROOT / "models" / f"{name}.yaml")
    work = Path(tempfile.mkdtemp(prefix=f"kingen-edge-{name}-{real}-"))
    if real == "double":
        return harness.build(robot, kingen.generate(robot, ["c", "python"]), work)
    files = kingen.generate(robot, ["c"], reals=["float"])
    ffi, lib = harness.compile_c(files, f"{name}_f", work)
    return harness.Built(robot, ffi=ffi, lib=lib, real="float")


def out_shapes(robot, fname: str) -> list[tuple[int, ...]]:
    rows = 3 if robot.planar else 6
    pose, jac = robot.pose_shape, (rows, robot.n)
    return {"fkine": [pose], "jacob0": [jac], "jacobe": [jac], "fkine_jacob0": [pose, jac]}[
        fname]


def good_configuration(robot) -> np.ndarray:
    """A configuration within the joint limits, away from singularities."""
    lim = np.array(robot.joint_limits(), dtype=float)
    return lim[:, 0] + 0.37 * (lim[:, 1] - lim[:, 0])


def bad_configurations(robot) -> np.ndarray:
    """A valid configuration with one joint NaN, +Inf or -Inf, every joint in turn."""
    rows = []
    for j in range(robot.n):
        for v in BAD:
            q = good_configuration(robot)
            q[j] = v
            rows.append(q)
    return np.array(rows)


def reachable_target(robot) -> np.ndarray:
    return reference.fkine(robot, good_configuration(robot)[None])[0]


def unreachable_target(robot) -> np.ndarray:
    T = reachable_target(robot).copy()
    T[0, -1] += 100.0  # 100 m (or model units) away: beyond every model's reach
    return T


# ----------------------------------------------------------------------------- NaN in q


@pytest.mark.parametrize("real", REALS)
@pytest.mark.parametrize("name", MODELS)
def test_void_functions_write_nan_everywhere_for_a_nonfinite_joint(name, real):
    """fkine, jacob0, jacobe, fkine_jacob0 in C: any joint NaN or +-Inf -> every output
    element NaN (the Puma's jacob0 does not depend on q6 and used to return a finite
    matrix); finite q -> finite outputs (the guard does not fire on valid input)."""
    b = built(name, real)
    Q = bad_configurations(b.robot)
    for fname in VOID:
        shapes = out_shapes(b.robot, fname)
        outs, _ = harness.call(b, fname, [Q], shapes)
        for out in outs:
            assert np.isnan(out).all(), (fname, np.argwhere(~np.isnan(out))[:3])
        good, _ = harness.call(b, fname, [good_configuration(b.robot)[None]], shapes)
        assert all(np.isfinite(out).all() for out in good), fname
    # finite joints whose sum overflows are finite joints: computed, not NaN (revolute
    # joints only: a prismatic joint of 1e308 overflows the pose itself)
    big = good_configuration(b.robot)
    rev = [j for j, c in enumerate(b.robot.structure) if c == "R"][:2]
    big[rev] = 0.9 * (FLT_MAX if real == "float" else 1.7976931348623157e308)
    for fname in ("fkine", "jacob0"):
        outs, _ = harness.call(b, fname, [big[None]], out_shapes(b.robot, fname))
        assert not np.isnan(outs[0]).any(), fname


@pytest.mark.parametrize("name", MODELS)
def test_python_functions_return_nan_for_a_nonfinite_joint(name):
    """The same in Python: scalar functions return NaN lists (no ValueError from
    math.sin(inf)); _batch functions give NaN for exactly the bad rows, with no exception
    and no numpy warning."""
    b = built(name, "double")
    Q = bad_configurations(b.robot)
    good = good_configuration(b.robot)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for q in Q:
            assert np.isnan(b.py.fkine(list(q))).all()
            assert np.isnan(b.py.jacob0(list(q))).all()
            assert np.isnan(b.py.jacobe(list(q))).all()
            T, J = b.py.fkine_jacob0(list(q))
            assert np.isnan(T).all() and np.isnan(J).all()
            assert math.isnan(b.py.manipulability(list(q)))
            assert math.isnan(b.py.manipulability_trans(list(q)))
            assert not b.py.within_limits(list(q))
        mixed = np.vstack([good, Q, good])
        for fname in ("fkine", "jacob0", "jacobe"):
            out = getattr(b.py, f"{fname}_batch")(mixed)
            assert np.isfinite(out[[0, -1]]).all() and np.isnan(out[1:-1]).all(), fname
            np.testing.assert_allclose(out[0], getattr(b.py, fname)(list(good)), atol=1e-12)
        T, J = b.py.fkine_jacob0_batch(mixed)
        assert np.isfinite(T[[0, -1]]).all() and np.isnan(T[1:-1]).all()
        assert np.isfinite(J[[0, -1]]).all() and np.isnan(J[1:-1]).all()
        for fname in ("manipulability", "manipulability_trans"):
            w = getattr(b.py, f"{fname}_batch")(mixed)  # svd of a NaN matrix used to raise
            assert np.isfinite(w[[0, -1]]).all() and np.isnan(w[1:-1]).all(), fname


@pytest.mark.parametrize("real", REALS)
@pytest.mark.parametrize("name", MODELS)
def test_manipulability_is_nan_for_a_nonfinite_joint_and_zero_at_a_singularity(name, real):
    """manipulability(_trans): NaN for a NaN or Inf joint (it used to be 0.0, the value of a
    real singularity); a real singularity still gives 0 (or rounding-small)."""
    b = built(name, real)
    Q = bad_configurations(b.robot)
    for fname in ("manipulability", "manipulability_trans"):
        _, w = harness.call(b, fname, [Q], [])
        assert np.isnan(w).all(), fname
    # real singularities: the wrist at q5 = 0 (Puma, Stanford); the 2R arm stretched out
    # (q2 = 0), where only the translational rows lose rank
    q = np.zeros((1, b.robot.n))
    q[0, 0 if name == "planar2r" else 1] = 0.7
    fname = "manipulability_trans" if name == "planar2r" else "manipulability"
    _, w = harness.call(b, fname, [q], [])
    assert w[0] == pytest.approx(0.0, abs=1e-6 if real == "float" else 1e-12)
    _, w = harness.call(b, fname, [q + 0.3], [])
    assert w[0] > 1e-3  # and away from it, a clearly positive value
    if b.py is not None:
        assert getattr(b.py, fname)(list(q[0])) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("real", REALS)
@pytest.mark.parametrize("name", MODELS)
def test_ikine_num_nonfinite_q0_is_invalid(name, real):
    """A NaN or Inf in q0: KG_IK_INVALID_INPUT, q and the residual NaN, no iteration;
    within_limits of such a q is 0."""
    b = built(name, real)
    _, inside = harness.call(b, "within_limits", [bad_configurations(b.robot)], [])
    assert not inside.any()
    assert harness.call(b, "within_limits", [good_configuration(b.robot)[None]], [])[1][0] == 1
    solve = ikine_num.c_solver(b)
    T = reachable_target(b.robot)
    for q0 in bad_configurations(b.robot):
        s, q, r, its, _ = solve(T, q0)
        assert s == INVALID_INPUT and np.isnan(q).all() and math.isnan(r) and its == 0
        if b.py is not None:
            s, q, r, its = b.py.ikine_num(T.tolist(), list(q0))
            assert s == INVALID_INPUT and np.isnan(q).all() and math.isnan(r) and its == 0


# ----------------------------------------------------------------------------- options


def _statuses(b, T, **opts) -> list[int]:
    """The status of ikine_num for T with `opts`: C, and for double also scalar Python and
    numpy batch."""
    out = [ikine_num.c_solver(b, **opts)(T, None)[0]]
    if b.py is not None:
        out.append(b.py.ikine_num(T.tolist(), **opts)[0])
        out.append(int(b.py.ikine_num_batch(T[None], **opts)[0][0]))
    return out


@pytest.mark.parametrize("real", REALS)
@pytest.mark.parametrize("name", MODELS)
def test_ikine_num_refuses_out_of_range_options(name, real):
    """Denormal weights used to report KG_IK_CONVERGED on an unreachable target, and
    tol = DBL_MAX reported converged with a pose error of 1.8: both, and every weight in
    (0, 1e-6) or tol outside [1e-15, 1e-3], are KG_IK_INVALID_INPUT now."""
    b = built(name, real)
    far = unreachable_target(b.robot)
    tiny = 1e-40 if real == "float" else 1e-310  # a denormal of the type
    huge = FLT_MAX if real == "float" else 1.7976931348623157e308
    bad = [{"mask": [tiny] * 6}, {"mask": [1, 1, tiny, 1, 1, 1] if not b.robot.planar
                                  else [1, tiny, 0, 0, 0, 1]},
           {"mask": [0.999 * WEIGHT_MIN] * 6}, {"tol": huge}, {"tol": 1.0},
           {"tol": 2 * TOL_RANGE[1]}, {"tol": 0.5 * TOL_RANGE[0]}, {"tol": math.inf},
           {"mask": [1, 1, 1, 1, 1, math.inf]}]
    for opts in bad:
        assert set(_statuses(b, far, **opts)) == {INVALID_INPUT}, opts
    reach = reachable_target(b.robot)
    # the ends of the ranges are accepted, and solve a reachable target
    for opts in ({"mask": [WEIGHT_MIN] * 6}, {"tol": TOL_RANGE[1]},
                 {"tol": TOL_RANGE[0] if real == "double" else 1e-5},
                 {"mask": [1, 1, 0, 0, 0, 1]}):
        assert set(_statuses(b, reach, **opts)) == {CONVERGED}, opts
    # an unreachable target never converges with accepted options
    for opts in ({"mask": [WEIGHT_MIN] * 6, "max_restarts": 2}, {"tol": TOL_RANGE[1]}):
        st = _statuses(b, far, **opts)
        assert INVALID_INPUT not in st and CONVERGED not in st, (opts, st)


# ----------------------------------------------------------------------------- targets


def perturbed_targets(robot, real: str) -> list[np.ndarray]:
    """Reachable poses made slightly or grossly non-rigid: rotations scaled by 1 + s (s
    around the double tolerance 1e-9 and the float one 1e-5), one entry moved, a bottom
    row off, a huge position."""
    T = reachable_target(robot)
    m = T.shape[0] - 1
    out = [T]
    for s in (1e-11, 4e-10, 1e-7, 4e-6, 1e-4):
        t = T.copy()
        t[:m, :m] *= 1 + s
        out.append(t)
    for d in (1e-10, 1e-8, 1e-6, 1e-3):
        t = T.copy()
        t[0, 1] += d
        out.append(t)
    t = T.copy()
    t[m, 0] = 1e-300 if real == "double" else 1e-30  # a bottom row off by a tiny amount
    out.append(t)
    t = T.copy()
    t[0, m] = 1e300 if real == "double" else 1e30  # finite, its square is not
    out.append(t)
    return out


@pytest.mark.parametrize("real", REALS)
@pytest.mark.parametrize("name", ["puma560", "stanford", "planar3r"])
def test_one_target_test_for_every_ik_function(name, real):
    """target_valid, ikine, ikine_config and ikine_num agree on every target (ikine_num
    used to accept a rotation scaled by 1 + 1e-7 that target_valid rejects), in C and
    Python (scalar and batch); a rotation scaled by 1 + 1e-7 is refused in double (1e-9)
    and accepted in float (1e-5)."""
    b = built(name, real)
    robot = b.robot
    nsol = built(name, "double").py.NSOL
    size = robot.pose_shape[0] * robot.pose_shape[1]
    Ts = perturbed_targets(robot, real)
    flat = np.array([t.reshape(-1) for t in Ts])
    _, valid = harness.call(b, "target_valid", [flat], [])
    _, nrows = harness.call(b, "ikine", [flat], [(nsol, robot.n)])
    _, config = harness.call(b, "ikine_config", [flat], [(robot.n,)], extra=[0])
    num = np.array([ikine_num.c_solver(b)(t, None)[0] for t in Ts])
    assert valid[0] == 1 and num[0] == CONVERGED  # the unperturbed target
    assert np.array_equal(valid == 0, num == INVALID_INPUT), (valid, num)
    assert np.all(nrows[valid == 0] == 0) and np.all(config[valid == 0] != 0)
    scaled_1e7 = 3  # index of the 1 + 1e-7 rotation in perturbed_targets
    assert valid[scaled_1e7] == (1 if real == "float" else 0)
    assert valid[-1] == 0 and valid[-2] == 0  # huge position, bottom row off
    if b.py is None:
        return
    py_valid = np.array([b.py.target_valid(t.tolist()) for t in Ts])
    py_num = np.array([b.py.ikine_num(t.tolist())[0] for t in Ts])
    batch_num = b.py.ikine_num_batch(np.array(Ts), max_restarts=2)[0]
    batch_rows = b.py.ikine_batch(flat.reshape(-1, size))
    assert np.array_equal(py_valid, valid == 1)
    assert np.array_equal(py_num == INVALID_INPUT, valid == 0)
    assert np.array_equal(batch_num == INVALID_INPUT, valid == 0)
    assert np.isnan(batch_rows[valid == 0]).all()
