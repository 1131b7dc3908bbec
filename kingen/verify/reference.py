"""Independent numeric forward kinematics (numpy), the oracle for all generated code.

Plain products of link matrices, vectorised over configurations: ``T = base · A_1 ⋯
A_N · tool``. DH models use the closed-form DH link matrix, ETS models the elementary
matrices. It shares nothing with the symbolic path but the model data (as floats).
"""

from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from ..model.evaluate import evaluate
from ..model.frames import rot, trans
from ..model.values import ETS, Robot


def dh_standard(theta, d, a, alpha) -> np.ndarray:
    """Rz(θ) Tz(d) Tx(a) Rx(α) in closed form."""
    theta, d, a, alpha = np.broadcast_arrays(*(np.asarray(x, float) for x in (theta, d, a,
                                                                              alpha)))
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    m = np.zeros(theta.shape + (4, 4))
    m[..., 0, :] = np.stack([ct, -st * ca, st * sa, a * ct], -1)
    m[..., 1, :] = np.stack([st, ct * ca, -ct * sa, a * st], -1)
    m[..., 2, 1], m[..., 2, 2], m[..., 2, 3] = sa, ca, d
    m[..., 3, 3] = 1.0
    return m


def dh_modified(theta, d, a, alpha) -> np.ndarray:
    """Rx(α) Tx(a) Rz(θ) Tz(d) in closed form (Craig)."""
    theta, d, a, alpha = np.broadcast_arrays(*(np.asarray(x, float) for x in (theta, d, a,
                                                                              alpha)))
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    m = np.zeros(theta.shape + (4, 4))
    m[..., 0, :] = np.stack([ct, -st, np.zeros_like(ct), a], -1)
    m[..., 1, :] = np.stack([st * ca, ct * ca, -sa, -sa * d], -1)
    m[..., 2, :] = np.stack([st * sa, ct * sa, ca, ca * d], -1)
    m[..., 3, 3] = 1.0
    return m


@functools.lru_cache(maxsize=4096)
def _numeric(value: sp.Expr, parameters: tuple) -> float:
    # evalf at 30 digits costs ~0.5 ms: the checks evaluate the same constants thousands
    # of times (the IK check's singularity test calls fkine per sample)
    return float(sp.sympify(value).xreplace(dict(parameters)).evalf(30))


def _constant(robot: Robot, value, m: int, values: dict | None):
    """A constant's value: a float, or (M,) when `values` gives names per sample."""
    if values is None:
        return _numeric(value, tuple(robot.parameters.items()))
    return np.broadcast_to(np.asarray(evaluate(sp.sympify(value), values), float), (m,))


def _ets_matrices(robot: Robot, ets: ETS, Q: np.ndarray, values: dict | None = None
                  ) -> np.ndarray:
    t = np.broadcast_to(np.eye(4), (Q.shape[0], 4, 4)).copy()
    for e in ets:
        if e.joint is not None:
            v = -Q[:, e.joint] if e.flip else Q[:, e.joint]
        else:
            v = np.full(Q.shape[0], _constant(robot, e.value, Q.shape[0], values))
        t = t @ (rot(e.axis, v) if e.is_rotation else trans(e.axis, v))
    return t


def fkine(robot: Robot, Q, values: dict | None = None) -> np.ndarray:
    """Poses for configurations `Q` of shape (M, N) or (N,): (M, 4, 4) or (M, 3, 3).

    `values` (optional) gives the named constants per configuration (name → (M,)
    array) instead of `robot.parameters`, e.g. to check a model for all constants."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    if Q.shape[1] != robot.n:
        raise ValueError(f"expected {robot.n} joint values, got {Q.shape[1]}")
    if robot.convention == "ets":
        t = _ets_matrices(robot, robot.full_chain(), Q, values)
    else:
        m = Q.shape[0]

        def num(x):
            return _constant(robot, x, m, values)
        t = _ets_matrices(robot, robot.base, Q, values)
        link = dh_standard if robot.convention == "standard" else dh_modified
        for j, lk in enumerate(robot.links):
            v = (-Q[:, j] if lk.flip else Q[:, j]) + num(lk.offset)
            theta = v if lk.is_revolute else num(lk.theta)
            d = num(lk.d) if lk.is_revolute else v
            t = t @ link(theta, d, num(lk.a), num(lk.alpha))
        t = t @ _ets_matrices(robot, robot.tool, Q, values)
    if robot.planar:
        return t[:, [0, 1, 3]][:, :, [0, 1, 3]]
    return t
