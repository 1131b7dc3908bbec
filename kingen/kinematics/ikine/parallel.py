"""Three-parallel-axes class (UR family): 6R arms whose axes 2, 3, 4 are parallel and whose
axes 5 and 6 meet (Hawkins 2013, ur_kinematics), recognised from the chain's geometry.

Frames: F1 = C0 J1 C1 is the frame in which joint 2 turns, about its own coordinate
axis a, the common direction n of axes 2–4. P = J2 C2 J3 C3 J4 is a planar motion,
``P = R_a(ψ) P0`` in rotation with ψ = s2 q2 + s3 q3 + s4 q4 (s_k = ±1, the sense of
axis k along n) and P0 = P(q = 0); it keeps every a-component up to a constant.

- q1: the common point p5 of axes 5 and 6 is fixed in the end frame, so known from the
  target; in F1 its a-component is a constant: ``A cos q1 + B sin q1 + C = 0``, two
  branches (shoulder).
- ψ, q5, q6: ``F1ᵀ R = R_a(ψ) D4 R5(q5) D5 R6(q6) D6``, a wrist about (n, axis 5,
  axis 6) solved as the spherical wrist is, in the order that stays exact at the wrist
  singularity: ψ from the direction of axis 6 (branch σ = sign sin(q5 − φ0)), then q5
  and q6 by atan2. At the singularity (axis 6 parallel to n) ψ and q6 are one rotation
  and ψ is free: it is chosen (`residue_or`) so that the planar 2R below stays reachable.
  Only σ = +1 is solved: σ = −1 is its wrist flip (ψ + π, 2φ0 − q5, q6 + Δ), the same
  rotation (Δ found and checked numerically), so the wrist's atan2 calls are halved.
- q2, q3: the point on axis 4 is p5 less the fixed offset R_a(ψ) P0 y; the planar 2R
  problem is solved by the position search (q3 by acos, the elbow branch; q2 by atan2).
- q4 = s4 (ψ − s2 q2 − s3 q3).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import sympy as sp

from ...model.values import ET, Robot, joint_symbol
from ..guards import residue_or, wrap_angle
from .chain import _axis_vec, _Chain, _inv, _perp, _prod
from .forms import _linear_cs, _revolute_candidates, _Samples
from .position import _solve_position
from .solution import FREE_SYMBOLS, QFREE_PAIR, IKError, Step

CLASS = "three parallel axes"
# |sin q5|² below this is the wrist singularity: there a wrong ψ costs an orientation
# error below 2 |sin q5| ≈ 2e-11, within the check's 1e-10
SINGULAR_TOL = 1e-22
GEOMETRY_TOL = 1e-9  # m, rad: axes "meet" / "are parallel" within this (exact after snapping)
FREE_PROBE = 0.7  # rad: the value of a locked joint at which its chain's axes are read
# every free-joint symbol at the probe (two free joints: 0.7 and 0.3, rad or m, so that a
# pair of locked joints is not read at a coincidence of equal values)
PROBES = {s: FREE_PROBE for s in FREE_SYMBOLS} | {QFREE_PAIR[1]: 0.3}


Line = tuple[np.ndarray, np.ndarray]


def _lines(chain: _Chain) -> list[Line]:
    """(point, unit direction) of every joint axis at q = 0, in the chain's base frame
    (the model's base transform left out: it moves all axes alike)."""
    m = chain.consts[0]
    out = []
    for k, e in enumerate(chain.joints):
        # a locked chain (free-joint class): its constants hold qfree; the geometry is
        # read at a generic value of it (the derived solver is checked at sampled ones)
        f = np.array(m.xreplace(PROBES).evalf(), dtype=float)
        out.append((f[:3, 3], f[:3, "xyz".index(e.axis)]))
        m = m * chain.mats[k].subs(joint_symbol(k), 0) * chain.consts[k + 1]
    return out


def _approach(l1: Line, l2: Line) -> float:
    """Closest approach of two lines (point, unit direction)."""
    (p1, d1), (p2, d2) = l1, l2
    c = np.cross(d1, d2)
    if np.linalg.norm(c) < GEOMETRY_TOL:
        return float(np.linalg.norm(np.cross(p2 - p1, d1)))
    return float(abs(np.dot(p2 - p1, c)) / np.linalg.norm(c))


def _angle(l1: Line, l2: Line) -> float:
    """Angle between two axes' lines (0 for parallel or anti-parallel)."""
    return float(np.arcsin(min(1.0, np.linalg.norm(np.cross(l1[1], l2[1])))))


def _axes(number: Callable[[int], int], *axes: int) -> list[int]:
    """The labels of chain axes (0-based), in increasing order."""
    return sorted(number(k) for k in axes)


def _one(k: int) -> int:
    return k + 1


def wrist_failure(chain: _Chain, number: Callable[[int], int] = _one) -> str:
    """Why axes 4, 5, 6 have no common point, with the largest closest approach (`number`:
    the label of a chain axis, for an inverted chain)."""
    lines = _lines(chain)
    d, i, j = max((_approach(lines[i], lines[j]), i, j) for i, j in ((3, 4), (4, 5), (3, 5)))
    a, b, c = _axes(number, 3, 4, 5)
    if d <= GEOMETRY_TOL:  # pairwise meeting, but not in one point (or two are parallel)
        return f"axes {a}, {b}, {c} do not meet in one point"
    i, j = _axes(number, i, j)
    return f"axes {a}, {b}, {c} do not meet in one point: closest approach {d:.4g} m between " \
           f"{i} and {j}"


def failure(structure: str, chain: _Chain, number: Callable[[int], int] = _one) -> str | None:
    """None if the chain is in the class, else which geometric condition fails (axes at
    q = 0: directions parallel within GEOMETRY_TOL rad, lines meeting within GEOMETRY_TOL m;
    `number`: the label of a chain axis, for an inverted chain)."""
    if structure != "RRRRRR":
        return "not a 6R arm: no three-parallel-axes closed form"
    lines = _lines(chain)
    a, b, c = _axes(number, 1, 2, 3)
    ang, k = max((_angle(lines[k], lines[k + 1]), k) for k in (1, 2))
    if ang > GEOMETRY_TOL:
        i, j = _axes(number, k, k + 1)
        return f"axes {a}, {b}, {c} are not parallel: {math.degrees(ang):.4g}° between {i} and {j}"
    if _angle(lines[0], lines[1]) <= GEOMETRY_TOL:
        lo, *_, hi = _axes(number, 0, 1, 2, 3)
        return f"axes {lo}–{hi} are all parallel: the arm cannot reach out of their plane"
    if _angle(lines[4], lines[5]) <= GEOMETRY_TOL or _approach(lines[4], lines[5]) > GEOMETRY_TOL:
        i, j = _axes(number, 4, 5)
        return (f"axes {a}, {b}, {c} are parallel but axes {i} and {j} do not meet: closest "
                f"approach {_approach(lines[4], lines[5]):.4g} m")
    if _angle(lines[1], lines[4]) <= GEOMETRY_TOL:
        return f"axes {a}, {b}, {c} and {number(4)} are parallel"
    return None


def _number(x) -> sp.Expr:
    """A constant as a sympy number, integers exact (so that ±1 and 0 fold away)."""
    x = float(x)
    return sp.Integer(round(x)) if abs(x - round(x)) < 1e-15 else sp.Float(x)


def _angle_number(x: float) -> sp.Expr:
    """An angle as a sympy number, multiples of π/2 exact."""
    m = float(x) / (math.pi / 2)
    return sp.Integer(round(m)) * sp.pi / 2 if abs(m - round(m)) < 1e-12 else sp.Float(x)


def _rot_cs(axis: str, c: sp.Expr, s: sp.Expr) -> sp.Matrix:
    """Rotation about a coordinate axis (right-handed) by the angle of cosine c, sine s."""
    i = "xyz".index(axis)
    j, k = (i + 1) % 3, (i + 2) % 3
    m = sp.eye(3)
    m[j, j], m[j, k], m[k, j], m[k, k] = c, -s, s, c
    return m


def _rot_a(axis: str, angle: sp.Expr) -> sp.Matrix:
    """Rotation by `angle` about a coordinate axis (right-handed)."""
    return _rot_cs(axis, sp.cos(angle), sp.sin(angle))


def _flip_delta(a: str, D4: sp.Matrix, R5: sp.Matrix, D5: sp.Matrix, j6: ET,
                R6: sp.Matrix, q5: sp.Symbol, q6: sp.Symbol, phi0: float) -> float:
    """Δ with R_a(ψ + π) D4 R5(2φ0 − q5) D5 R6(q6 + Δ) = R_a(ψ) D4 R5(q5) D5 R6(q6) for
    all ψ, q5, q6 (the wrist flip): R6(Δ) = (R_a(π) D4 R5(2φ0 − q5) D5)ᵀ D4 R5(q5) D5,
    checked at two values of q5."""
    i6, k6 = _perp(j6.axis)
    sgn = -1 if j6.flip else 1
    out = []
    for x in (0.3, 1.7):
        M = ((_rot_a(a, sp.pi) * D4 * R5.subs(q5, 2 * phi0 - x) * D5).T
             * D4 * R5.subs(q5, x) * D5)
        M = np.array(M.evalf(), dtype=float)
        d = math.atan2(sgn * M[k6, i6], M[i6, i6])
        err = np.abs(np.array(R6.subs(q6, d).evalf(), dtype=float) - M).max()
        out.append((d, err))
    if any(err > 1e-9 for _, err in out) or abs(out[0][0] - out[1][0]) > 1e-9:
        raise IKError("the wrist about axes 2–4, 5, 6 has no flip symmetry")
    return out[0][0]


def _meet_56(chain: _Chain) -> tuple[sp.Matrix, sp.Matrix]:
    """The common point of axes 5 and 6: in the frame after J5 (on its axis) and in the
    end frame. Least squares of μ a5 = t5 + ν R5 a6, exact for exact constants."""
    j5, j6 = chain.joints[4], chain.joints[5]
    C5, C6 = chain.consts[5], chain.consts[6]
    a5, a6 = _axis_vec(j5.axis, 3), _axis_vec(j6.axis, 3)
    M = a5.row_join(-C5[:3, :3] * a6)
    mu, nu = list((M.T * M).inv() * M.T * C5[:3, 3])
    x5 = (mu * a5).col_join(sp.Matrix([1]))
    c6 = (_inv(C6) * (nu * a6).col_join(sp.Matrix([1])))[:3, 0]
    return x5, c6


def _senses(chain: _Chain, a: str, q: list[sp.Symbol]) -> tuple[int, int, int]:
    """The senses of joints 2, 3, 4 about the direction of their common axis `a`."""
    return (_sense(chain.mats[1][:3, :3], a, q[1]),
            _sense(_prod([chain.consts[2], chain.mats[2]], 4)[:3, :3], a, q[2]),
            _sense(_prod([chain.consts[2], chain.consts[3], chain.mats[3]], 4)[:3, :3], a,
                   q[3]))


def _sense(R: sp.Matrix, axis: str, q: sp.Symbol) -> int:
    """s if R(q) = R_a(s q) · R(0) about coordinate axis a (s = ±1), from R(π/2) R(0)ᵀ."""
    i, k = _perp(axis)
    v = float((R.subs(q, sp.pi / 2) * R.subs(q, 0).T)[k, i])
    if abs(abs(v) - 1) > 1e-9:
        raise IKError(f"axis of {q} is not along the parallel axes")
    return 1 if v > 0 else -1


def solve_parallel(chain: _Chain, Tc: sp.Matrix,
                   define: Callable[[str, Sequence[sp.Expr]], sp.Matrix], steps: list[Step],
                   branches: list[str], sigmas: list[sp.Symbol], samples: _Samples,
                   robot: Robot) -> None:
    """Append the steps of the class to `steps`, its branch signs to `sigmas` (Tc: the
    target with base and tool undone; `define` names intermediate expressions)."""
    joints = chain.joints
    a = joints[1].axis
    ia = "xyz".index(a)
    i, k = _perp(a)
    q = [joint_symbol(j) for j in range(6)]
    zero = {s: 0 for s in q}
    x5, c6 = _meet_56(chain)
    y = chain.consts[4] * x5  # p5 in the frame where J4 turns
    P = _prod([chain.mats[1], chain.consts[2], chain.mats[2], chain.consts[3], chain.mats[3]], 4)
    P0 = P.subs(zero)
    RP = P[:3, :3]
    s2, s3, s4 = _senses(chain, a, q)
    psi = sp.Symbol("psi", real=True)
    # P = R_a(ψ) P0: checked at a random joint vector (the derived solver is verified too)
    at = {q[1]: 0.37, q[2]: -1.1, q[3]: 2.3}
    psi_at = s2 * 0.37 + s3 * -1.1 + s4 * 2.3
    err = (RP.subs(at) - _rot_a(a, psi_at) * P0[:3, :3]).evalf()
    if max(abs(float(e)) for e in err) > 1e-9:
        raise IKError("axes 2, 3, 4 are parallel but their rotation is not planar")
    for env in samples.points:
        env[psi] = s2 * env[q[1]] + s3 * env[q[2]] + s4 * env[q[3]]

    # q1: the a-component of p5 in F1 is the constant a-component of P0 y
    p5 = define("w_", (Tc * c6.col_join(sp.Matrix([1])))[:3, 0])
    F1 = _prod([chain.consts[0], chain.mats[0], chain.consts[1]], 4)
    p5_1 = (_inv(F1) * p5.col_join(sp.Matrix([1])))[:3, 0]
    eq = sp.expand(p5_1[ia] - (P0 * y)[ia])
    sigma = sp.Symbol(f"sigma{len(sigmas) + 1}", real=True)
    cands = [c for c in _revolute_candidates([eq], 0, q[0], sigma, samples) if c.branch]
    if not eq.has(q[0]) or not cands:
        raise IKError("q1: the parallel axes' plane does not depend on joint 1")
    best = min(cands, key=lambda c: c.ops)
    sigmas.append(sigma)
    branches.append("shoulder")
    steps.append(Step(q[0], best.expr, 0, len(sigmas) - 1,
                      "a-component of p5 in F1 is constant: " + best.form))

    # ψ, q5, q6 from the rotation
    W = define("R_", list(F1[:3, :3].T * Tc[:3, :3]))
    W = sp.Matrix(3, 3, list(W))
    D4 = P0[:3, :3] * chain.consts[4][:3, :3]
    D5, D6 = chain.consts[5][:3, :3], chain.consts[6][:3, :3]
    j6 = joints[5]
    ec = _axis_vec(j6.axis, 3)
    t = W * D6.T * ec  # axis 6 in F1
    R5 = chain.mats[4][:3, :3]
    v = D4 * R5 * D5 * ec  # the same at ψ = 0, a function of q5
    # v_perp = g sin(q5 − φ0) for a constant g: the branch is the sign of that sine
    lin = [(0, 0, 0) if sp.expand(v[n]) == 0 else _linear_cs(sp.expand(v[n]), q[4])
           for n in (i, k)]
    if any(c is None or abs(float(c[2])) > 1e-12 for c in lin):
        raise IKError("axes 5 and 6 are not perpendicular to each other and to the "
                      "parallel axes: only ±90° twists are supported")
    big = max(lin, key=lambda c: float(c[0] ** 2 + c[1] ** 2))
    phi0 = math.atan2(-float(big[0]), float(big[1]))
    g = [float(c[1]) * math.cos(phi0) - float(c[0]) * math.sin(phi0) for c in lin]
    for (A, B, _), gn in zip(lin, g, strict=True):
        if abs(float(A) + gn * math.sin(phi0)) > 1e-9 or abs(float(B) - gn * math.cos(phi0)) > 1e-9:
            raise IKError("axis 6 does not sweep a plane through the parallel axes' direction")
    g = [_number(x) for x in g]
    sigma = sp.Symbol(f"sigma{len(sigmas) + 1}", real=True)
    sigmas.append(sigma)
    branches.append("wrist")
    b = len(sigmas) - 1
    # The two wrist branches are one flip apart, (ψ, q5, q6) → (ψ + π, 2φ0 − q5, q6 + Δ),
    # the same rotation: σ = +1 is solved (ψ₊, q5₊, q6₊), σ = −1 derived from it, which
    # halves the atan2 calls of the wrist.
    delta = _flip_delta(a, D4, R5, D5, j6, chain.mats[5][:3, :3], q[4], q[5], phi0)
    psi_n, q5_n, q6_n = (sp.Symbol(nm, real=True) for nm in ("psi", "q5_n", "q6_n"))
    flip = (1 - sigma) / 2  # 0 for σ = +1, 1 for σ = −1
    for env in samples.points:  # the σ = +1 values of the true configuration
        sg = 1.0 if math.sin(env[q[4]] - phi0) >= 0 else -1.0
        env[sigma] = sg
        env[psi_n] = env[psi] - (1 - sg) / 2 * math.pi
        env[q5_n] = env[q[4]] if sg > 0 else 2 * phi0 - env[q[4]]
        env[q6_n] = env[q[5]] - (1 - sg) / 2 * delta
    # At the wrist singularity (axis 6 along n, t_perp rounding residue) ψ and q6 are one
    # rotation and ψ is free: choose it so that the offset from axis 4 to p5 points along
    # p5 (σ = +1: the axis-4 point moves in by |Y|, σ = −1: out by |Y|), one of which the
    # planar 2R reaches whenever the target is reachable and |Y| < min(link 2, link 3).
    Y = P0[:3, :3] * y[:3, 0]
    beta = sp.atan2(g[1], g[0]) - sp.atan2(Y[k], Y[i])
    u5 = define("u_", [p5_1[i], p5_1[k]])
    cb, sb = _number(sp.cos(beta)), _number(sp.sin(beta))
    r2 = t[i] ** 2 + t[k] ** 2
    ti = residue_or(r2, SINGULAR_TOL, t[i], cb * u5[0] - sb * u5[1])
    tk = residue_or(r2, SINGULAR_TOL, t[k], sb * u5[0] + cb * u5[1])
    steps.append(Step(psi_n, sp.atan2(tk, ti) - sp.atan2(g[1], g[0]), None, None,
                      "ψ₊ = s2 q2 + s3 q3 + s4 q4 (σ = +1) from the direction of axis 6; "
                      "σ = sign sin(q5 − φ0)", angle=True))
    u = _rot_a(a, psi_n).T * t
    eqs = [sp.expand(u[n] - v[n]) for n in range(3)]
    cands = [c for c in _revolute_candidates(eqs, 4, q[4], sigma) if c.score == 0]
    if not cands:
        raise IKError("three parallel axes: cannot isolate q5")
    best = min(cands, key=lambda c: c.ops)
    steps.append(Step(q5_n, best.expr, None, None, best.form + " (σ = +1)", angle=True))
    W6 = (_rot_a(a, psi_n) * D4 * R5.subs(q[4], q5_n) * D5).T * W * D6.T
    i6, k6 = _perp(j6.axis)
    sgn = -1 if j6.flip else 1
    steps.append(Step(q6_n, sp.atan2(sgn * W6[k6, i6], W6[i6, i6]), None, None,
                      "atan2 of the remaining rotation (σ = +1)"))
    steps.append(Step(q[4], sigma * q5_n + (1 - sigma) * _angle_number(phi0), 4, b,
                      "q5₊, or its flip 2φ0 − q5₊"))
    steps.append(Step(q[5], q6_n + flip * _angle_number(delta), 5, None, "q6₊, or q6₊ + Δ"))

    # q2, q3: the point on axis 4 (origin of J4's frame) in F1, a planar 2R problem;
    # ψ = ψ₊ + π for σ = −1, i.e. (cos ψ, sin ψ) = σ (cos ψ₊, sin ψ₊)
    rot = _rot_cs(a, sigma * sp.cos(psi_n), sigma * sp.sin(psi_n))
    off = rot * (P0[:3, :3] * y[:3, 0])
    w4 = [0, 0, 0]
    w4[i], w4[k] = u5[0] - off[i], u5[1] - off[k]
    w4[ia] = P0[ia, 3]  # a constant (J2 keeps it): not recomputed from the target
    w4 = define("v_", w4)
    sub = _Chain([sp.eye(4), chain.consts[2], chain.consts[3]], joints[1:3], chain.mats[1:3],
                 False)
    _solve_position(robot, sub, 2, sp.zeros(3, 1), w4, steps, branches, sigmas, samples,
                    first=1)
    # q4 from ψ; q3 wrapped first so that the sum stays within wrap_angle's (−3π, 3π]
    from_sum = s4 * (wrap_angle(psi_n + flip * sp.pi) - s2 * q[1] - s3 * wrap_angle(q[2]))
    steps.append(Step(q[3], from_sum, 3, None, "q4 = s4 (ψ − s2 q2 − s3 q3)"))

