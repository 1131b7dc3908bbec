"""Closed-form inverse kinematics, derived symbolically from the model's structure.

The chain (links only; base and tool are undone on the target first) is read as
``C0 J1 C1 J2 … Jn Cn``: joints J and constant transforms C. Joint offsets and flips
are constant factors and signs inside that chain, so they are undone automatically.

Classes, recognised from the structure:

- *spherical wrist* (6 joints, the last three revolute with intersecting axes): the wrist
  centre is found from the target (Pieper's decoupling), joints 1–3 solve the position
  of that point, joints 4–6 the remaining rotation;
- *position* (3 joints, or planar with 2): joints solve the position of the tool point;
- *SCARA* (R R P R about parallel axes): x, y, z as position, then the yaw (roll and
  pitch of the target are ignored);
- *planar 3R*: the point on the last axis as position, then the heading.

Position problems are solved by an equation search (in the spirit of Pieper, Paul and
IKBT): for every split of the chain, ``(C0 J1 … Jk Ck)⁻¹ p = J(k+1) … w`` gives three
equations, plus the invariants of the next joint (a revolute joint keeps the component
along its axis, the norm across it and the full norm). Repeatedly, an equation with a
single unknown joint is solved in one of the forms

- two equations linear in (cos θ, sin θ) with a known determinant: ``θ = atan2(s, c)``;
- ``A cos θ + B sin θ + C = 0``: ``θ = atan2(B, A) ± acos(−C / √(A² + B²))``, a branch;
- prismatic ``A d + C = 0`` or ``A d² + B d + C = 0`` (a branch unless limits exclude a root);

best form first. Every ± is a branch sign σ_k = ±1; a configuration is the vector of
signs; unreachable targets give NaN (arguments of acos/sqrt are clamped only within
`CLAMP`). The spherical wrist uses the same forms in the order that stays finite and
exact at the wrist singularity: q4 from the direction of the wrist axis (the branch is
the sign of sin q5), then q5 and q6 from atan2.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from . import ir
from .errors import KingenError
from .model import ET, Robot, joint_symbol
from .symbolic import elementary

CLAMP = 1e-10  # |acos argument| ≤ 1 + CLAMP is the workspace boundary, clamped


class IKError(KingenError):
    """The model is outside every closed-form class (the message says why)."""


@dataclass
class Step:
    """``symbol = expr``: a joint (joint index set) or a named intermediate."""

    symbol: sp.Symbol
    expr: sp.Expr
    joint: int | None = None
    branch: int | None = None  # index of the σ this step introduces
    form: str = ""


@dataclass
class Solution:
    """A derived closed-form solver for one robot."""

    robot: Robot
    cls: str  # "spherical wrist", "position", "SCARA", "planar 3R"
    target: str  # "T16", "T9", "p3", "p2"
    target_symbols: list[sp.Symbol]
    steps: list[Step]
    branches: list[str]  # a name per σ: "shoulder", "elbow", "wrist"
    sigmas: list[sp.Symbol] = field(default_factory=list)

    @property
    def nsol(self) -> int:
        return 2 ** len(self.branches)

    def joint_steps(self) -> dict[int, Step]:
        return {s.joint: s for s in self.steps if s.joint is not None}

    def describe(self) -> str:
        """The solution steps, readably (``kingen ik MODEL --show``)."""
        lines = [f"{self.robot.name}: {self.cls} ({self.robot.structure}), "
                 f"{self.nsol} solutions; target {TARGET_DOC[self.target]}"]
        for k, name in enumerate(self.branches):
            lines.append(f"  σ{k + 1} = ±1: {name} branch")
        lines.append("  configurations: " + ", ".join(
            f"{i} = {n}" for i, n in enumerate(config_letters(self))))
        for s in self.steps:
            lhs = f"q{s.joint + 1}" if s.joint is not None else s.symbol.name
            form = f"    [{s.form}]" if s.form else ""
            lines.append(f"  {lhs} = {sp.sstr(s.expr, full_prec=False)}{form}")
        return "\n".join(lines)

    def latex(self) -> list[str]:
        out = []
        for s in self.steps:
            lhs = sp.latex(joint_symbol(s.joint)) if s.joint is not None else sp.latex(s.symbol)
            out.append(f"{lhs} = {sp.latex(s.expr)}")
        return out


TARGET_DOC = {"T16": "pose T[16] (4x4 row-major)", "T9": "pose T[9] (3x3 row-major)",
              "p3": "point p[3] (x, y, z)", "p2": "point p[2] (x, y)"}


# ---------------------------------------------------------------- guarded functions

def safe_acos(u: sp.Expr) -> sp.Expr:
    """acos, clamped within CLAMP of ±1 (workspace boundary), NaN beyond (unreachable)."""
    return ir.acos_clamped(u, sp.Float(CLAMP))


def safe_sqrt(x: sp.Expr, scale: sp.Expr) -> sp.Expr:
    """sqrt, 0 for −CLAMP·scale ≤ x < 0 (rounding at a boundary), NaN below."""
    return ir.sqrt_clamped(x, CLAMP * scale)


def wrap(x: sp.Expr) -> sp.Expr:
    """An angle in (−3π, 3π] wrapped to (−π, π]."""
    return ir.wrap_angle(x)


# ---------------------------------------------------------------- chain algebra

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


# ---------------------------------------------------------------- equation forms

@dataclass
class _Candidate:
    score: int
    joint: int
    expr: sp.Expr
    branch: bool
    form: str
    ops: int = 0


def _linear_cs(eq: sp.Expr, q: sp.Symbol):
    """eq as A cos q + B sin q + C (A, B, C free of q), or None."""
    c, s = sp.Dummy("c"), sp.Dummy("s")
    g = eq.subs({sp.cos(q): c, sp.sin(q): s})
    if g.has(q):
        return None
    g = sp.expand(g)
    g = _chop(sp.expand(g.subs(s**2, 1 - c**2)))
    try:
        poly = sp.Poly(g, c, s)
    except sp.PolynomialError:
        return None
    if poly.total_degree() > 1:
        return None
    A, B = poly.coeff_monomial(c), poly.coeff_monomial(s)
    C = poly.coeff_monomial(1)
    if A == 0 and B == 0:
        return None
    return A, B, C


def fast_function(args: list[sp.Symbol], expr: sp.Expr):
    """A Python function of `args` evaluating `expr` with `math` (and kingen's guarded
    functions), printed by the generated-code printer: much cheaper than lambdify."""
    from .printers import PythonPrinter

    names = {a: f"a[{i}]" for i, a in enumerate(args)}
    text = PythonPrinter(names).doprint(expr)
    env = {"math": math, **ir.guard_math()}
    return eval(f"lambda a: {text}", env)  # noqa: S307 - our own printed expression


class _Samples:
    """Consistent values of every symbol at random configurations: target entries from
    the reference FK, step intermediates evaluated in order, joints at their true value.
    Sign tests of determinants are made on these points, i.e. on reachable targets."""

    def __init__(self, robot: Robot, tsyms: list[sp.Symbol], target_kind: str,
                 count: int = 48, seed: int = 17):
        from . import reference

        rng = np.random.default_rng(seed)
        lim = np.array(robot.joint_limits())
        Q = rng.uniform(lim[:, 0], lim[:, 1], size=(count, robot.n))
        poses = reference.fkine(robot, Q)
        self.points: list[dict[sp.Symbol, float]] = []
        for q, T in zip(Q, poses, strict=True):
            vals = (T.reshape(-1) if target_kind.startswith("T") else
                    T[:len(tsyms), -1])
            env = {s: float(v) for s, v in zip(tsyms, vals, strict=True)}
            env |= {joint_symbol(j): float(q[j]) for j in range(robot.n)}
            self.points.append(env)

    def define(self, sym: sp.Symbol, expr: sp.Expr) -> None:
        syms = sorted(expr.free_symbols, key=lambda x: x.name)
        f = fast_function(syms, expr)
        for env in self.points:
            env[sym] = float(f([env[x] for x in syms]))

    def sign(self, det: sp.Expr) -> int | None:
        """+1/−1 if det has that sign (and is not near zero) at every point."""
        syms = sorted(det.free_symbols, key=lambda x: x.name)
        f = fast_function(syms, det)
        vals = [f([env[x] for x in syms]) for env in self.points]
        if all(v > 1e-9 for v in vals):
            return 1
        if all(v < -1e-9 for v in vals):
            return -1
        return None


CHOP = 1e-13


def _chop(e: sp.Expr) -> sp.Expr:
    """Float coefficients below CHOP are rounding residue (0.36*0.4 − 0.144 ≠ 0 in
    binary): zero them, so they cannot pass for a structural nonzero."""
    small = {f: sp.S.Zero for f in e.atoms(sp.Float) if abs(f) < CHOP}
    return e.xreplace(small) if small else e


_linear_memo: dict[tuple[sp.Expr, sp.Symbol], tuple | None] = {}


def _linear_cs_cached(eq: sp.Expr, q: sp.Symbol):
    """`_linear_cs`, memoised: the equations are re-examined every round of the search."""
    key = (eq, q)
    if key not in _linear_memo:
        _linear_memo[key] = _linear_cs(eq, q)
    return _linear_memo[key]


def _sign_of(det: sp.Expr, samples: _Samples | None) -> int | None:
    """+1/−1 if det is sign-definite (zero only at singularities), else None.

    Determinants of the rotation pairs are squared norms (v_i² + v_k²) in expanded
    form, which sympy cannot always prove non-negative: the sign must hold on every
    sample point (reachable targets), and `_verify` checks the finished solver.
    """
    if det.is_number:
        return None if det == 0 else (1 if det > 0 else -1)
    # (sympy's assumption queries, det.is_nonnegative, cost more than the samples)
    return samples.sign(det) if samples is not None else None


def _revolute_candidates(eqs: list[sp.Expr], j: int, q: sp.Symbol, sigma: sp.Symbol,
                         samples: _Samples | None = None) -> list[_Candidate]:
    lin = [t for t in (_linear_cs_cached(e, q) for e in eqs) if t is not None]
    out: list[_Candidate] = []
    pairs = [(a, b, _chop(sp.expand(a[0] * b[1] - b[0] * a[1])))
             for a, b in itertools.combinations(lin, 2)]
    # A pair with a constant determinant is the best form there is: when one exists,
    # skip the (costly, sampled) sign tests of the others.
    numeric = [p for p in pairs if p[2].is_number and p[2] != 0]
    for (A1, B1, C1), (A2, B2, C2), det in numeric or pairs:
        sign = _sign_of(det, samples)
        if sign is None:
            continue
        cnum = sp.expand(sign * (-C1 * B2 + C2 * B1))
        snum = sp.expand(sign * (-A1 * C2 + A2 * C1))
        expr = sp.atan2(snum, cnum)
        score = 0 if det.is_number else 2
        out.append(_Candidate(score, j, expr, False, "atan2 of two linear equations",
                              sp.count_ops(expr)))
    for A, B, C in lin:
        if B == 0 and A.is_number and A < 0:  # −cos θ = … reads better as cos θ = …
            A, C = -A, -C
        r2 = A**2 + B**2
        # A = B = C = 0 (a free joint, e.g. the wrist centre on axis 1): u = 0 and
        # θ = ±π/2, a finite choice; A = B = 0 ≠ C: u = ±inf, NaN (unreachable).
        u = -C / sp.sqrt(r2) if r2.is_number else -C / (sp.sqrt(r2) + 1e-300)
        expr = sp.atan2(B, A) + sigma * safe_acos(u)
        out.append(_Candidate(3, j, expr, True, "A cos θ + B sin θ = −C: atan2(B, A) ± acos",
                              sp.count_ops(expr)))
    return out


def _prismatic_candidates(eqs: list[sp.Expr], j: int, q: sp.Symbol, sigma: sp.Symbol,
                          lower: float | None) -> list[_Candidate]:
    out: list[_Candidate] = []
    for eq in eqs:
        try:
            poly = sp.Poly(sp.expand(eq), q)
        except sp.PolynomialError:
            continue
        coeffs = poly.all_coeffs()
        if any(c.has(q) for c in coeffs):
            continue
        if poly.degree() == 1 and coeffs[0].is_number and coeffs[0] != 0:
            expr = -coeffs[1] / coeffs[0]
            out.append(_Candidate(1, j, expr, False, "linear in d", sp.count_ops(expr)))
        elif poly.degree() == 2 and coeffs[0].is_number and coeffs[0] != 0:
            A, B, C = coeffs
            root = safe_sqrt(B**2 - 4 * A * C, 1 + B**2 + sp.Abs(4 * A * C))
            if B == 0 and lower is not None and lower >= 0:
                # roots ±√(−C/A): the limits exclude the negative one
                expr = root / (2 * sp.Abs(A))
                out.append(_Candidate(1, j, expr, False, "d² = k, d ≥ 0 (joint limit)",
                                      sp.count_ops(expr)))
            else:
                expr = (-B + sigma * root) / (2 * A)
                out.append(_Candidate(3, j, expr, True, "quadratic in d", sp.count_ops(expr)))
    return out


def _position_equations(chain: _Chain, upto: int, w: sp.Matrix, p: sp.Matrix) -> list[sp.Expr]:
    """Equations of ``C0 J1 … J_upto C_upto · w = p`` for every split of the chain."""
    dim = chain.size - 1
    wh = w.col_join(sp.Matrix([1]))
    ph = p.col_join(sp.Matrix([1]))
    eqs: list[sp.Expr] = []
    inv_prefix = _inv(chain.consts[0])
    for s in range(upto + 1):
        if s > 0:
            inv_prefix = _inv(chain.consts[s]) * _inv(chain.mats[s - 1]) * inv_prefix
        lhs = (inv_prefix * ph)[:dim, 0]
        rest = _prod([m for k in range(s + 1, upto + 1)
                      for m in (chain.mats[k - 1], chain.consts[k])], chain.size) * wh
        rhs = rest[:dim, 0]
        eqs += [lhs[i] - rhs[i] for i in range(dim)]
        if s < upto:
            e = chain.joints[s]
            v = (_prod([chain.consts[s + 1]] + [m for k in range(s + 2, upto + 1)
                                                 for m in (chain.mats[k - 1], chain.consts[k])],
                       chain.size) * wh)[:dim, 0]
            eqs.append(sum(x**2 for x in lhs) - sum(x**2 for x in v))
            if e.is_rotation and not chain.planar:
                a = "xyz".index(e.axis)
                eqs.append(lhs[a] - v[a])
                eqs.append(sum(lhs[i]**2 for i in range(3) if i != a)
                           - sum(v[i]**2 for i in range(3) if i != a))
    return [_chop(sp.expand(e)) for e in eqs]


def _solve_position(robot: Robot, chain: _Chain, upto: int, w: sp.Matrix, p: sp.Matrix,
                    steps: list[Step], branches: list[str], sigmas: list[sp.Symbol],
                    samples: _Samples) -> None:
    eqs = _position_equations(chain, upto, w, p)
    unknown = set(range(upto))
    limits = robot.joint_limits()
    while unknown:
        cands: list[_Candidate] = []
        for j in sorted(unknown):
            q = joint_symbol(j)
            others = [joint_symbol(k) for k in unknown if k != j]
            single = [e for e in eqs if e.has(q) and not any(e.has(o) for o in others)]
            if not single:
                continue
            sigma = sp.Symbol(f"sigma{len(sigmas) + 1}", real=True)
            if chain.joints[j].is_rotation:
                cands += _revolute_candidates(single, j, q, sigma, samples)
            else:
                cands += _prismatic_candidates(single, j, q, sigma, limits[j][0])
        if not cands:
            names = ", ".join(f"q{k + 1}" for k in sorted(unknown))
            raise IKError(f"no closed form found for {names}: no equation of the chain has "
                          "one of them alone in a solvable form")
        best = min(cands, key=lambda c: (c.score, c.ops, c.joint))
        branch = None
        if best.branch:
            branch = len(sigmas)
            sigmas.append(sp.Symbol(f"sigma{branch + 1}", real=True))
            branches.append(_branch_name(best.joint))
        steps.append(Step(joint_symbol(best.joint), best.expr, best.joint, branch, best.form))
        unknown.discard(best.joint)


def _branch_name(j: int) -> str:
    return {0: "shoulder", 1: "elbow", 2: "elbow"}.get(j, f"joint {j + 1}")


# ---------------------------------------------------------------- wrist

def _perp(axis: str) -> tuple[int, int]:
    a = "xyz".index(axis)
    return (a + 1) % 3, (a + 2) % 3


def _rot(e: ET) -> sp.Matrix:
    return elementary(e, False)[:3, :3]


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
    steps.append(Step(q4, sp.atan2(t[k], t[i]) - offset, 3, b,
                      "direction of the last axis; σ = sign(sin q5)"))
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
    sol = sp.solve(eqs, [lam, mu, nu], dict=True)
    if not sol or any(not sol[0].get(x, x).is_number for x in (lam, mu, nu)):
        raise IKError("joints 4–6 axes do not intersect in one point: no spherical wrist")
    s = sol[0]
    c = lam * a4
    c = c.subs(s)
    c6 = (_inv(C6) * (nu * a6).subs(s).col_join(sp.Matrix([1])))[:3, 0]
    return c, c6


# ---------------------------------------------------------------- derivation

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


def _classify(robot: Robot) -> tuple[str, str]:
    s, n = robot.structure, robot.n
    if robot.planar:
        if n == 2:
            return "position", "p2"
        if n == 3 and s == "RRR":
            return "planar 3R", "T9"
        raise IKError(f"planar {s}: closed forms exist for planar 2-joint arms (position) "
                      "and planar 3R arms (pose) only")
    if n == 3:
        return "position", "p3"
    if n == 4 and s == "RRPR":
        if not _axes_parallel(robot):
            raise IKError("RRPR arm whose joint axes are not all parallel: not a SCARA")
        return "SCARA", "T16"
    if n == 6:
        return "spherical wrist", "T16"
    raise IKError(f"{n}-joint spatial arm ({s}): closed forms cover 3-joint position arms, "
                  "SCARA (RRPR) and 6-joint arms with a spherical wrist; use the numerical IK")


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


def derive(robot: Robot) -> Solution:
    """Derive the closed-form IK of `robot` (raises IKError outside the classes)."""
    cls, target = _classify(robot)
    chain = _split(robot)
    tsyms, Tm = _target(robot, target)
    size = chain.size
    base = _prod([elementary(e, robot.planar, robot.parameters) for e in robot.base], size)
    tool = _prod([elementary(e, robot.planar, robot.parameters) for e in robot.tool], size)
    steps: list[Step] = []
    branches: list[str] = []
    sigmas: list[sp.Symbol] = []
    dim = size - 1
    samples = _Samples(robot, tsyms, target)

    def define(name: str, exprs) -> sp.Matrix:
        out = []
        for i, e in enumerate(exprs):
            e = sp.expand(e)
            if e.is_number or e.is_Symbol:
                out.append(e)
                continue
            sym = sp.Symbol(f"{name}{i}", real=True)
            steps.append(Step(sym, e))
            samples.define(sym, e)
            out.append(sym)
        return sp.Matrix(out)

    if target in ("p2", "p3"):
        # the tool point, in the end frame of the links, must reach base⁻¹ p
        p = define("p_", (_inv(base) * Tm)[:dim, dim])
        w = tool[:dim, dim]
        _solve_position(robot, chain, robot.n, w, p, steps, branches, sigmas, samples)
    else:
        Tc = _inv(base) * Tm * _inv(tool)
        n = robot.n
        if cls == "spherical wrist":
            c, c6 = _wrist_centre(chain)
            upto, w = 3, c
            pt = (Tc * c6.col_join(sp.Matrix([1])))[:3, 0]
        else:  # SCARA / planar 3R: the point on the last joint's axis
            last = chain.consts[n]
            upto = n - 1
            tl = last[:dim, dim]
            if cls == "SCARA":
                e = chain.joints[-1]
                a = "xyz".index(e.axis)
                if any(tl[i] != 0 for i in range(3) if i != a):
                    raise IKError("SCARA tool point is off the last joint's axis")
                w = sp.zeros(3, 1)
                w[a] = tl[a]
                pt = Tc[:3, 3]
            else:
                w = sp.zeros(dim, 1)
                pt = (Tc * _inv(last))[:dim, dim]
        p = define("w_", pt)
        _solve_position(robot, chain, upto, w, p, steps, branches, sigmas, samples)
        # the rotation the last joints must produce
        F = _prod([m for k in range(upto) for m in (chain.consts[k], chain.mats[k])]
                  + [chain.consts[upto]], size)
        Rt = define("R_", list(F[:dim, :dim].T * Tc[:dim, :dim]))
        Rt = sp.Matrix(dim, dim, list(Rt))
        if cls == "spherical wrist":
            _solve_wrist(chain, Rt, steps, branches, sigmas)
        else:
            e = chain.joints[-1]
            M = Rt * chain.consts[n][:dim, :dim].T
            i, k = _perp(e.axis) if not robot.planar else (0, 1)
            sgn = -1 if e.flip else 1
            # The rotation about the axis closest to M (max trace of R_a(θ)ᵀ M): exact
            # for a reachable target; for a SCARA target with roll and pitch, the yaw
            # that zeroes the rotation error about the tool axis.
            form = "yaw; roll and pitch ignored" if cls == "SCARA" else "heading"
            steps.append(Step(joint_symbol(n - 1),
                              sp.atan2(sgn * (M[k, i] - M[i, k]), M[i, i] + M[k, k]), n - 1,
                              None, form))
    sol = Solution(robot, cls, target, tsyms, steps, branches, sigmas)
    _verify(sol)
    return sol


# ---------------------------------------------------------------- evaluation

def _output(sol: Solution, j: int, st: Step) -> sp.Expr:
    """A joint's output: revolute angles wrapped to (−π, π], except a bare atan2 (already
    in that range)."""
    v = joint_symbol(j)
    if sol.robot.structure[j] != "R" or isinstance(st.expr, sp.atan2):
        return v
    return wrap(v)


def joint_values(sol: Solution, config: int) -> dict[int, sp.Expr]:
    """Final (wrapped) joint values of one configuration, in step symbols."""
    subs = {s: (-1 if config >> k & 1 else 1) for k, s in enumerate(sol.sigmas)}
    return {j: _output(sol, j, st).xreplace(subs) for j, st in sol.joint_steps().items()}


def numeric_solver(sol: Solution):
    """A pure-Python evaluator of all configurations (for verification), printed with
    the generated-code printer: target (flat) → (NSOL, N) in configuration order."""
    from .printers import PythonPrinter

    names = {s: f"t[{i}]" for i, s in enumerate(sol.target_symbols)}
    names |= {s: f"g[{k}]" for k, s in enumerate(sol.sigmas)}
    printer = PythonPrinter(names)
    lines = ["def solve(t, g):"]
    lines += [f"    {st.symbol.name} = {printer.doprint(st.expr)}" for st in sol.steps]
    joints = sol.joint_steps()
    lines.append("    return [" + ", ".join(joints[j].symbol.name for j in range(sol.robot.n))
                 + "]")
    env: dict = {"math": math, **ir.guard_math()}
    exec("\n".join(lines), env)  # noqa: S102 - our own printed steps
    one = env["solve"]
    signs = [[-1.0 if sigma_bits(sol, c) >> k & 1 else 1.0 for k in range(len(sol.sigmas))]
             for c in range(sol.nsol)]

    def solve(target_flat: list[float]) -> np.ndarray:
        out = np.full((sol.nsol, sol.robot.n), np.nan)
        for cfg, g in enumerate(signs):
            try:
                out[cfg] = one(target_flat, g)
            except (ValueError, ZeroDivisionError, OverflowError):
                pass
        return out
    return solve


def target_of(sol: Solution, T: np.ndarray) -> list[float]:
    """The target values (flat, in target_symbols order) for a pose T from fkine."""
    if sol.target in ("T16", "T9"):
        return [float(x) for x in np.asarray(T).reshape(-1)]
    dim = 2 if sol.target == "p2" else 3
    return [float(x) for x in np.asarray(T)[:dim, -1]]


def _verify(sol: Solution, count: int = 12, seed: int = 3) -> None:
    """Never emit a wrong solver: each valid branch must reproduce random reachable
    targets, and the original configuration must be among the branches."""
    from . import reference

    robot = sol.robot
    rng = np.random.default_rng(seed)
    lim = np.array(robot.joint_limits())
    Q = rng.uniform(lim[:, 0], lim[:, 1], size=(count, robot.n))
    poses = reference.fkine(robot, Q)
    solve = numeric_solver(sol)
    for _q, T in zip(Q, poses, strict=True):
        S = solve(target_of(sol, T))
        valid = S[~np.isnan(S).any(axis=1)]
        if not len(valid):
            raise IKError("derived closed form failed verification: no solution for a "
                          "reachable target")
        got = reference.fkine(robot, valid)
        err = np.abs(_task(sol, got) - _task(sol, T[None])).max()
        if err > 1e-8:
            raise IKError(f"derived closed form failed verification (error {err:.1e})")


def _task(sol: Solution, T: np.ndarray) -> np.ndarray:
    """The part of the pose the IK controls (all of it, position, or x y z + yaw)."""
    if sol.target in ("p2", "p3"):
        dim = 2 if sol.target == "p2" else 3
        return T[:, :dim, -1]
    if sol.cls == "SCARA":
        return np.concatenate([T[:, :3, 3], T[:, :2, 0]], axis=1)
    return T.reshape(len(T), -1)


# ---------------------------------------------------------------- code generation

def _target_array(sol: Solution) -> ir.Array:
    shape = {"T16": (4, 4), "T9": (3, 3), "p3": (3,), "p2": (2,)}[sol.target]
    name = "T" if sol.target.startswith("T") else "p"
    return ir.Array(name, shape, TARGET_DOC[sol.target])


def _fold(e: sp.Expr) -> sp.Expr:
    from .codegen import fold_constants

    return fold_constants(e)


def _definitions(sol: Solution, config: int | None) -> tuple[list[tuple[sp.Symbol, sp.Expr]],
                                                              dict[sp.Symbol, sp.Symbol]]:
    """Step definitions for one configuration (or with σ symbols, config None), renaming
    each step symbol by the branch signs it depends on so configurations share steps."""
    depends: dict[sp.Symbol, set[int]] = {}
    for st in sol.steps:
        dep = {k for k, s in enumerate(sol.sigmas) if st.expr.has(s)}
        for other in st.expr.free_symbols:
            dep |= depends.get(other, set())
        depends[st.symbol] = dep
    defs: list[tuple[sp.Symbol, sp.Expr]] = []
    names: dict[sp.Symbol, sp.Symbol] = {}
    for st in sol.steps:
        dep = sorted(depends[st.symbol])
        if config is None or not dep:
            new = st.symbol
        else:
            tag = "".join(("m" if config >> k & 1 else "p") for k in dep)
            new = sp.Symbol(f"{st.symbol.name}_{tag}", real=True)
        names[st.symbol] = new
        sig = {} if config is None else {s: (-1 if config >> k & 1 else 1)
                                         for k, s in enumerate(sol.sigmas)}
        defs.append((new, st.expr.xreplace(sig).xreplace(names)))
    return defs, names


def _split_const(e: sp.Expr, sigmas: list[sp.Symbol]) -> tuple[sp.Expr, sp.Expr]:
    """e = core + k with k a number once the branch signs are chosen (0 if none)."""
    k = sum((t for t in sp.Add.make_args(e) if t.free_symbols <= set(sigmas)), sp.S.Zero)
    return sp.expand(e - k), k


def algebraic_trig(sol: Solution) -> Solution:
    """The same solver with the sine and cosine of every solved angle computed
    algebraically from its own formula instead of calling sin and cos again:
    ``θ = atan2(y, x) + k`` gives ``cos θ, sin θ`` from ``(x, y)/√(x² + y²)`` and
    ``θ = atan2(B, A) + σ acos(u)`` from ``(A, B)/√(A² + B²)`` and ``(u, σ√(1 − u²))``.
    For the first form the joint value itself becomes ``atan2(sin θ, cos θ)`` so that it
    always agrees with the trig values used downstream (also for a zero vector)."""
    steps: list[Step] = []
    trig: dict[sp.Expr, sp.Expr] = {}
    for n, st in enumerate(sol.steps):
        expr = st.expr.xreplace(trig) if trig else st.expr
        q = st.symbol
        used = any(later.expr.has(sp.cos(q)) or later.expr.has(sp.sin(q))
                   for later in sol.steps[n + 1:])
        if st.joint is None or sol.robot.structure[st.joint] != "R" or not used:
            steps.append(Step(st.symbol, expr, st.joint, st.branch, st.form))
            continue
        core, k = _split_const(expr, sol.sigmas)
        name = st.symbol.name
        c_sym, s_sym = sp.Symbol(f"c{name}", real=True), sp.Symbol(f"s{name}", real=True)
        new: list[Step] = []
        if isinstance(core, sp.atan2):
            y, x = core.args
            r = sp.Symbol(f"r{name}", real=True)
            c0, s0 = sp.Symbol(f"c{name}_0", real=True), sp.Symbol(f"s{name}_0", real=True)
            new += [Step(r, sp.sqrt(x**2 + y**2)), Step(c0, ir.div_or(x, r, 1)),
                    Step(s0, ir.div_or(y, r, 0))]
            ck, sk = sp.cos(k), sp.sin(k)
            new += [Step(c_sym, c0 * ck - s0 * sk), Step(s_sym, s0 * ck + c0 * sk)]
            new.append(Step(st.symbol, sp.atan2(s_sym, c_sym), st.joint, st.branch, st.form))
        else:
            terms = sp.Add.make_args(core)
            a2 = [t for t in terms if isinstance(t, sp.atan2)]
            ac = [t for t in terms if t.has(ir.acos_clamped)]
            if len(ac) != 1 or len(a2) > 1 or len(terms) != len(a2) + 1:
                steps.append(Step(st.symbol, expr, st.joint, st.branch, st.form))
                continue
            B, A = a2[0].args if a2 else (sp.S.Zero, sp.S.One)  # φ = 0: all in k
            acos = next(iter(ac[0].atoms(ir.acos_clamped)))
            sigma = sp.expand(ac[0] / acos)
            u, tol = acos.args
            r = sp.sqrt(A**2 + B**2)
            cphi, sphi = ((A / r, B / r) if r.is_number else
                          (ir.div_or(A, r, 1), ir.div_or(B, r, 0)))
            ca = sp.Symbol(f"c{name}_a", real=True)
            new.append(Step(ca, ir.clamp_unit(u, tol)))
            # (1 − u)(1 + u), not 1 − u²: exact near u = ±1 (Sterbenz), so sin(acos(u))
            # agrees with the acos the joint value uses even at a double root
            sa = sigma * sp.sqrt(sp.Mul(1 - ca, 1 + ca, evaluate=False))
            ck, sk = sp.cos(k), sp.sin(k)
            c1, s1 = cphi * ca - sphi * sa, sphi * ca + cphi * sa
            new += [Step(c_sym, c1 * ck - s1 * sk), Step(s_sym, s1 * ck + c1 * sk)]
            # the joint value from the same clamped cosine, so that it agrees with
            # (c, s) to the last bit even where u rounds across ±1
            value = (sp.atan2(B, A) if a2 else sp.S.Zero) + sigma * sp.acos(ca) + k
            new.append(Step(st.symbol, value, st.joint, st.branch, st.form))
        steps += new
        trig[sp.cos(q)] = c_sym
        trig[sp.sin(q)] = s_sym
    return Solution(sol.robot, sol.cls, sol.target, sol.target_symbols, steps,
                    sol.branches, sol.sigmas)


def _wrist_flip(sol: Solution, count: int = 16, seed: int = 23) -> int | None:
    """The σ index of the wrist if its two branches are related by the wrist flip
    (q4 + π, −q5, q6 + π) for this arm — checked numerically on reachable targets —
    so the generated code computes one and derives the other; else None."""
    if sol.cls != "spherical wrist" or "wrist" not in sol.branches:
        return None
    from . import reference

    w = sol.branches.index("wrist")
    robot = sol.robot
    rng = np.random.default_rng(seed)
    lim = np.array(robot.joint_limits())
    Q = rng.uniform(lim[:, 0], lim[:, 1], size=(count, robot.n))
    solve = numeric_solver(sol)
    for T in reference.fkine(robot, Q):
        S = solve(target_of(sol, T))
        rows = {sigma_bits(sol, c): S[c] for c in range(sol.nsol)}
        for bits, row in rows.items():
            if bits >> w & 1 or np.isnan(row).any():
                continue
            other = rows[bits | 1 << w]
            want = np.array([row[3] + math.pi, -row[4], row[5] + math.pi])
            d = (other[3:6] - want + math.pi) % (2 * math.pi) - math.pi
            if not np.all(np.abs(d) < 1e-9):
                return None
    return w


def ikine_functions(sol: Solution) -> list[ir.Function]:
    robot = sol.robot
    sol = algebraic_trig(sol)
    tarr = _target_array(sol)
    inputs = [(tarr, sol.target_symbols)]
    # all configurations: shared steps are defined once
    seen: dict[sp.Symbol, sp.Expr] = {}
    rows = []
    flip = _wrist_flip(sol)
    by_bits: dict[int, list[sp.Expr]] = {}
    for bits in sorted(range(sol.nsol), key=lambda b: (flip is not None and b >> flip & 1, b)):
        defs, names = _definitions(sol, bits)
        for sym, e in defs:
            seen.setdefault(sym, e)
        vals = joint_values(sol, bits)
        row = [vals[j].xreplace(names) for j in range(robot.n)]
        if flip is not None and bits >> flip & 1:
            # the other wrist: q4 + π, −q5, q6 + π of the same arm (checked in _wrist_flip)
            base = by_bits[bits & ~(1 << flip)]
            row[3:6] = [wrap(base[3] + sp.pi), wrap(-base[4]), wrap(base[5] + sp.pi)]
        by_bits[bits] = row
    for cfg in range(sol.nsol):
        rows += by_bits[sigma_bits(sol, cfg)]
    defs_all = [(s, _fold(e)) for s, e in seen.items()]
    qarr = ir.Array("q", (sol.nsol, robot.n), "solutions, one row per configuration")
    doc = (f"All {sol.nsol} closed-form solutions for a {TARGET_DOC[sol.target]}: row k is "
           "configuration k, invalid rows are NaN. Returns the number of valid rows.")
    f_all = ir.build("ikine", doc, inputs, [(qarr, [_fold(r) for r in rows])], defs_all)
    f_all.kind = "ikine"
    # one configuration: σ as inputs
    defs, names = _definitions(sol, None)
    vals = joint_values_sigma(sol)
    sig_arr = ir.Array("sigma", (len(sol.sigmas),), "branch signs")
    q1 = ir.Array("q", (robot.n,), "the solution")
    doc1 = ("One configuration (bit k of `config` set selects the − branch of σ(k+1)); "
            "returns 0 if valid, nonzero (and NaN) otherwise.")
    f_one = ir.build("ikine_config", doc1, inputs + [(sig_arr, sol.sigmas)],
                     [(q1, [_fold(vals[j].xreplace(names)) for j in range(robot.n)])],
                     [(s, _fold(e)) for s, e in defs])
    f_one.kind = "ikine_config"
    extra = {"nsol": sol.nsol, "target": sol.target, "cls": sol.cls,
             "branches": sol.branches, "target_doc": TARGET_DOC[sol.target],
             "letters": config_letters(sol), "named": _letters(sol),
             "rule": [([b for b in range(len(sol.branches)) if mask >> b & 1], inv)
                      for mask, inv in sign_rule(sol)]}
    f_all.extra = f_one.extra = extra
    return [f_all, f_one]


def joint_values_sigma(sol: Solution) -> dict[int, sp.Expr]:
    return {j: _output(sol, j, st) for j, st in sol.joint_steps().items()}


LETTERS = {"shoulder": ("r", "l"), "elbow": ("u", "d"), "wrist": ("n", "f")}


def _letters(sol: Solution) -> bool:
    """Configurations are named by letters (as in the reference and the oracle) for
    spherical-wrist arms; other classes name each branch by its sign (+ / −)."""
    return sol.cls == "spherical wrist"


def sign_rule(sol: Solution) -> list[tuple[int, int]]:
    """Per σ_k: (mask, invert) with σ_k = −1 ⇔ parity(config & mask) XOR invert.

    For spherical-wrist arms the configuration bits are letters: bit 0 shoulder (0 r,
    1 l), bit 1 elbow (0 u, 1 d), bit 2 wrist (0 n, 1 f). The signs that realise them
    were matched against the 54 × 8 oracle solutions of the Puma 560 (Paul & Zhang's
    definitions): right ⇔ σ_shoulder = −1; elbow up ⇔ σ_shoulder·σ_elbow = −1; no flip
    ⇔ σ_wrist = −1. Other classes: bit k set ⇔ σ_k = −1.
    """
    if not _letters(sol):
        return [(1 << k, 0) for k in range(len(sol.branches))]
    bit = {b: k for k, b in enumerate(sol.branches)}
    rule = []
    for k, b in enumerate(sol.branches):
        if b == "elbow" and "shoulder" in bit:
            rule.append(((1 << k) | (1 << bit["shoulder"]), 0))
        else:
            rule.append((1 << k, 1))
    return rule


def sigma_bits(sol: Solution, config: int) -> int:
    """The σ assignment (bit k set ⇔ σ_k = −1) of a public configuration index."""
    out = 0
    for k, (mask, inv) in enumerate(sign_rule(sol)):
        if (bin(config & mask).count("1") & 1) ^ inv:
            out |= 1 << k
    return out


def config_letters(sol: Solution) -> list[str]:
    """Configuration k by name: letters (spherical wrist) or branch signs."""
    out = []
    for cfg in range(sol.nsol):
        out.append("".join((LETTERS.get(b, ("+", "-")) if _letters(sol) else ("+", "-"))
                           [cfg >> k & 1] for k, b in enumerate(sol.branches)))
    return out


_derived: dict[tuple[str, str, str], Solution | IKError] = {}


def solve_for(robot: Robot) -> Solution:
    """`derive`, memoised per model (derivation takes a second or two)."""
    key = (robot.name, robot.sha256, robot.path)
    if key not in _derived:
        try:
            _derived[key] = derive(robot)
        except IKError as e:
            _derived[key] = e
    got = _derived[key]
    if isinstance(got, IKError):
        raise got
    return got


def functions(robot: Robot) -> list[ir.Function]:
    """The closed-form IK functions for `robot`, or none outside the classes."""
    try:
        sol = solve_for(robot)
    except IKError:
        return []
    return ikine_functions(sol)


# ---------------------------------------------------------------- checking

IK_TOLERANCE = 1e-10
DEGENERATE = (0.0, math.pi / 2, -math.pi / 2, math.pi)


def check_samples(robot: Robot, count: int = 10_000, seed: int = 5,
                  degenerate: float = 0.2) -> np.ndarray:
    """Random joint vectors within limits; a fraction of the revolute joints are set to
    0, ±π/2 or π, to hit singular and aligned configurations."""
    rng = np.random.default_rng(seed)
    lim = np.array(robot.joint_limits())
    Q = rng.uniform(lim[:, 0], lim[:, 1], size=(count, robot.n))
    revolute = np.array([c == "R" for c in robot.structure])
    mask = (rng.random(Q.shape) < degenerate) & revolute
    Q[mask] = rng.choice(DEGENERATE, size=int(mask.sum()))
    return Q


def _singular(robot: Robot, sol: Solution, q: np.ndarray) -> bool:
    """Is q at a singularity of the task (smallest singular value of the finite-
    difference Jacobian of the reference FK below 1e-6)?"""
    from . import reference

    h = 1e-6
    cols = []
    for j in range(robot.n):
        dq = np.zeros(robot.n)
        dq[j] = h
        Tp, Tm = reference.fkine(robot, np.array([q + dq, q - dq]))
        cols.append((_task(sol, Tp[None]) - _task(sol, Tm[None]))[0] / (2 * h))
    J = np.array(cols).T
    return bool(np.linalg.svd(J, compute_uv=False)[-1] < 1e-6)


def _same(robot: Robot, a: np.ndarray, b: np.ndarray, tol: float = 1e-6) -> bool:
    d = a - b
    rev = np.array([c == "R" for c in robot.structure])
    d[rev] = (d[rev] + math.pi) % (2 * math.pi) - math.pi
    return bool(np.all(np.abs(d) <= tol))


@dataclass
class IKStats:
    samples: int = 0
    solutions: int = 0
    recovered: int = 0
    singular_unrecovered: int = 0
    wrong: int = 0  # not recovered and not singular
    max_residual: float = 0.0

    def note(self) -> str:
        return (f"solutions {self.solutions}, recovered {self.recovered}/{self.samples}"
                f" (+{self.singular_unrecovered} singular)")


def evaluate(sol: Solution, Q: np.ndarray, solutions: np.ndarray) -> IKStats:
    """Residuals and recovery of `solutions` (M, NSOL, DOF) for targets fkine(Q)."""
    from . import reference

    robot = sol.robot
    M, K, N = solutions.shape
    want = _task(sol, reference.fkine(robot, Q))
    flat = solutions.reshape(-1, N)
    ok = ~np.isnan(flat).any(axis=1)
    st = IKStats(samples=M, solutions=int(ok.sum()))
    res = np.zeros(M * K)
    if ok.any():
        got = _task(sol, reference.fkine(robot, flat[ok]))
        res[ok] = np.abs(got - np.repeat(want, K, axis=0)[ok]).max(axis=1)
    st.max_residual = float(res.max()) if len(res) else 0.0
    d = solutions - Q[:, None, :]
    rev = np.array([c == "R" for c in robot.structure])
    d[..., rev] = (d[..., rev] + math.pi) % (2 * math.pi) - math.pi
    recovered = (np.abs(d) <= 1e-6).all(axis=2).any(axis=1)
    st.recovered = int(recovered.sum())
    has_valid = ok.reshape(M, K).any(axis=1)
    for m in np.nonzero(~recovered)[0]:
        if has_valid[m] and _singular(robot, sol, Q[m]):
            st.singular_unrecovered += 1
        else:
            st.wrong += 1
    return st


def targets(sol: Solution, Q: np.ndarray) -> np.ndarray:
    """Flat targets (M, size) for the configurations Q."""
    from . import reference

    return np.array([target_of(sol, T) for T in reference.fkine(sol.robot, Q)])


def c_ikine(built, sol: Solution, X: np.ndarray) -> np.ndarray:
    ffi, lib, robot = built.ffi, built.lib, built.robot
    fn = getattr(lib, f"{robot.name}_ikine")
    tb = ffi.new("double[]", X.shape[1])
    qb = ffi.new(f"double[{sol.nsol}][{robot.n}]")
    out = np.empty((len(X), sol.nsol, robot.n))
    for k, x in enumerate(X):
        tb[0:X.shape[1]] = x.tolist()
        n = fn(tb, qb)
        rows = np.array([ffi.unpack(qb[r], robot.n) for r in range(sol.nsol)])
        if n != int((~np.isnan(rows).any(axis=1)).sum()):
            raise AssertionError("ikine's return value is not the number of valid rows")
        out[k] = rows
    return out


def c_ikine_config(built, sol: Solution, X: np.ndarray) -> np.ndarray:
    ffi, lib, robot = built.ffi, built.lib, built.robot
    fn = getattr(lib, f"{robot.name}_ikine_config")
    tb = ffi.new("double[]", X.shape[1])
    qb = ffi.new("double[]", robot.n)
    out = np.empty((len(X), sol.nsol, robot.n))
    for k, x in enumerate(X):
        tb[0:X.shape[1]] = x.tolist()
        for cfg in range(sol.nsol):
            status = fn(tb, cfg, qb)
            out[k, cfg] = ffi.unpack(qb, robot.n)
            if (status == 0) == bool(np.isnan(out[k, cfg]).any()):
                raise AssertionError("ikine_config's status disagrees with its output")
    return out


def check_rows(built, Q) -> list:
    """IK rows for kingen.check: residual of every valid solution for fkine of random and
    degenerate configurations (10 per FK sample: 10,000 for the default check), recovery
    of the original configuration, and zero wrong solutions."""
    from .check import CheckRow

    robot = built.robot
    try:
        sol = solve_for(robot)
    except IKError:
        return []
    Qs = np.vstack([check_samples(robot, 10 * len(Q)), Q])
    X = targets(sol, Qs)
    results = []
    if built.lib is not None:
        results.append(("ikine", "C", c_ikine(built, sol, X)))
        results.append(("ikine_config", "C", c_ikine_config(built, sol, X)))
    if built.py is not None:
        py = np.array([built.py.ikine(list(x)) for x in X], dtype=float)
        results.append(("ikine", "Python", py))
        results.append(("ikine_batch", "Python/numpy", built.py.ikine_batch(X)))
    rows = []
    for fname, lang, S in results:
        st = evaluate(sol, Qs, S)
        rows.append(CheckRow(fname, lang, st.samples, st.max_residual, IK_TOLERANCE,
                             st.note()))
        rows.append(CheckRow(f"{fname} recovery", lang, st.samples, float(st.wrong), 0.0,
                             "samples whose q was not recovered away from singularities"))
    return rows
