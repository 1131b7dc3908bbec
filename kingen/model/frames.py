"""Numeric frames along a chain (numpy): products of elementary matrices, vectorised over
configurations. `Robot.fkine_all` gives them; the verify layer's reference uses the
elementary matrices. Independent of the symbolic derivation.

Conventions: ``Rx Ry Rz`` rotate about, ``Tx Ty Tz`` translate along the current frame's
axis; a chain is read left to right, base to tool.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np


def rot(axis: str, angle: np.ndarray) -> np.ndarray:
    """Rotations about `axis` ('x', 'y' or 'z') by `angle` (...,): (..., 4, 4)."""
    c, s = np.cos(angle), np.sin(angle)
    m = np.zeros(angle.shape + (4, 4))
    m[..., 3, 3] = 1.0
    i = "xyz".index(axis)
    j, k = (i + 1) % 3, (i + 2) % 3
    m[..., i, i] = 1.0
    m[..., j, j], m[..., j, k], m[..., k, j], m[..., k, k] = c, -s, s, c
    return m


def trans(axis: str, dist: np.ndarray) -> np.ndarray:
    """Translations along `axis` by `dist` (...,): (..., 4, 4)."""
    m = np.zeros(dist.shape + (4, 4))
    m[..., [0, 1, 2, 3], [0, 1, 2, 3]] = 1.0
    m[..., "xyz".index(axis), 3] = dist
    return m


def chain_frames(chain: Sequence, nbase: int, Q: np.ndarray,
                 constant: Callable[[object], float], planar: bool) -> np.ndarray:
    """The frames of `chain` (elementary transforms with ``kind``, ``joint``, ``flip``,
    ``value``; the first `nbase` the base) at `Q` (M, N): (M, N + 2, 4, 4), or 3x3 for
    planar chains — the base, for each joint the frame just before its motion (whose
    x, y or z axis is the joint's axis), and the tool. `constant` gives a constant's
    value."""
    t = np.broadcast_to(np.eye(4), (Q.shape[0], 4, 4)).copy()
    out = []
    for k, e in enumerate(chain):
        if k == nbase:
            out.append(t)
        if e.joint is not None:
            out.append(t)
            v = -Q[:, e.joint] if e.flip else Q[:, e.joint]
        else:
            v = np.full(Q.shape[0], constant(e.value))
        t = t @ (rot(e.kind[1], v) if e.kind[0] == "R" else trans(e.kind[1], v))
    if len(chain) == nbase:
        out.append(t)
    out.append(t)
    F = np.stack(out, axis=1)
    if planar:
        return F[:, :, [0, 1, 3]][:, :, :, [0, 1, 3]]
    return F
