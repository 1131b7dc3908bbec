"""Equation forms of the IK search: one unknown joint in an equation, solved in closed form."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence

import numpy as np
import sympy as sp

from ...model import sampling
from ...model.values import Robot, joint_symbol
from ..guards import acos_clamped, sqrt_clamped
from ..numeric import fast_function, pose_function
from .solution import Step

CLAMP = 1e-10  # |acos argument| ≤ 1 + CLAMP is the workspace boundary, clamped


def safe_acos(u: sp.Expr) -> sp.Expr:
    """acos, clamped within CLAMP of ±1 (workspace boundary), NaN beyond (unreachable)."""
    return acos_clamped(u, sp.Float(CLAMP))


def safe_sqrt(x: sp.Expr, scale: sp.Expr) -> sp.Expr:
    """sqrt, 0 for −CLAMP·scale ≤ x < 0 (rounding at a boundary), NaN below."""
    return sqrt_clamped(x, CLAMP * scale)


class _Candidate:
    """A closed form of one joint: `score` (lower is better), `expr`, its `ops`
    (count_ops), whether it takes a branch sign, `split` (`Step.split`). With `build`,
    expr, ops and split are made on first use, ``build() -> (expr, ops, split)``: the
    search keeps one candidate a round, and building every atan2 and acos (sympy's
    atan2 asks the sign of its arguments) cost more than choosing (`best`)."""

    def __init__(self, score: int, joint: int, expr: sp.Expr | None = None,
                 branch: bool = False, form: str = "", ops: int = 0,
                 split: tuple | None = None,
                 build: Callable[[], tuple[sp.Expr, int, tuple | None]] | None = None):
        self.score, self.joint, self.branch, self.form = score, joint, branch, form
        self._build = build
        self._made = (expr, ops, split) if build is None else None

    def _get(self) -> tuple[sp.Expr, int, tuple | None]:
        if self._made is None:
            self._made = self._build()
        return self._made

    @property
    def expr(self) -> sp.Expr:
        return self._get()[0]

    @property
    def ops(self) -> int:
        return self._get()[1]

    @property
    def split(self) -> tuple | None:
        return self._get()[2]


def best(cands: list[_Candidate]) -> _Candidate:
    """The candidate of least (score, ops, joint), the first of equals; ops are built
    only for the candidates of the least score."""
    top = min(c.score for c in cands)
    return min((c for c in cands if c.score == top), key=lambda c: (c.ops, c.joint))


def _linear_cs(eq: sp.Expr, q: sp.Symbol):
    """eq as A cos q + B sin q + C (A, B, C free of q), or None."""
    c, s = sp.Dummy("c"), sp.Dummy("s")
    # xreplace, not subs: the same for function atoms (subs matches cos(q) only where
    # xreplace does, and its powers through their base), without subs' pattern
    # machinery (equal on every equation of the shipped models)
    g = eq.xreplace({sp.cos(q): c, sp.sin(q): s})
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


class _Samples:
    """Consistent values of every symbol at random configurations: target entries from
    the symbolic FK, step intermediates evaluated in order, joints at their true value.
    Sign tests of determinants are made on these points, i.e. on reachable targets."""

    def __init__(self, robot: Robot, tsyms: list[sp.Symbol], target_kind: str,
                 count: int = 48, seed: int = 17):
        Q = sampling.uniform(robot, count, seed)
        poses = pose_function(robot)(Q)
        self.points: list[dict[sp.Symbol, float]] = []
        self._values: dict[tuple, list[np.ndarray]] = {}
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

    def values(self, exprs: Sequence[sp.Expr]) -> list[np.ndarray]:
        """Each expression's values at the points (memoised: the search meets the same
        equations every round)."""
        key = tuple(exprs)
        if key not in self._values:
            syms = sorted(set().union(*(e.free_symbols for e in exprs)), key=lambda x: x.name)
            f = fast_function(syms, list(exprs))
            rows = np.array([f([env[x] for x in syms]) for env in self.points], dtype=float)
            self._values[key] = list(rows.T)
        return self._values[key]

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

def definer(steps: list[Step], samples: _Samples) -> Callable[[str, Sequence[sp.Expr]], sp.Matrix]:
    """``define(name, exprs)``: each expression that is not a number or a symbol becomes
    the step ``name{i} = expr`` (appended to `steps`, evaluated on `samples`); the
    result is the column of the symbols (or the inline values)."""
    def define(name: str, exprs: Sequence[sp.Expr]) -> sp.Matrix:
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
    return define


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


def _det(a: tuple, b: tuple) -> sp.Expr:
    """A1 B2 − A2 B1, expanded (the determinant of the pair's linear system)."""
    return _chop(sp.expand(a[0] * b[1] - b[0] * a[1]))


def _pairs(lin: list[tuple], samples: _Samples | None) -> list[tuple]:
    """The pairs of linear equations worth a candidate, as (a, b, det, sign of det):
    those with a constant nonzero determinant if there is one (the best form there is),
    else those whose determinant keeps its sign on every sample point.

    Expanding every pair's determinant and compiling it for the sign test cost most of
    the search (the Panda: 0.85 + 0.4 s of 2.8 s). With sample points, the determinants
    are evaluated there from A and B of each equation instead (one compiled function per
    equation, memoised on the samples); only a pair whose determinant is constant on
    them, up to rounding, is expanded, to see whether it is a number. The sign test reads
    the same points as `_Samples.sign` (the same verdict up to rounding at its 1e-9
    threshold)."""
    combos = list(itertools.combinations(lin, 2))
    try:
        values = None if samples is None else [samples.values(t[:2]) for t in lin]
    except KeyError:  # a symbol without sample values: test the expanded determinants
        values = None
    if values is None:
        pairs = [(a, b, _det(a, b)) for a, b in combos]
        numeric = [p for p in pairs if p[2].is_number and p[2] != 0]
        return [(a, b, det, sign) for a, b, det in numeric or pairs
                if (sign := _sign_of(det, samples)) is not None]
    index = {id(t): k for k, t in enumerate(lin)}
    numeric, rest = [], []
    for a, b in combos:
        (A1, B1), (A2, B2) = values[index[id(a)]], values[index[id(b)]]
        d = A1 * B2 - A2 * B1
        scale = 1 + np.max(np.abs(A1 * B2)) + np.max(np.abs(A2 * B1))
        det = None
        if not np.all(np.isfinite(d)) or np.ptp(d) <= 1e-8 * scale:
            det = _det(a, b)  # constant on the samples: a number?
            if det.is_number and det != 0:
                numeric.append((a, b, det, 1 if det > 0 else -1))
                continue
        rest.append((a, b, det, d))
    if numeric:
        return numeric
    out = []
    for a, b, det, d in rest:
        if det is not None and det.is_number:
            continue  # zero
        sign = 1 if np.all(d > 1e-9) else -1 if np.all(d < -1e-9) else None
        if sign is not None:
            out.append((a, b, _det(a, b) if det is None else det, sign))
    return out


def _revolute_candidates(eqs: list[sp.Expr], j: int, q: sp.Symbol, sigma: sp.Symbol,
                         samples: _Samples | None = None) -> list[_Candidate]:
    lin = [t for t in (_linear_cs_cached(e, q) for e in eqs) if t is not None]
    out: list[_Candidate] = []
    for (A1, B1, C1), (A2, B2, C2), det, sign in _pairs(lin, samples):
        def pair(A1=A1, B1=B1, C1=C1, A2=A2, B2=B2, C2=C2, sign=sign):
            cnum = sp.expand(sign * (-C1 * B2 + C2 * B1))
            snum = sp.expand(sign * (-A1 * C2 + A2 * C1))
            expr = sp.atan2(snum, cnum)
            return expr, sp.count_ops(expr), _rotation_pair(A1, B1, C1, A2, B2, C2)
        score = 0 if det.is_number else 2
        out.append(_Candidate(score, j, branch=False, form="atan2 of two linear equations",
                              build=pair))
    for A, B, C in lin:
        def single(A=A, B=B, C=C):
            if B == 0 and A.is_number and A < 0:  # −cos θ = … reads better as cos θ = …
                A, C = -A, -C
            r2 = A**2 + B**2
            # A = B = C = 0 (a free joint, e.g. the wrist centre on axis 1): u = 0 and
            # θ = ±π/2, a finite choice; A = B = 0 ≠ C: u = ±inf, NaN (unreachable).
            u = -C / sp.sqrt(r2) if r2.is_number else -C / (sp.sqrt(r2) + 1e-300)
            expr = sp.atan2(B, A) + sigma * safe_acos(u)
            return expr, sp.count_ops(expr), None
        out.append(_Candidate(3, j, branch=True,
                              form="A cos θ + B sin θ = −C: atan2(B, A) ± acos", build=single))
    return out


def _rotation_pair(A1, B1, C1, A2, B2, C2) -> tuple | None:
    """The pair as a rotation, (A2, B2) = ±(−B1, A1): R(θ) takes (A1, ∓B1) to (−C1, −C2)
    up to scale, so θ = atan2(B1, A1) ± atan2(−C2, −C1) (mod 2π) — the angle of one
    vector less that of another, each of which may depend on fewer branch signs than θ
    (`Step.split`). (A1, B1, C1, C2, ±1), or None for another pair."""
    for sgn in (1, -1):
        if sp.expand(A2 + sgn * B1) == 0 and sp.expand(B2 - sgn * A1) == 0:
            return (A1, B1, C1, C2, sgn)
    return None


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
