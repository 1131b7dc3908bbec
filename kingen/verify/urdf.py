"""The URDF's own forward kinematics, as a second and independent oracle for URDF models.

A numpy product, base to tip, of every joint's origin — ``Trans(xyz) · Rz(yaw) Ry(pitch)
Rx(roll)`` — and its motion about or along its unit axis (Rodrigues' formula), taken
straight from the parsed URDF joints. It shares nothing with the conversion to an ETS
(`kingen.model.urdf`) but the XML parse, so a conversion mistake shows here even though
the usual check, whose reference is built from the converted model, cannot see it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..model import sampling
from ..model.errors import KingenError
from ..model.snap import snap_angle, snap_cosine
from ..model.urdf import MOVABLE, UrdfJoint, read_urdf_file
from ..model.values import Robot
from . import reference
from .fkine import c_fkine
from .harness import Built
from .report import TOLERANCE, CheckRow, max_error


def _rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp_, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                               math.sin(pitch), math.cos(yaw), math.sin(yaw))
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def _origin(j: UrdfJoint) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = _rpy(*j.rpy)
    t[:3, 3] = j.xyz
    return t


def _motion(axis: tuple[float, float, float], kind: str, q: np.ndarray) -> np.ndarray:
    """(M, 4, 4): rotation by q about `axis` (Rodrigues), or translation q along it."""
    a = np.asarray(axis, float)
    m = np.broadcast_to(np.eye(4), q.shape + (4, 4)).copy()
    if kind == "P":
        m[:, :3, 3] = q[:, None] * a
        return m
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
    m[:, :3, :3] = np.eye(3) + s * k + (1 - c) * (k @ k)
    return m


def fkine(chain: tuple[UrdfJoint, ...], Q: np.ndarray) -> np.ndarray:
    """The pose of the chain's tip at every row of Q (M, N): (M, 4, 4)."""
    Q = np.atleast_2d(np.asarray(Q, float))
    t = np.broadcast_to(np.eye(4), (len(Q), 4, 4)).copy()
    k = 0
    for j in chain:
        t = t @ _origin(j)
        if j.type in MOVABLE:
            t = t @ _motion(j.axis, MOVABLE[j.type], Q[:, k])
            k += 1
    return t


def _snap_value(v: float, written: str | None = None) -> float:
    exact = snap_angle(v, written=written)
    return v if exact is None else float(exact)


def _snap_axis(axis: tuple[float, float, float]) -> tuple[float, float, float]:
    out = [snap_cosine(a) for a in axis]
    if sum(1 for a in out if a) == 1:
        return tuple(out)  # type: ignore[return-value]
    theta = _snap_value(math.acos(max(-1.0, min(1.0, out[2]))))
    phi = _snap_value(math.atan2(out[1], out[0]))
    return (math.cos(phi) * math.sin(theta), math.sin(phi) * math.sin(theta), math.cos(theta))


def snapped(chain: tuple[UrdfJoint, ...]) -> tuple[UrdfJoint, ...]:
    """The chain with its angles and direction cosines read as exact (the model's rule,
    `kingen.model.snap`), applied to the URDF's own values."""
    return tuple(UrdfJoint(j.name, j.type, j.parent, j.child, j.xyz,
                           tuple(_snap_value(v, w) for v, w in  # type: ignore[arg-type]
                                 zip(j.rpy, j.rpy_written, strict=True)),
                           _snap_axis(j.axis) if j.type in MOVABLE else j.axis,
                           j.lower, j.upper, j.mimic, j.line, j.rpy_written) for j in chain)


def urdf_chain(robot: Robot) -> tuple[UrdfJoint, ...]:
    """The parsed URDF joints of `robot`: those it was read with, or for a model written
    by `kingen import`, those of the URDF beside it if its SHA-256 still matches (else ())."""
    src = robot.urdf
    if src is None:
        return ()
    if src.chain:
        return src.chain
    path = Path(robot.path).parent / src.file
    if not robot.path or not path.is_file():
        return ()
    try:
        tree = read_urdf_file(path)
        if tree.sha256 != src.sha256:
            return ()
        return tuple(tree.chain(src.base, src.tip)[2])
    except KingenError:
        return ()


def samples(robot: Robot, count: int = 1000, seed: int = 1) -> np.ndarray:
    """`count` random configurations within the limits, then the zero configuration."""
    return np.vstack([sampling.uniform(robot, count, seed), np.zeros((1, robot.n))])


def snap_difference(robot: Robot, Q: np.ndarray | None = None) -> float:
    """The largest FK difference snapping makes, literal URDF against snapped URDF, over
    `Q` (default: `samples`); 0.0 when nothing was snapped or no URDF is at hand."""
    chain = urdf_chain(robot)
    if not chain or not robot.urdf.snap:
        return 0.0
    Q = samples(robot) if Q is None else Q
    return max_error(fkine(snapped(chain), Q), fkine(chain, Q))


def pose_difference(A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    """The largest position difference (model units) and orientation difference (the
    angle of Raᵀ Rb, rad, from ‖Rb − Ra‖_F = 2√2 sin(θ/2)) between two batches of
    homogeneous poses (spatial 4x4 or planar 3x3)."""
    dp = float(np.abs(A[..., :-1, -1] - B[..., :-1, -1]).max())
    chord = np.linalg.norm(A[..., :-1, :-1] - B[..., :-1, :-1], axis=(-2, -1))
    return dp, float((2 * np.arcsin(np.minimum(1.0, chord / math.sqrt(8)))).max())


def snap_pose_difference(robot: Robot, literal: Robot | None = None,
                         Q: np.ndarray | None = None) -> tuple[str, float, float] | None:
    """What snapping changes in the pose, over `Q` (default: `samples`): ("URDF",
    position, angle) against the literal URDF when it is at hand, else ("model", …)
    against `literal` (the same model read with ``snap=False``), else None."""
    Q = samples(robot) if Q is None else Q
    chain = urdf_chain(robot) if robot.urdf is not None and robot.urdf.snap else ()
    if chain:
        return ("URDF", *pose_difference(fkine(snapped(chain), Q), fkine(chain, Q)))
    if literal is None:
        return None
    return ("model", *pose_difference(reference.fkine(robot, Q), reference.fkine(literal, Q)))


def check_rows(built: Built, Q: np.ndarray) -> list[CheckRow]:
    """The generated fkine against the URDF's own FK at the usual random configurations
    and the zero one: exactly (the URDF with its angles snapped as the model reads
    them), and against the literal URDF within the snap difference."""
    robot = built.robot
    chain = urdf_chain(robot)
    if not chain:
        return []
    Q = samples(robot)
    literal = fkine(chain, Q)
    snap = robot.urdf.snap  # angles were snapped (here, or by `kingen import`)
    exact = fkine(snapped(chain), Q) if snap else literal
    diff = max_error(exact, literal)
    rows = []
    got = []
    if built.lib is not None:
        got.append(("C", c_fkine(built, Q)))
    if built.py is not None:
        got.append(("Python/numpy", built.py.fkine_batch(Q)))
    for lang, T in got:
        if snap:
            rows.append(CheckRow("fkine vs URDF", lang, len(Q), max_error(T, exact), TOLERANCE,
                                 "the URDF's own FK, angles snapped"))
        rows.append(CheckRow("fkine vs URDF", lang, len(Q), max_error(T, literal),
                             TOLERANCE + diff, f"literal URDF; snap difference {diff:.1e}"
                             if snap else "the URDF's own FK"))
    return rows
