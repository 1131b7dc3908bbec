"""Checks of the generated numerical IK on random reachable targets, judged by the numpy
reference FK (never by the generated FK the solver used)."""

from __future__ import annotations

import math

import numpy as np

from ..codegen.lower.ikine_num import CONVERGED, DEFAULTS
from ..model import sampling
from ..model.values import Robot
from . import reference
from .report import CheckRow

REPRODUCE_TOLERANCE = 1e-10  # converged solutions: max |fkine_ref(q) - T| (weighted rows)
FLOAT_REPRODUCE_TOLERANCE = 5e-5  # the same for the float C (tol 1e-5 on the residual)


def task_weights(robot: Robot, mask) -> np.ndarray:
    """The mask as weights of the error rows (planar: tx ty rz of the 6-vector)."""
    m = np.asarray(mask, dtype=float)
    if robot.planar and m.size == 6:
        m = m[[0, 1, 5]]
    return m


def pose_error(robot: Robot, T: np.ndarray, target: np.ndarray, mask=None) -> np.ndarray:
    """Max abs difference of the pose elements that the mask constrains, from the numpy
    side (no generated code): translation rows for tx ty tz; the rotation as a whole
    when all rotation weights are set; for a partial rotation mask (SCARA yaw only)
    the yaw-relevant part, the angle of the tool x-axis about z."""
    T = np.atleast_3d(T).reshape(-1, *robot.pose_shape)
    target = np.asarray(target, dtype=float).reshape(-1, *robot.pose_shape)
    w = task_weights(robot, (1.0,) * 6 if mask is None else mask)
    d = 2 if robot.planar else 3
    parts = [np.abs(T[:, :d, d] - target[:, :d, d])[:, w[:d] > 0].max(axis=1, initial=0.0)]
    rot = w[d:] > 0
    if rot.all():
        parts.append(np.abs(T[:, :d, :d] - target[:, :d, :d]).reshape(len(T), -1).max(axis=1))
    elif rot.any():  # spatial, some rotation rows: compare the angle-axis rows asked for
        for i in np.flatnonzero(rot):
            parts.append(np.abs(_angle_axis(target[:, :3, :3] @ np.swapaxes(T[:, :3, :3],
                                                                              1, 2))[:, i]))
    return np.max(np.stack(parts), axis=0)


def _angle_axis(R: np.ndarray) -> np.ndarray:
    """Angle-axis vectors of rotation matrices (M, 3, 3), away from π."""
    lv = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]],
                  axis=1)
    ln = np.linalg.norm(lv, axis=1)
    th = np.arctan2(ln, np.trace(R, axis1=1, axis2=2) - 1)
    f = np.where(ln > 0, th / np.where(ln > 0, ln, 1), 0.5)
    return lv * f[:, None]


def random_targets(robot: Robot, count: int, seed: int) -> tuple[np.ndarray, np.ndarray,
                                                                   np.ndarray]:
    """Reachable targets (numpy reference FK of random q within the limits) and random
    starts: (Qtrue, T, Q0)."""
    rng = sampling.rng_of(seed)
    qt = sampling.uniform(robot, count, rng)
    q0 = sampling.uniform(robot, count, rng)
    return qt, reference.fkine(robot, qt), q0


def c_solver(built, **options):
    """A Python callable (T, q0) -> (status, q, residual, iterations, attempts) around the
    compiled `<prefix>ikine_num_info` (double, or float for a float `built`)."""
    ffi, lib, robot = built.ffi, built.lib, built.robot
    sfx, scalar = ("_f", "float") if built.real == "float" else ("", "double")
    fn = getattr(lib, f"{built.prefix}ikine_num_info")
    opt = ffi.new(f"kg_ik_options{sfx} *")
    getattr(lib, f"{built.prefix}ikine_num_defaults")(opt)
    for key, value in options.items():
        if key == "mask":
            opt.mask[0:6] = [float(v) for v in _mask6(robot, value)]
        else:
            setattr(opt, key, value)
    size = robot.pose_shape[0] * robot.pose_shape[1]
    tbuf, q0buf = ffi.new(f"{scalar}[]", size), ffi.new(f"{scalar}[]", robot.n)
    qbuf, info = ffi.new(f"{scalar}[]", robot.n), ffi.new(f"kg_ik_info{sfx} *")

    def solve(T, q0=None):
        tbuf[0:size] = np.asarray(T, dtype=float).reshape(-1).tolist()
        if q0 is None:
            status = fn(tbuf, ffi.NULL, opt, qbuf, info)
        else:
            q0buf[0:robot.n] = [float(v) for v in q0]
            status = fn(tbuf, q0buf, opt, qbuf, info)
        return status, np.array(ffi.unpack(qbuf, robot.n)), info.residual, info.iterations, \
            info.attempts

    return solve


