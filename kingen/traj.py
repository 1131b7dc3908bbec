"""Trajectories in numpy: the textbook's joint- and Cartesian-space interpolators, and IK
along a path. No code generation; nothing in the generator depends on this module.

Conventions (Corke, *Robotics, Vision and Control*, ch. 3, and roboticstoolbox-python):

- `quintic` / `jtraj`: the quintic polynomial with given start and end velocities and
  zero start and end accelerations; `t` is a number of steps (time normalised to
  [0, 1]) or an array of times starting at 0.
- `trapezoidal` (`lspb`): constant acceleration, cruise at velocity V, constant
  deceleration; V defaults to 1.5 × the mean velocity and must lie in
  (|Δq|/tf, 2|Δq|/tf].
- `mtraj`: a scalar profile applied to every joint.
- `mstraj`: straight segments through via points, each blended into the next by a
  constant acceleration over `tacc` seconds centred on the via point (so the path cuts
  each corner by Δv·tacc/8), segment times from the slowest joint at `qdmax` or given,
  sampled every `dt`, starting and ending at rest.
- `ctraj`: SE(3) poses along a straight line, the rotation slerped, at path parameters
  s in [0, 1] (a trapezoidal profile for a number of steps).
- `ikine_path`: IK at every pose, each solution the one nearest the previous step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import api
from .kinematics.ikine import Solution
from .kinematics.ikine.solution import numeric_solver, target_of
from .kinematics.numeric import pose_function
from .model.values import Robot


@dataclass
class Trajectory:
    """Samples of a trajectory: times `t` (M,), positions `q`, velocities `qd` and
    accelerations `qdd` (M, N) (or (M,) for one scalar)."""

    name: str
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    arrive: np.ndarray = field(default_factory=lambda: np.zeros(0))  # mstraj: via times

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        shape = "x".join(map(str, self.q.shape))
        return f"Trajectory({self.name}, {shape}, t = {self.t[0]:g} … {self.t[-1]:g} s)"


def _times(t: int | np.ndarray) -> tuple[np.ndarray, float]:
    """(times, their span): `t` steps over [0, 1], or the given times (from 0)."""
    if isinstance(t, (int, np.integer)):
        if t < 2:
            raise ValueError(f"a trajectory needs at least 2 steps, not {t}")
        return np.linspace(0.0, 1.0, int(t)), 1.0
    ts = np.asarray(t, dtype=float).reshape(-1)
    if len(ts) < 2 or ts[0] != 0 or np.any(np.diff(ts) <= 0):
        raise ValueError("times must start at 0 and increase")
    return ts, float(ts[-1])


def quintic(q0: float, qf: float, t: int | np.ndarray, qd0: float = 0.0,
            qdf: float = 0.0) -> Trajectory:
    """Scalar quintic from q0 to qf with start/end velocities qd0/qdf, zero start and
    end accelerations."""
    out = jtraj(np.array([q0], float), np.array([qf], float), t, np.array([qd0], float),
                np.array([qdf], float))
    return Trajectory("quintic", out.t, out.q[:, 0], out.qd[:, 0], out.qdd[:, 0])


def jtraj(q0, qf, t: int | np.ndarray, qd0=None, qdf=None) -> Trajectory:
    """Joint-space quintic from q0 to qf (N,) for every joint at once."""
    q0, qf = np.asarray(q0, float).reshape(-1), np.asarray(qf, float).reshape(-1)
    if q0.shape != qf.shape:
        raise ValueError(f"q0 has {q0.size} joints and qf {qf.size}")
    qd0 = np.zeros_like(q0) if qd0 is None else np.asarray(qd0, float).reshape(-1)
    qdf = np.zeros_like(q0) if qdf is None else np.asarray(qdf, float).reshape(-1)
    ts, span = _times(t)
    d = qf - q0
    # q(s) = A s^5 + B s^4 + C s^3 + E s + F, s = t / span: q(0) = q0, q(1) = qf,
    # q'(0) = qd0·span, q'(1) = qdf·span, q''(0) = q''(1) = 0
    A = 6 * d - 3 * (qdf + qd0) * span
    B = -15 * d + (8 * qd0 + 7 * qdf) * span
    C = 10 * d - (6 * qd0 + 4 * qdf) * span
    E = qd0 * span
    s = (ts / span)[:, None]
    q = ((((A * s + B) * s + C) * s) * s + E) * s + q0
    qd = (((5 * A * s + 4 * B) * s + 3 * C) * s * s + E) / span
    qdd = ((20 * A * s + 12 * B) * s + 6 * C) * s / span ** 2
    return Trajectory("jtraj", ts, q, qd, qdd)


def trapezoidal(q0: float, qf: float, t: int | np.ndarray, V: float | None = None
                ) -> Trajectory:
    """Scalar trapezoidal velocity profile (linear segment with parabolic blends)."""
    if isinstance(t, (int, np.integer)):
        ts = np.arange(int(t), dtype=float)  # steps 0 … t-1, as roboticstoolbox does
        if len(ts) < 2:
            raise ValueError(f"a trajectory needs at least 2 steps, not {t}")
    else:
        ts, _ = _times(t)
    tf = float(ts[-1])
    d = qf - q0
    if d == 0:
        zero = np.zeros_like(ts)
        return Trajectory("trapezoidal", ts, zero + q0, zero, zero)
    if V is None:
        V = 1.5 * d / tf
    else:
        V = math.copysign(abs(V), d)
        if abs(V) <= abs(d) / tf:
            raise ValueError(f"V = {abs(V):g} is too small: the motion needs more than "
                             f"{abs(d) / tf:g}")
        if abs(V) > 2 * abs(d) / tf:
            raise ValueError(f"V = {abs(V):g} is too large: at most {2 * abs(d) / tf:g}")
    tb = (q0 - qf + V * tf) / V  # blend time
    a = V / tb
    q, qd, qdd = np.empty_like(ts), np.empty_like(ts), np.empty_like(ts)
    rise, fall = ts <= tb, ts > tf - tb
    cruise = ~rise & ~fall
    q[rise] = q0 + a / 2 * ts[rise] ** 2
    qd[rise], qdd[rise] = a * ts[rise], a
    q[cruise] = (qf + q0 - V * tf) / 2 + V * ts[cruise]
    qd[cruise], qdd[cruise] = V, 0.0
    r = tf - ts[fall]
    q[fall] = qf - a / 2 * r ** 2
    qd[fall], qdd[fall] = a * r, -a
    return Trajectory("trapezoidal", ts, q, qd, qdd)


lspb = trapezoidal


def mtraj(tfunc: Callable[..., Trajectory], q0, qf, t: int | np.ndarray) -> Trajectory:
    """A scalar profile (`quintic` or `trapezoidal`) applied to every joint."""
    q0, qf = np.asarray(q0, float).reshape(-1), np.asarray(qf, float).reshape(-1)
    parts = [tfunc(a, b, t) for a, b in zip(q0, qf, strict=True)]
    stack = [np.stack([getattr(p, k) for p in parts], axis=1) for k in ("q", "qd", "qdd")]
    return Trajectory(f"mtraj({tfunc.__name__})", parts[0].t, *stack)


def mstraj(viapoints, dt: float, tacc: float, qdmax=None, tsegment=None, q0=None
           ) -> Trajectory:
    """Multi-segment trajectory from `q0` (default: the first via point) at rest
    through `viapoints` (M, N) to the last one at rest: straight segments, each joined
    to the next by a constant acceleration over `tacc` centred on the via point.

    Segment times are `tsegment` (M,), or — the toolbox's rule — for segment k the
    slowest joint's ``taccx + ceil(|Δq| / qdmax / dt)·dt`` (taccx = tacc/2 for the first
    segment, else tacc), at least 2·tacc. The trajectory lasts their sum and is sampled
    at dt, 2·dt, …, the end (the start q0 itself is not a sample, as in the toolbox);
    the first and last segments give half a blend to the start and the stop. `arrive`
    holds the times at which the path (virtually) passes each via point."""
    P = np.atleast_2d(np.asarray(viapoints, float))
    if q0 is None:
        q0, P = P[0], P[1:]
    P = np.vstack([np.asarray(q0, float).reshape(1, -1), P])
    nseg = len(P) - 1
    if nseg < 1:
        raise ValueError("mstraj needs at least one via point after q0")
    if dt <= 0 or tacc < 0:
        raise ValueError("dt must be positive and tacc non-negative")
    tacc = math.ceil(tacc / dt - 1e-9) * dt
    half = math.ceil(tacc / 2 / dt - 1e-9) * dt
    dq = np.diff(P, axis=0)
    if tsegment is not None:
        T = np.asarray(tsegment, float).reshape(-1)
        if len(T) != nseg:
            raise ValueError(f"tsegment has {len(T)} times for {nseg} segments")
        if np.any(T < 0):
            raise ValueError("segment times must not be negative")
    elif qdmax is not None:
        vmax = np.broadcast_to(np.asarray(qdmax, float), P.shape[1:])
        if np.any(vmax <= 0):
            raise ValueError("qdmax must be positive")
        taccx = np.full(nseg, tacc)
        taccx[0] = half
        T = np.max(taccx[:, None] + np.ceil(np.abs(dq) / vmax / dt - 1e-9) * dt, axis=1)
        T = np.maximum(T, 2 * tacc)
    else:
        raise ValueError("give qdmax or tsegment")
    # the via points' (virtual) times: the first and last segments lose half a blend
    spacing = T.copy()
    spacing[0] -= half
    spacing[-1] -= half
    if tacc > 0 and np.any(spacing < tacc - 1e-12):
        raise ValueError(f"segment times too short for blends of tacc = {tacc:g}")
    via = half + np.concatenate([[0.0], np.cumsum(spacing)])
    with np.errstate(invalid="ignore", divide="ignore"):
        v = np.where(spacing[:, None] > 0, dq / spacing[:, None], 0.0)
    v = np.vstack([np.zeros((1, P.shape[1])), v, np.zeros((1, P.shape[1]))])
    total = float(T.sum())
    ts = dt * np.arange(1, int(round(total / dt)) + 1)
    q = np.empty((len(ts), P.shape[1]))
    qd, qdd = np.empty_like(q), np.zeros_like(q)
    for i, t in enumerate(ts):
        near = int(np.argmin(np.abs(via - t)))
        tau = t - via[near]
        if tacc > 0 and abs(tau) <= half + 1e-12:  # the blend around via point `near`
            a = (v[near + 1] - v[near]) / (2 * half)
            x = tau + half
            q[i] = P[near] + v[near] * tau + a / 2 * x * x
            qd[i] = v[near] + a * x
            qdd[i] = a
        elif t >= via[-1]:  # at rest after the last via point (tacc = 0)
            q[i], qd[i] = P[-1], 0.0
        else:  # the straight part of segment `seg` (via point seg to seg + 1)
            seg = int(np.clip(np.searchsorted(via, t, side="right") - 1, 0, nseg - 1))
            q[i] = P[seg] + v[seg + 1] * (t - via[seg])
            qd[i] = v[seg + 1]
    return Trajectory("mstraj", ts, q, qd, qdd, arrive=via[1:])


# ---------------------------------------------------------------- SE(3)

def _quaternion(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    tr = np.trace(R)
    cands = [tr, R[0, 0], R[1, 1], R[2, 2]]
    k = int(np.argmax(cands))
    if k == 0:
        w = math.sqrt(1 + tr) / 2
        q = [w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
             (R[1, 0] - R[0, 1]) / (4 * w)]
    else:
        i, j, m = k - 1, k % 3, (k + 1) % 3
        x = math.sqrt(max(0.0, 1 + 2 * R[i, i] - tr)) / 2
        q = [0.0] * 4
        q[0] = (R[m, j] - R[j, m]) / (4 * x)
        q[1 + i] = x
        q[1 + j] = (R[j, i] + R[i, j]) / (4 * x)
        q[1 + m] = (R[m, i] + R[i, m]) / (4 * x)
    out = np.array(q)
    return out / np.linalg.norm(out)


def _rotation(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _slerp(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    dot = float(np.dot(a, b))
    if dot < 0:  # the shorter way round
        b, dot = -b, -dot
    if dot > 1 - 1e-12:
        out = a + s * (b - a)
        return out / np.linalg.norm(out)
    th = math.acos(dot)
    return (math.sin((1 - s) * th) * a + math.sin(s * th) * b) / math.sin(th)


def ctraj(T0: np.ndarray, T1: np.ndarray, t: int | np.ndarray) -> np.ndarray:
    """Poses (M, 4, 4) from T0 to T1: translation along the straight line, rotation by
    slerp, at path parameters s = `t` (values in [0, 1]) or, for a number of steps, a
    trapezoidal profile from 0 to 1."""
    T0, T1 = np.asarray(T0, float), np.asarray(T1, float)
    if isinstance(t, (int, np.integer)):
        s = trapezoidal(0.0, 1.0, int(t)).q
    else:
        s = np.asarray(t, float).reshape(-1)
        if np.any((s < 0) | (s > 1)):
            raise ValueError("path parameters must lie in [0, 1]")
    qa, qb = _quaternion(T0[:3, :3]), _quaternion(T1[:3, :3])
    out = np.broadcast_to(np.eye(4), (len(s), 4, 4)).copy()
    for i, si in enumerate(s):
        out[i, :3, :3] = _rotation(_slerp(qa, qb, float(si)))
        out[i, :3, 3] = (1 - si) * T0[:3, 3] + si * T1[:3, 3]
    return out


# ---------------------------------------------------------------- IK along a path

@dataclass
class PathSolution:
    """`q` (M, N) along the path; `failed` lists the steps where the arm could not follow
    (no solution, or a joint jumped by more than `max_step`), with why."""

    q: np.ndarray
    method: str
    failed: list[tuple[int, str]]

    @property
    def ok(self) -> bool:
        return not self.failed


def _unwrap(q: np.ndarray, ref: np.ndarray, revolute: np.ndarray) -> np.ndarray:
    """Each revolute joint moved by a multiple of 2π to the value nearest `ref`."""
    out = q.copy()
    out[revolute] = ref[revolute] + np.remainder(q[revolute] - ref[revolute] + math.pi,
                                                 2 * math.pi) - math.pi
    return out


def _numerical(robot: Robot, T: np.ndarray, q0: np.ndarray, tol: float = 1e-12,
               iterations: int = 200) -> tuple[np.ndarray, bool]:
    """Levenberg–Marquardt on the pose error, central-difference Jacobian; (q, converged)."""
    pose = pose_function(robot)
    q = q0.copy()
    lam = 1e-3

    def err(q):
        return (pose(q[None])[0] - T).reshape(-1)

    e = err(q)
    for _ in range(iterations):
        if float(e @ e) < tol ** 2:
            return q, True
        h = 1e-7
        J = np.stack([(err(q + h * d) - err(q - h * d)) / (2 * h)
                      for d in np.eye(len(q))], axis=1)
        A = J.T @ J
        g = J.T @ e
        step = np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-12), -g)
        e_new = err(q + step)
        if float(e_new @ e_new) < float(e @ e):
            q, e, lam = q + step, e_new, max(lam / 3, 1e-12)
        else:
            lam *= 4
    return q, float(e @ e) < tol ** 2


def ikine_path(robot: Robot, Ts: np.ndarray, q0, max_step: float | None = None
               ) -> PathSolution:
    """Joint values along the poses `Ts` (M, 4, 4) starting near `q0`: the closed-form
    solution nearest the previous step (revolute joints unwrapped to it) where the arm
    has one (a free-joint arm keeps its free joint at the previous step's value), else the
    numerical IK seeded from the previous step. A step fails if no solution is found or a
    joint moves more than `max_step` (default: 0.5 rad or m)."""
    Ts = np.asarray(Ts, float)
    prev = np.asarray(q0, float).reshape(-1)
    revolute = np.array([c == "R" for c in robot.structure])
    limit = 0.5 if max_step is None else max_step
    sol: Solution | None = api.closed_form(robot)
    solve = numeric_solver(sol) if sol is not None else None
    out, failed = np.full((len(Ts), robot.n), np.nan), []
    for i, T in enumerate(Ts):
        q = None
        if solve is not None:
            rows = solve(target_of(sol, T, prev))
            rows = rows[~np.isnan(rows).any(axis=1)]
            if len(rows):
                rows = np.array([_unwrap(r, prev, revolute) for r in rows])
                q = rows[np.argmin(np.abs(rows - prev).max(axis=1))]
            elif sol.free is None:
                failed.append((i, "no solution (unreachable)"))
                continue
        if q is None:
            # no closed form, or no solution with the free joint held: the numerical IK
            q, ok = _numerical(robot, T, prev)
            if not ok:
                failed.append((i, "the numerical IK did not converge"))
                continue
            q = _unwrap(q, prev, revolute)
        jump = float(np.abs(q - prev).max())
        if i and jump > limit:
            failed.append((i, f"a joint moves {jump:.3g} in one step (more than {limit:g})"))
        out[i], prev = q, q
    return PathSolution(out, "closed form" if solve is not None else "numerical", failed)


__all__ = ["Trajectory", "quintic", "jtraj", "trapezoidal", "lspb", "mtraj", "mstraj",
           "ctraj", "ikine_path", "PathSolution"]
