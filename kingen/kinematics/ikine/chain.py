"""The chain as ``C0 J1 C1 … Jn Cn`` (joints J, constant transforms C) and its algebra."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from ...model.values import ET, Robot, joint_symbol
from ..fkine import elementary


def _inv(m: sp.Matrix) -> sp.Matrix:
    """Inverse of a rigid homogeneous transform: [Rᵀ, −Rᵀ t]."""
    k = m.shape[0] - 1
    r, t = m[:k, :k], m[:k, k]
    out = sp.eye(k + 1)
    out[:k, :k] = r.T
    out[:k, k] = -r.T * t
    return out


def _prod(ms: list[sp.Matrix], size: int) -> sp.Matrix:
    out = sp.eye(size)
    for m in ms:
        out = out * m
    return out


@dataclass
class _Chain:
    """``C0 J1 C1 … Jn Cn`` with numeric constants substituted."""

    consts: list[sp.Matrix]  # n + 1 constant homogeneous matrices
    joints: list[ET]  # n joint elements
    mats: list[sp.Matrix]  # their matrices (in q symbols)
    planar: bool

    @property
    def size(self) -> int:
        return 3 if self.planar else 4


def _split(robot: Robot) -> _Chain:
    size = 3 if robot.planar else 4
    consts, joints, mats = [sp.eye(size)], [], []
    for e in robot.chain:
        m = elementary(e, robot.planar, robot.parameters)
        if e.is_joint:
            joints.append(e)
            mats.append(m)
            consts.append(sp.eye(size))
        else:
            consts[-1] = consts[-1] * m
    return _Chain(consts, joints, mats, robot.planar)


def _axis_vec(axis: str, dim: int) -> sp.Matrix:
    v = sp.zeros(dim, 1)
    v["xyz".index(axis), 0] = 1
    return v


def _perp(axis: str) -> tuple[int, int]:
    a = "xyz".index(axis)
    return (a + 1) % 3, (a + 2) % 3


def _rot(e: ET) -> sp.Matrix:
    return elementary(e, False)[:3, :3]


def _target(robot: Robot, kind: str) -> tuple[list[sp.Symbol], sp.Matrix]:
    """Target symbols and the target as a homogeneous matrix (points: translation only)."""
    planar = robot.planar
    if kind in ("T16", "T9"):
        n = 3 if planar else 4
        names = [[f"r{r + 1}{c + 1}" if c < n - 1 else "pxyz"[r + 1] for c in range(n)]
                 for r in range(n - 1)]
        syms = []
        m = sp.eye(n)
        for r in range(n - 1):
            for c in range(n):
                nm = names[r][c] if c < n - 1 else f"p{'xyz'[r]}"
                s = sp.Symbol(nm, real=True)
                m[r, c] = s
        # the last row (0 … 0 1) is part of the input array but not read
        syms = [m[r, c] if r < n - 1 else sp.Symbol(f"unused{r}{c}", real=True)
                for r in range(n) for c in range(n)]
        return syms, m
    dim = 2 if planar else 3
    syms = [sp.Symbol(f"p{'xyz'[i]}", real=True) for i in range(dim)]
    m = sp.eye(dim + 1)
    for i in range(dim):
        m[i, dim] = syms[i]
    return syms, m


def _axes_parallel(robot: Robot) -> bool:
    """Are all joint axes parallel (checked at q = 0 and at a random q)?"""
    chain = _split(robot)
    for q in ({joint_symbol(j): 0 for j in range(robot.n)},
              {joint_symbol(j): 0.3 + 0.7 * j for j in range(robot.n)}):
        m = chain.consts[0]
        dirs = []
        for k, e in enumerate(chain.joints):
            dirs.append(np.array((m[:3, :3] * _axis_vec(e.axis, 3)).subs(q), dtype=float))
            m = m * chain.mats[k].subs(q) * chain.consts[k + 1]
        if any(np.linalg.norm(np.cross(d.ravel(), dirs[0].ravel())) > 1e-12 for d in dirs):
            return False
    return True
