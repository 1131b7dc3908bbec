"""Spherical-wrist class: the wrist centre from the target (Pieper), joints 1–3 solve its
position, joints 4–6 the remaining rotation."""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ...model import sampling
from ...model.values import ET, joint_symbol
from ..numeric import pose_function
from .chain import _axis_vec, _Chain, _inv, _perp, _rot
from .forms import _revolute_candidates
from .solution import FREE_SYMBOLS, IKError, Solution, Step, numeric_solver, sigma_bits, target_of


def _solve_wrist(chain: _Chain, Rw: sp.Matrix, steps: list[Step], branches: list[str],
                 sigmas: list[sp.Symbol]) -> None:
    """q4, q5, q6 from Rw = R_a(q4) D4 R_b(q5) D5 R_c(q6) D6 (rotations)."""
    j4, j5, j6 = chain.joints[3:6]
    D4, D5, D6 = (chain.consts[k][:3, :3] for k in (4, 5, 6))
    q4, q5, q6 = (joint_symbol(k) for k in (3, 4, 5))
    ec = _axis_vec(j6.axis, 3)
    t = Rw * D6.T * ec
    v = D4 * _rot(j5) * D5 * ec
    i, k = _perp(j4.axis)
    kvec = [sp.simplify(v[i] / sp.sin(q5)), sp.simplify(v[k] / sp.sin(q5))]
    if any(x.has(q5) for x in kvec) or all(x == 0 for x in kvec):
        raise IKError("joints 4–6 form a wrist whose axes are not mutually perpendicular; "
                      "only ±90° wrist twists are supported")
    sigma = sp.Symbol(f"sigma{len(sigmas) + 1}", real=True)
    sigmas.append(sigma)
    branches.append("wrist")
    b = len(sigmas) - 1
    offset = sp.atan2(sigma * kvec[1], sigma * kvec[0])
    # R_a(±q4) v = t: q4 = ±(atan2(t_k, t_i) − offset); a flipped joint 4 (every joint of
    # an inverted chain whose arm has none) as atan2(−t_k, t_i) + offset, the same in IEEE
    # arithmetic (−(+0) is −0), so that its sine and cosine stay algebraic
    direction = sp.atan2(-t[k], t[i]) + offset if j4.flip else sp.atan2(t[k], t[i]) - offset
    steps.append(Step(q4, direction, 3, b, "direction of the last axis; σ = sign(sin q5)"))
    u = _rot(ET(j4.kind, joint=3, flip=j4.flip)).T * t
    eqs = [sp.expand(u[n] - v[n]) for n in range(3)]
    cands = [c for c in _revolute_candidates(eqs, 4, q5, sigma) if c.score == 0]
    if not cands:
        raise IKError("wrist: cannot isolate q5")
    best = min(cands, key=lambda c: c.ops)
    steps.append(Step(q5, best.expr, 4, None, best.form))
    W = (_rot(ET(j4.kind, joint=3, flip=j4.flip)) * D4 * _rot(j5) * D5).T * Rw * D6.T
    i6, k6 = _perp(j6.axis)
    sgn = -1 if j6.flip else 1
    steps.append(Step(q6, sp.atan2(sgn * W[k6, i6], W[i6, i6]), 5, None,
                      "atan2 of the remaining rotation"))