def _mask6(robot: Robot, mask) -> list[float]:
    m = [float(v) for v in mask]
    if robot.planar and len(m) == 3:
        m = [m[0], m[1], 0.0, 0.0, 0.0, m[2]]
    return m


CHECK_TARGETS = {"C": 10_000, "Python": 100, "Python/numpy": 10_000}


CHECK_SEED = 5


MIN_SUCCESS = 0.95  # of the random reachable targets in the check (fewer fails the row)


def summary(results, targets: np.ndarray, robot: Robot, mask=None,
            tol: float = DEFAULTS["tol"]) -> dict:
    """Statistics of solves `results` = [(status, q, residual, iterations, ...)] of
    `targets`: converged fraction, median and p99 iterations (all solves), max residual
    of the converged ones, and `error`: the max reproduction error of the converged
    solutions measured with the numpy reference FK (inf if any converged solve reports a
    residual above `tol`)."""
    status = np.array([r[0] for r in results])
    conv = status == CONVERGED
    iters = np.array([r[3] for r in results], dtype=float)
    res = np.array([r[2] for r in results], dtype=float)
    err = 0.0
    if conv.any():
        Q = np.array([r[1] for r, c in zip(results, conv, strict=True) if c], dtype=float)
        err = float(pose_error(robot, reference.fkine(robot, Q), targets[conv], mask).max())
        if np.any(res[conv] > tol):
            err = math.inf
    return {"converged": float(conv.mean()), "median_iterations": float(np.median(iters)),
            "p99_iterations": float(np.percentile(iters, 99)),
            "max_residual": float(res[conv].max()) if conv.any() else math.nan,
            "error": err, "status": np.bincount(status, minlength=4).tolist()}


def row(name: str, lang: str, stats: dict, count: int,
        tolerance: float = REPRODUCE_TOLERANCE) -> CheckRow:
    """A check row from `summary` statistics; fails below MIN_SUCCESS converged."""
    err = stats["error"] if stats["converged"] >= MIN_SUCCESS else math.inf
    note = (f"{100 * stats['converged']:.2f}% converged, iterations median "
            f"{stats['median_iterations']:.0f} p99 {stats['p99_iterations']:.0f}, max residual "
            f"{stats['max_residual']:.1e}")
    return CheckRow(name, lang, count, err, tolerance, note)


def check_rows(built, Q) -> list:
    """ikine_num on random reachable targets (numpy reference FK of random q within the
    limits, random starts): 10,000 in C and in the numpy batch, 100 in scalar Python.
    A row fails if a converged solution misses its target by more than 1e-10 (numpy
    reference FK), reports a residual above tol, or if fewer than 95% converged."""
    robot = built.robot
    # 10 targets per FK sample, at most CHECK_TARGETS: 10,000 for the default check,
    # fewer for a quick one (`check(…, samples=N)`)
    limit = {lang: min(k, 10 * len(Q)) for lang, k in CHECK_TARGETS.items()}
    n_max = max(limit.values())
    _, targets, starts = random_targets(robot, n_max, CHECK_SEED)
    rows = []
    if built.lib is not None:
        k = limit["C"]
        solve = c_solver(built)
        res = [solve(t, q0) for t, q0 in zip(targets[:k], starts[:k], strict=True)]
        rows.append(row("ikine_num", "C", summary(res, targets[:k], robot), k))
    if built.py is not None:
        k = limit["Python"]
        res = [built.py.ikine_num(t.tolist(), q0.tolist())
               for t, q0 in zip(targets[:k], starts[:k], strict=True)]
        rows.append(row("ikine_num", "Python", summary(res, targets[:k], robot), k))
        k = limit["Python/numpy"]
        st, qs, rs, its = built.py.ikine_num_batch(targets[:k], starts[:k])
        res = list(zip(st.tolist(), qs, rs.tolist(), its.tolist(), strict=True))
        rows.append(row("ikine_num_batch", "Python/numpy", summary(res, targets[:k], robot), k))
    return rows
