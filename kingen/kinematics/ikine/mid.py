"""Three axes meeting in the middle: 6R arms whose axes 3, 4 and 5 meet in one point P (axes
2, 3, 4 by chain inversion, `inverted`).

Frames: the chain ``C0 J1 C1 J2 C2 J3 … J6 C6`` (base and tool undone on the target Tc).
P is fixed on axis 3 (p2 in the frame where J3 turns) and on axis 5 (u in the frame where
J6 turns), so with M = C0⁻¹ Tc C6⁻¹, known from the target,

    J1(q1) g(q2) = P1(q6),   g(q2) = C1 J2(q2) C2 p2,   P1(q6) = M J6(q6)⁻¹ u.

P1(q6) runs on a circle about axis 6 as q6 turns. The invariants of J1 (the component
along axis 1, z, and the squared distance from its origin, w) eliminate q1; both are
linear in (cos q2, sin q2) on the arm side and in (cos q6, sin q6) on the target side:
``(z, w)(q6) = v0 + N (cos q2, sin q2)`` with N a constant 2×2 matrix, regular when axes 1
and 2 are skew. So ``e(q6) = N⁻¹ ((z, w)(q6) − v0) = e0 + E1 cos q6 + E2 sin q6`` must be
a unit vector, and it is (cos q2, sin q2):

    |e(q6)|² = 1,

a trigonometric quadratic in q6, a quartic in t = tan((q6 − φ)/2). The quartic is in
q6, not q2, on purpose: where axes 1 and 6 meet or are parallel at runtime (at q = 0 of
many arms) the q6-ellipse (z, w)(q6) degenerates to a segment traced twice, which in q6
keeps simple roots (two q6, mirror images, for each point), while an equation in q2
would get double roots there (1e-8 instead of 1e-16). φ ∈ {0, π/2, −π/2} is chosen at
runtime so that the quartic's leading coefficient |e(φ + π)|² − 1 is the largest of the
three: no root near t = ∞ (q6 = φ + π), the degree never drops. Its roots (`poly4_root`,
bounded work) give q6 (two branch signs select the k-th root), e gives q2 by atan2,
(J1 g = P1) q1 by atan2, and the rotation left, ``J3 D3 J4 D4 J5 D5``, q3, q4, q5 as a
spherical wrist (`wrist._solve_wrist`, branch: the sign of sin q4). Up to 4 × 2 = 8
solutions.

Axes 1 and 2 meeting or parallel (N of rank one): a combination ℓ of z and w does not
depend on q2 (the distance from their meeting point, or the height along them), so
ℓ·((z, w)(q6) − v0) = 0 gives q6 by atan2 ± acos, the other row q2 the same way (2 × 2 × 2
solutions); q6's branches are then reachable independently (`Solution.independent`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import sympy as sp

from ...model.values import ET, joint_symbol
from ..guards import clamp_unit, div_or, poly4_crit, poly4_root, residue_or
from .chain import _Chain, _inv, _perp, _prod
from .forms import CLAMP, _linear_cs
from .parallel import GEOMETRY_TOL, _approach, _axes, _lines, _one
from .solution import IKError, Step
from .wrist import MID, MID_INVERTED, _solve_wrist, _wrist_centre

CLASS = MID
INVERTED = MID_INVERTED
# the branches: two bits of the index of the quartic's root (ascending), and the wrist
BRANCHES = ("root bit 0", "root bit 1", "wrist")
# |det N| relative to its scale at most this: axes 1 and 2 meet or are parallel (rank one)
SKEW_TOL = 1e-6


def _shifted(chain: _Chain) -> _Chain:
    """A chain whose joints 4–6 are this chain's joints 3–5 (renumbered 3, 4, 5) and whose
    constants 4–6 are C3, C4, C5: for the spherical-wrist helpers."""
    js = [ET(e.kind, joint=e.joint + 1, flip=e.flip) for e in chain.joints[2:5]]
    eye = sp.eye(4)
    return _Chain([eye, eye, eye, eye, chain.consts[3], chain.consts[4], chain.consts[5]],
                  [chain.joints[0]] * 3 + js, [eye] * 3 + [None] * 3, False)


def failure(structure: str, chain: _Chain, number: Callable[[int], int] = _one) -> str | None:
    """None if the chain is in the class, else which geometric condition fails (axes at
    q = 0; `number`: the label of a chain axis, for an inverted chain)."""
    if structure != "RRRRRR":
        return "not a 6R arm: no closed form for axes 3, 4, 5 meeting"
    lines = _lines(chain)
    a, b, c = _axes(number, 2, 3, 4)
    d, i, j = max((_approach(lines[i], lines[j]), i, j) for i, j in ((2, 3), (3, 4), (2, 4)))
    if d > GEOMETRY_TOL:
        i, j = _axes(number, i, j)
        return (f"axes {a}, {b}, {c} do not meet in one point: closest approach {d:.4g} m "
                f"between {i} and {j}")
    try:
        _wrist_centre(_shifted(chain))
    except IKError:
        return f"axes {a}, {b}, {c} do not meet in one point"
    return None


def _cs_parts(expr: sp.Expr, q: sp.Symbol) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """expr = A cos q + B sin q + C: (A, B, C) (raises IKError if not of that form)."""
    e = sp.expand(expr)
    if not e.has(q):
        return sp.S.Zero, sp.S.Zero, e
    got = _linear_cs(e, q)
    if got is None:
        raise IKError(f"axes 3–5 meet: an invariant is not linear in cos {q}, sin {q}")
    return got


def solve_mid(chain: _Chain, Tc: sp.Matrix, steps: list[Step], branches: list[str],
              sigmas: list[sp.Symbol]) -> tuple[int, ...]:
    """Append the steps of the class to `steps`, its branch signs to `sigmas` (Tc: the
    target with base and tool undone); returns the σ indices whose branches are
    reachable independently (`Solution.independent`)."""
    q = [joint_symbol(j) for j in range(6)]
    j1 = chain.joints[0]
    p2, u = _wrist_centre(_shifted(chain))  # P on axis 3 (before J3), on axis 5 (before J6)

    def define(name: str, e: sp.Expr) -> sp.Expr:
        e = sp.expand(e)
        if e.is_number or e.is_Symbol:
            return e
        sym = sp.Symbol(name, real=True)
        steps.append(Step(sym, e))
        return sym

    def vec(name: str, v) -> list[sp.Expr]:
        return [define(f"{name}{n}", x) for n, x in enumerate(v)]

    a1 = "xyz".index(j1.axis)
    # the arm side: (z, w) of g(q2) = v0 + N (cos q2, sin q2)
    g = (chain.consts[1] * chain.mats[1] * chain.consts[2] * p2.col_join(sp.Matrix([1])))[:3, 0]
    gz = _cs_parts(g[a1], q[1])
    gw = _cs_parts(sum(x**2 for x in g), q[1])
    N = sp.Matrix([[gz[0], gz[1]], [gw[0], gw[1]]])
    Nf = np.array(N.evalf(), dtype=float)
    if np.abs(Nf).max() <= SKEW_TOL:
        raise IKError("axes 3–5 meet but joint 2 does not move their common point in "
                      "joint 1's invariants: not covered")
    skew = abs(np.linalg.det(Nf)) > SKEW_TOL * max(1.0, np.abs(Nf).max()) ** 2
    # the target side: P1(q6) = m + RM R6(q6)ᵀ u, linear in (cos q6, sin q6)
    M = _inv(chain.consts[0]) * Tc * _inv(chain.consts[6])
    m = vec("m_", M[:3, 3])
    R6 = chain.mats[5][:3, :3]
    c6s, s6s = sp.Symbol("q6_c", real=True), sp.Symbol("q6_s", real=True)
    c, s = sp.Dummy("c"), sp.Dummy("s")
    # the coefficients of cos q6, sin q6 in RM R6ᵀ u, each a linear form in the target
    rv = [sp.expand((M[:3, :3] * (R6.T * u))[n].subs({sp.cos(q[5]): c, sp.sin(q[5]): s}))
          for n in range(3)]
    k0 = vec("k0_", [x.subs({c: 0, s: 0}) for x in rv])
    kc = vec("kc_", [x.coeff(c) for x in rv])
    ks = vec("ks_", [x.coeff(s) for x in rv])
    uu = float(sum(x**2 for x in u))
    mm = define("mm_", sum(x**2 for x in m))
    # z, w as (constant, cos q6, sin q6) parts; w = |m|² + |u|² + 2 m·(RM R6ᵀ u)
    zc = (m[a1] + k0[a1], kc[a1], ks[a1])
    wc = (mm + uu + 2 * sum(m[n] * k0[n] for n in range(3)),
          2 * sum(m[n] * kc[n] for n in range(3)), 2 * sum(m[n] * ks[n] for n in range(3)))
    v0 = (gz[2], gw[2])
    if skew:
        c2s, s2s = _quartic(Nf, zc, wc, v0, c6s, s6s, define, vec, steps, branches, sigmas)
        independent: tuple[int, ...] = ()  # (roots ascending: a missing one is the last)
    else:
        independent = (len(sigmas),)  # q6's branch: q2 may be reachable on one only
        c2s, s2s = _coplanar(Nf, zc, wc, v0, c6s, s6s, define, steps, branches, sigmas)
    trig = {sp.cos(q[5]): c6s, sp.sin(q[5]): s6s, sp.cos(q[1]): c2s, sp.sin(q[1]): s2s}
    # q1: J1(q1) g = P1, a rotation about axis 1
    P1 = vec("P1_", [m[n] + k0[n] + kc[n] * c6s + ks[n] * s6s for n in range(3)])
    gv = vec("g_", [sp.expand(x).xreplace(trig) for x in g])
    i, k = _perp(j1.axis)
    sgn = -1 if j1.flip else 1
    y1 = define("q1_y", sgn * (gv[i] * P1[k] - gv[k] * P1[i]))
    x1 = define("q1_x", gv[i] * P1[i] + gv[k] * P1[k])
    # cos q1, sin q1 from (x, y) (the direction of a zero vector, P on axis 1: q1 = 0),
    # and q1 from them, so that the two agree to the last bit
    r1 = define("q1_r", sp.sqrt(x1**2 + y1**2))
    c1s, s1s = define("q1_c", div_or(x1, r1, sp.S.One)), define("q1_s", div_or(y1, r1, sp.S.Zero))
    steps.append(Step(q[0], sp.atan2(s1s, c1s), 0, None,
                      "J1(q1) g(q2) = P1(q6): a rotation about axis 1"))
    trig |= {sp.cos(q[0]): c1s, sp.sin(q[0]): s1s}
    # the rotation left: (C0 J1 C1 J2 C2)ᵀ Tc (J6 C6)ᵀ = J3 D3 J4 D4 J5 D5
    F = _prod([chain.consts[0], chain.mats[0], chain.consts[1], chain.mats[1], chain.consts[2]],
              4)
    W = F[:3, :3].T * Tc[:3, :3] * chain.consts[6][:3, :3].T * R6.T
    Rw = sp.Matrix(3, 3, vec("R_", [sp.expand(x).xreplace(trig) for x in W]))
    wsteps: list[Step] = []
    _solve_wrist(_shifted(chain), Rw, wsteps, branches, sigmas)
    back = {joint_symbol(j + 1): joint_symbol(j) for j in (2, 3, 4)}
    for st in wsteps:
        steps.append(Step(st.symbol.xreplace(back), st.expr.xreplace(back),
                          None if st.joint is None else st.joint - 1, st.branch, st.form))
    return independent


def _quartic(Nf, zc, wc, v0, c6s, s6s, define, vec, steps, branches, sigmas):
    """Axes 1 and 2 skew: q6 from the quartic |e(q6)|² = 1, q2 from e; returns the symbols
    of cos q2, sin q2."""
    q = [joint_symbol(j) for j in range(6)]
    Ninv = sp.Matrix(np.linalg.inv(Nf).tolist()).applyfunc(sp.Float)
    e0 = vec("e0_", [Ninv[r, 0] * (zc[0] - v0[0]) + Ninv[r, 1] * (wc[0] - v0[1]) for r in (0, 1)])
    E1 = vec("e1_", [Ninv[r, 0] * zc[1] + Ninv[r, 1] * wc[1] for r in (0, 1)])
    E2 = vec("e2_", [Ninv[r, 0] * zc[2] + Ninv[r, 1] * wc[2] for r in (0, 1)])
    # φ: the leading coefficient |e(φ + π)|² − 1 largest of φ = 0, π/2, −π/2
    lead = [define(f"lead{n}", sum((e0[r] - sg * E[r])**2 for r in (0, 1)) - 1)
            for n, (sg, E) in enumerate(((1, E1), (1, E2), (-1, E2)))]
    # (conditionals of a difference, not of a boolean: the code's common subexpressions
    # stay numbers) φ = 0 unless |lead1| or |lead2| is larger; then π/2 unless |lead2| is
    other = define("lead_d", sp.Max(sp.Abs(lead[1]), sp.Abs(lead[2])) - sp.Abs(lead[0]))
    cphi = define("cphi", residue_or(other, sp.S.Zero, sp.S.Zero, sp.S.One))
    sphi = define("sphi", residue_or(other, sp.S.Zero,
                                     residue_or(sp.Abs(lead[2]) - sp.Abs(lead[1]), sp.S.Zero,
                                                sp.S.NegativeOne, sp.S.One), sp.S.Zero))
    F1 = vec("f1_", [E1[r] * cphi + E2[r] * sphi for r in (0, 1)])
    F2 = vec("f2_", [E2[r] * cphi - E1[r] * sphi for r in (0, 1)])
    A = vec("qa_", [e0[r] - F1[r] for r in (0, 1)])
    B = vec("qb_", [2 * F2[r] for r in (0, 1)])
    C = vec("qc_", [e0[r] + F1[r] for r in (0, 1)])

    def dot(x, y):
        return x[0] * y[0] + x[1] * y[1]
    coeffs = [define("q6_p4", dot(A, A) - 1), define("q6_p3", 2 * dot(A, B)),
              define("q6_p2", dot(B, B) + 2 * dot(A, C) - 2), define("q6_p1", 2 * dot(B, C)),
              define("q6_p0", dot(C, C) - 1)]
    # monic (NaN if the leading coefficient is 0: |e(φ + π)| = 1 for all three φ), its
    # critical points (shared by the branches), then the k-th root
    mono = [define(f"q6_b{n}", div_or(cf, coeffs[0], sp.nan)) for n, cf in
            zip((3, 2, 1, 0), coeffs[1:], strict=True)]
    crit = [define(f"q6_x{j}", poly4_crit(j, *mono)) for j in range(3)]
    sa, sb = (sp.Symbol(f"sigma{len(sigmas) + n + 1}", real=True) for n in (0, 1))
    sigmas += [sa, sb]
    branches += list(BRANCHES[:2])
    index = (1 - sa) / 2 + (1 - sb)  # root 0 … 3, ascending
    t = sp.Symbol("q6_t", real=True)
    steps.append(Step(t, poly4_root(index, *mono, *crit), None, len(sigmas) - 2,
                      "|e(q6)|² = 1: the k-th root of a quartic in tan((q6 − φ)/2)"))
    den = sp.Symbol("q6_td", real=True)
    steps.append(Step(den, 1 / (1 + t**2)))
    cp, sp_ = (1 - t**2) * den, 2 * t * den
    steps.append(Step(c6s, cphi * cp - sphi * sp_))
    steps.append(Step(s6s, sphi * cp + cphi * sp_))
    steps.append(Step(q[5], sp.atan2(s6s, c6s), 5, len(sigmas) - 1,
                      "q6 = φ + 2 atan t (the root's index: the two σ before)"))
    # q2 from e = (cos q2, sin q2)
    ex = define("q2_ex", e0[0] + E1[0] * c6s + E2[0] * s6s)
    ey = define("q2_ey", e0[1] + E1[1] * c6s + E2[1] * s6s)
    steps.append(Step(q[1], sp.atan2(ey, ex), 1, None, "(cos q2, sin q2) = e(q6)"))
    r2 = define("q2_r", sp.sqrt(ex**2 + ey**2))  # 1 on a solution, up to rounding
    c2s, s2s = define("q2_c", ex / r2), define("q2_s", ey / r2)
    return c2s, s2s


def _cs_of(name: str, A, B, h, sigma, define) -> tuple[sp.Expr, sp.Expr]:
    """cos, sin of θ = atan2(B, A) ± acos(h / √(A² + B²)) (A cos θ + B sin θ = h; the acos
    clamped within CLAMP of ±1, NaN beyond; a zero (A, B): θ = ±acos(h / 1e-300), NaN
    unless h = 0)."""
    r = define(f"{name}_r", sp.sqrt(A**2 + B**2))
    ca = define(f"{name}_ca", clamp_unit(h / (r + 1e-300), sp.Float(CLAMP)))
    # (1 − c)(1 + c), not 1 − c²: exact near c = ±1 (Sterbenz)
    sa = sigma * sp.sqrt(sp.Mul(1 - ca, 1 + ca, evaluate=False))
    cp, sp_ = div_or(A, r, sp.S.One), div_or(B, r, sp.S.Zero)
    return define(f"{name}_c", cp * ca - sp_ * sa), define(f"{name}_s", sp_ * ca + cp * sa)


def _coplanar(Nf, zc, wc, v0, c6s, s6s, define, steps, branches, sigmas):
    """Axes 1 and 2 meet or are parallel: N has rank one, so a combination ℓ of the two
    invariants does not depend on q2 (the distance from the meeting point, or the height
    along the parallel axes): ℓ·((z, w)(q6) − v0) = 0 gives q6 by atan2 ± acos, the other
    row q2 the same way (two branches each). Returns cos q2, sin q2."""
    q = [joint_symbol(j) for j in range(6)]
    U, _, _ = np.linalg.svd(Nf)
    ell, other = U[:, 1], U[:, 0]
    ell, other = (np.where(np.abs(v) < 1e-12, 0.0, v) for v in (ell, other))
    ell, other = ell / np.linalg.norm(ell), other / np.linalg.norm(other)
    H = [define(f"q6_h{n}", float(ell[0]) * (zc[n] - (v0[0] if n == 0 else 0))
                + float(ell[1]) * (wc[n] - (v0[1] if n == 0 else 0))) for n in range(3)]
    s6 = sp.Symbol(f"sigma{len(sigmas) + 1}", real=True)
    sigmas.append(s6)
    branches.append("joint 6")
    c6, s6v = _cs_of("q6_a", H[1], H[2], -H[0], s6, define)
    steps.append(Step(c6s, c6))
    steps.append(Step(s6s, s6v))
    steps.append(Step(q[5], sp.atan2(s6s, c6s), 5, len(sigmas) - 1,
                      "the invariant of joints 1 and 2 together: A cos q6 + B sin q6 = C"))
    a, b = (float(x) for x in other @ Nf)
    h2 = define("q2_h", sum(float(other[r]) * ((zc, wc)[r][0] - v0[r]
                                                + (zc, wc)[r][1] * c6s + (zc, wc)[r][2] * s6s)
                            for r in (0, 1)))
    s2 = sp.Symbol(f"sigma{len(sigmas) + 1}", real=True)
    sigmas.append(s2)
    branches.append("joint 2")
    c2s, s2s = _cs_of("q2_a", sp.Float(a), sp.Float(b), h2, s2, define)
    steps.append(Step(q[1], sp.atan2(s2s, c2s), 1, len(sigmas) - 1,
                      "the other invariant: a cos q2 + b sin q2 = h(q6)"))
    return c2s, s2s