def _wrist_centre(chain: _Chain) -> tuple[sp.Matrix, sp.Matrix]:
    """The common point of axes 4–6: in frame F3 (before J4) and in the end frame."""
    j4, j5, j6 = chain.joints[3:6]
    if not (j4.is_rotation and j5.is_rotation and j6.is_rotation):
        raise IKError("joints 4–6 are not all revolute: no spherical wrist")
    C4, C5, C6 = chain.consts[4], chain.consts[5], chain.consts[6]
    lam, mu, nu = sp.symbols("lam mu nu", real=True)
    a4, a5, a6 = (_axis_vec(e.axis, 3) for e in (j4, j5, j6))
    R4, t4, R5, t5 = C4[:3, :3], C4[:3, 3], C5[:3, :3], C5[:3, 3]
    eqs = list(R4.T * (lam * a4 - t4) - mu * a5) + list(R5.T * (mu * a5 - t5) - nu * a6)
    if any(e.has(*FREE_SYMBOLS) for e in eqs):  # a locked chain (`free`) locked inside the wrist
        raise IKError("joints 4–6 are separated by the locked joint: no fixed spherical "
                      "wrist")
    sol = sp.solve(eqs, [lam, mu, nu], dict=True)
    if sol and all(sol[0].get(x, x).is_number for x in (lam, mu, nu)):
        s = sol[0]
    else:
        # Float constants (an offset of 0.4 rad, a tool's rpy) leave the six equations
        # inconsistent by rounding: least squares, accepted if the residual is rounding
        A, b = sp.linear_eq_to_matrix(eqs, [lam, mu, nu])
        N = A.T * A
        if abs(float(N.det())) < 1e-12:
            raise IKError("joints 4–6 axes do not intersect in one point: no spherical wrist")
        x = N.inv() * A.T * b
        if max(abs(float(e)) for e in A * x - b) > 1e-9:
            raise IKError("joints 4–6 axes do not intersect in one point: no spherical wrist")
        s = dict(zip((lam, mu, nu), x, strict=True))
    c = lam * a4
    c = c.subs(s)
    c6 = (_inv(C6) * (nu * a6).subs(s).col_join(sp.Matrix([1])))[:3, 0]
    return c, c6


# the class of a spherical wrist at the base, found by chain inversion (`inverted`)
INVERTED = "spherical wrist (axes 1–3 meet, chain inverted)"


# the classes of axes 3–5 meeting (`mid`) and, by inversion, axes 2–4: their joints 3–5
# (2–4) are solved as a spherical wrist is
MID = "three axes meeting (axes 3–5 meet in a point)"
MID_INVERTED = "three axes meeting (axes 2–4 meet in a point, chain inverted)"


def wrist_joints(sol: Solution) -> tuple[int, int, int] | None:
    """The joints (a, b, c) of the spherical wrist, in the order of its chain: 3, 4, 5, or
    for the inverted class 2, 1, 0 (the inverted chain's joints 4, 5, 6); 2, 3, 4 for axes
    3–5 meeting (3, 2, 1 inverted); None otherwise."""
    return {"spherical wrist": (3, 4, 5), INVERTED: (2, 1, 0), MID: (2, 3, 4),
            MID_INVERTED: (3, 2, 1)}.get(sol.cls)


def flip_branch(sol: Solution, count: int = 16, seed: int = 23) -> int | None:
    """The σ index of the wrist if its two branches are related by the wrist flip
    (q_a + π, −q_b, q_c + π; `wrist_joints`) for this arm — checked numerically on
    reachable targets — so the generated code computes one and derives the other; else
    None."""
    abc = wrist_joints(sol)
    name = "base wrist" if sol.cls in (INVERTED, MID_INVERTED) else "wrist"
    if abc is None or name not in sol.branches:
        return None
    ja, jb, jc = abc
    w = sol.branches.index(name)
    robot = sol.robot
    Q = sampling.uniform(robot, count, seed)
    solve = numeric_solver(sol)
    for T in pose_function(robot)(Q):
        S = solve(target_of(sol, T))
        rows = {sigma_bits(sol, c): S[c] for c in range(sol.nsol)}
        for bits, row in rows.items():
            if bits >> w & 1 or np.isnan(row).any():
                continue
            other = rows[bits | 1 << w]
            want = np.array([row[ja] + math.pi, -row[jb], row[jc] + math.pi])
            d = (other[[ja, jb, jc]] - want + math.pi) % (2 * math.pi) - math.pi
            if not np.all(np.abs(d) < 1e-9):
                return None
    return w
