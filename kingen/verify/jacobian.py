"""Checks of the Jacobians and manipulability against central finite differences of the
numpy reference (independent of the symbolic path)."""

from __future__ import annotations

import numpy as np

from ..kinematics.jacobian import task_rows
from ..model.values import Robot
from . import reference
from .harness import call
from .report import CheckRow, max_error

TOLERANCE = 1e-7  # against central finite differences of the numpy reference
FD_STEP = 1e-5
FK_TOLERANCE = 1e-12


def fd_jacobians(robot: Robot, Q, h: float = FD_STEP) -> tuple[np.ndarray, np.ndarray]:
    """World- and tool-frame Jacobians by central differences of `kingen.reference.fkine`
    (independent of the symbolic path): shape (M, rows, N) each.

    Column j: ``v = dt/dq_j`` (tool frame: ``Rᵀ dt``), ``ω = vee(dR Rᵀ)`` (tool frame:
    ``vee(Rᵀ dR)``), the skew part taken symmetrically. Truncation error ~h²/6 per unit
    length, rounding ~1e-16/h: about 1e-10 for h = 1e-5 and arms of metres.
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    m, n = Q.shape
    d = 2 if robot.planar else 3
    rows = task_rows(robot)
    T = reference.fkine(robot, Q)
    R = T[:, :d, :d]
    Rt = np.swapaxes(R, 1, 2)
    j0 = np.zeros((m, rows, n))
    je = np.zeros((m, rows, n))
    for j in range(n):
        qp, qm = Q.copy(), Q.copy()
        qp[:, j] += h
        qm[:, j] -= h
        dT = (reference.fkine(robot, qp) - reference.fkine(robot, qm)) / (2 * h)
        dR, dt = dT[:, :d, :d], dT[:, :d, d]
        j0[:, :d, j] = dt
        je[:, :d, j] = np.einsum("mij,mj->mi", Rt, dt)
        for W, J in ((dR @ Rt, j0), (Rt @ dR, je)):
            if robot.planar:
                J[:, 2, j] = (W[:, 1, 0] - W[:, 0, 1]) / 2
            else:
                J[:, 3, j] = (W[:, 2, 1] - W[:, 1, 2]) / 2
                J[:, 4, j] = (W[:, 0, 2] - W[:, 2, 0]) / 2
                J[:, 5, j] = (W[:, 1, 0] - W[:, 0, 1]) / 2
    return j0, je


def yoshikawa(J: np.ndarray) -> np.ndarray:
    """Product of the singular values of each (rows, N) matrix: sqrt(det(J Jᵀ)) for
    rows ≤ N, sqrt(det(Jᵀ J)) otherwise."""
    return np.prod(np.linalg.svd(J, compute_uv=False), axis=-1)


def check_rows(built, Q) -> list:
    """jacob0, jacobe and fkine_jacob0 against central differences of the numpy reference
    (≤ 1e-7; the pose of fkine_jacob0 against the reference itself, ≤ 1e-12), and both
    manipulabilities against the singular values of the finite-difference Jacobian."""
    robot = built.robot
    Q = np.asarray(Q, dtype=float)
    rows, n = task_rows(robot), robot.n
    j0, je = fd_jacobians(robot, Q)
    T = reference.fkine(robot, Q)
    ntrans = 2 if robot.planar else 3
    w_all, w_trans = yoshikawa(j0), yoshikawa(j0[:, :ntrans])
    expected = {"jacob0": j0, "jacobe": je}
    out: list = []

    def row(fname, lang, got, exp, tol=TOLERANCE):
        note = "vs finite differences" if tol == TOLERANCE else "vs the reference FK"
        out.append(CheckRow(fname, lang, len(Q), max_error(np.asarray(got, dtype=float), exp), tol,
                            note))

    jshape = (rows, n)
    if built.lib is not None:
        for f in ("jacob0", "jacobe"):
            row(f, "C", call(built, f, [Q], [jshape])[0][0], expected[f])
        (t, j), _ = call(built, "fkine_jacob0", [Q], [robot.pose_shape, jshape])
        row("T, fkine_jacob0", "C", t, T, FK_TOLERANCE)
        row("J, fkine_jacob0", "C", j, j0)
        row("manipulability", "C", call(built, "manipulability", [Q], [])[1], w_all)
        row("manipulability_trans", "C", call(built, "manipulability_trans", [Q], [])[1], w_trans)
    if built.py is not None:
        py = built.py
        qs = Q.tolist()
        for f in ("jacob0", "jacobe"):
            row(f, "Python", [getattr(py, f)(q) for q in qs], expected[f])
            row(f"{f}_batch", "Python/numpy", getattr(py, f"{f}_batch")(Q), expected[f])
        pairs = [py.fkine_jacob0(q) for q in qs]
        row("T, fkine_jacob0", "Python", [p[0] for p in pairs], T, FK_TOLERANCE)
        row("J, fkine_jacob0", "Python", [p[1] for p in pairs], j0)
        tb, jb = py.fkine_jacob0_batch(Q)
        row("T, fkine_jacob0_batch", "Python/numpy", tb, T, FK_TOLERANCE)
        row("J, fkine_jacob0_batch", "Python/numpy", jb, j0)
        for f, w in (("manipulability", w_all), ("manipulability_trans", w_trans)):
            row(f, "Python", [getattr(py, f)(q) for q in qs], w)
            row(f"{f}_batch", "Python/numpy", getattr(py, f"{f}_batch")(Q), w)
    return out
