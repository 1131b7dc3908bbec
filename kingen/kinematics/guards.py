"""Guarded functions: acos, sqrt and division that are defined at the workspace boundary.

The closed-form IK uses them where rounding may push an argument just outside the
domain (|u| = 1 + 1e-16 at a fully stretched arm). Each is an opaque sympy function
(no automatic simplification) that every language's printer spells out, and that
`guard_math` evaluates in Python.
"""

from __future__ import annotations

import itertools
import math

import sympy as sp


class acos_clamped(sp.Function):  # noqa: N801 - printed as a function name
    """acos(u) for |u| ≤ 1 + tol (clamped to ±1 at the workspace boundary), NaN beyond.

    Arguments: (u, tol). Opaque to sympy (no automatic simplification), printed by each
    language's printer."""

    nargs = 2

    def _eval_evalf(self, prec):
        return _numeric(self, prec)

    def _sympystr(self, printer):
        return f"acos({printer._print(self.args[0])})"

    def _latex(self, printer):
        return rf"\arccos\left({printer._print(self.args[0])}\right)"


class sqrt_clamped(sp.Function):  # noqa: N801
    """sqrt(x) for x ≥ −tol (0 for the rounding residue below 0), NaN below.

    Arguments: (x, tol)."""

    nargs = 2

    def _eval_evalf(self, prec):
        return _numeric(self, prec)

    def _sympystr(self, printer):
        return f"sqrt({printer._print(self.args[0])})"

    def _latex(self, printer):
        return rf"\sqrt{{{printer._print(self.args[0])}}}"


class wrap_angle(sp.Function):  # noqa: N801
    """An angle in (−3π, 3π] wrapped to (−π, π]."""

    nargs = 1

    def _eval_evalf(self, prec):
        return _numeric(self, prec)

    def _sympystr(self, printer):
        return f"wrap({printer._print(self.args[0])})"

    def _latex(self, printer):
        return rf"\operatorname{{wrap}}\left({printer._print(self.args[0])}\right)"


def _numeric(f: sp.Function, prec: int) -> sp.Expr | None:
    """evalf of a guarded function with numeric arguments (constant folding)."""
    if not all(a.is_number for a in f.args):
        return None
    value = guard_math()[type(f).__name__](*(float(a.evalf(prec)) for a in f.args))
    return sp.nan if value != value else sp.Float(value, 30)


class div_or(sp.Function):  # noqa: N801
    """num/den, or `default` where den is 0 (the direction of a zero vector)."""

    nargs = 3

    def _eval_evalf(self, prec):
        return _numeric(self, prec)


class clamp_unit(sp.Function):  # noqa: N801
    """u clamped to [−1, 1] for |u| ≤ 1 + tol, NaN beyond: cos(acos_clamped(u, tol))."""

    nargs = 2

    def _eval_evalf(self, prec):
        return _numeric(self, prec)


class residue_or(sp.Function):  # noqa: N801
    """v, or the fallback w where x2 ≤ tol: x2 is a squared norm that is rounding residue
    of zero there (a singular direction, replaced by a chosen one).

    Arguments: (x2, tol, v, w)."""

    nargs = 4

    def _eval_evalf(self, prec):
        return _numeric(self, prec)


class poly4_crit(sp.Function):  # noqa: N801
    """The j-th real root (0-based, ascending) of p'(t) for the monic quartic
    p(t) = t⁴ + b3 t³ + b2 t² + b1 t + b0, NaN if p' has fewer (or a b is not finite):
    the roots of p'' (closed form) split [−R, R], R the Cauchy bound of p, into
    intervals where p' is monotone; the j-th that brackets a root is solved by Newton
    steps safeguarded by bisection (bounded work, `POLY4_ITERATIONS`).

    Arguments: (j, b3, b2, b1, b0)."""

    nargs = 5

    def _eval_evalf(self, prec):
        return _numeric(self, prec)

    def _sympystr(self, printer):
        j, *b = (printer._print(a) for a in self.args)
        return f"crit{j}({', '.join(b)})"


class poly4_root(sp.Function):  # noqa: N801
    """The k-th real root (0-based, ascending) of the monic quartic p(t) = t⁴ + b3 t³ +
    b2 t² + b1 t + b0, NaN if it has fewer, given its critical points x0 ≤ x1 ≤ x2
    (`poly4_crit`, NaN for missing ones): p is monotone between consecutive points of
    −R, x0, x1, x2, R; the k-th interval that brackets a root is solved (Newton steps
    safeguarded by bisection). A critical point where |p| is rounding residue (at most
    `POLY4_TANGENT` of its scale) counts as a double root, on both of its intervals.

    Arguments: (k, b3, b2, b1, b0, x0, x1, x2)."""

    nargs = 8

    def _eval_evalf(self, prec):
        return _numeric(self, prec)

    def _sympystr(self, printer):
        k, *b = (printer._print(a) for a in self.args)
        return f"root{k}({', '.join(b[:4])})"

    def _latex(self, printer):
        k, *b = (printer._print(a) for a in self.args)
        return rf"\operatorname{{root}}_{{{k}}}\left({', '.join(b[:4])}\right)"


POLY4_TANGENT = 1e-12  # |p| at a critical point, relative to its scale: a double root
# the same for float: a few ulp (a looser one merges roots 0.04 apart, 3e-4 m off)
POLY4_TANGENT_FLOAT = 5e-7
# a Newton step this small relative to the root (4 ulp) ends the iteration
POLY4_STEP = 8.9e-16
POLY4_STEP_FLOAT = 4.8e-7
POLY4_ITERATIONS = 100  # Newton/bisection steps per root at most (bisection alone: 2R/2^100)


def _monic(b3: float, b2: float, b1: float, b0: float):
    """p, p', p'' of the monic quartic and its Cauchy bound R."""
    def p(t):
        return (((t + b3) * t + b2) * t + b1) * t + b0

    def dp(t):
        return ((4.0 * t + 3.0 * b3) * t + 2.0 * b2) * t + b1

    def ddp(t):
        return (12.0 * t + 6.0 * b3) * t + 2.0 * b2

    return p, dp, ddp, 1.0 + max(abs(b3), abs(b2), abs(b1), abs(b0))


def _has_root(flo: float, fhi: float) -> bool:
    return flo == 0.0 or fhi == 0.0 or (flo < 0.0) != (fhi < 0.0)


def crit4(j: float, b3: float, b2: float, b1: float, b0: float) -> float:
    """`poly4_crit`."""
    if not all(math.isfinite(v) for v in (b3, b2, b1, b0)):
        return math.nan
    _, dp, ddp, big = _monic(b3, b2, b1, b0)
    ends = [-big]
    disc = 36.0 * b3 * b3 - 96.0 * b2
    if disc > 0.0:
        s = math.sqrt(disc)
        ends += [min(max((-6.0 * b3 - s) / 24.0, -big), big),
                 min(max((-6.0 * b3 + s) / 24.0, -big), big)]
    ends.append(big)
    n = 0
    for lo, hi in itertools.pairwise(ends):
        flo, fhi = dp(lo), dp(hi)
        if _has_root(flo, fhi):
            if n == j:
                return _bracketed(dp, ddp, lo, hi, flo, fhi)
            n += 1
    return math.nan


def root4(k: float, b3: float, b2: float, b1: float, b0: float, x0: float, x1: float,
          x2: float, tangent: float = POLY4_TANGENT) -> float:
    """`poly4_root`."""
    if not all(math.isfinite(v) for v in (b3, b2, b1, b0)):
        return math.nan
    p, dp, ddp, big = _monic(b3, b2, b1, b0)
    pts = [-big] + [x for x in (x0, x1, x2) if not math.isnan(x)] + [big]
    fv = [p(x) for x in pts]
    for i in range(1, len(pts) - 1):
        a = abs(pts[i])
        if abs(fv[i]) <= tangent * ((((a + abs(b3)) * a + abs(b2)) * a + abs(b1)) * a
                                    + abs(b0)):
            fv[i] = 0.0
    n = 0
    last = len(pts) - 2
    for i in range(len(pts) - 1):
        if _has_root(fv[i], fv[i + 1]):
            if n == k:
                start = math.nan
                if last > 0 and i in (0, last):
                    # an outer interval: from the parabola at its critical point (p''
                    # > 0 there), which p outgrows: Newton then converges from outside
                    xc = pts[1] if i == 0 else pts[last]
                    h = ddp(xc)
                    if h > 0.0:
                        d = math.sqrt(max(-2.0 * p(xc) / h, 0.0))
                        start = xc - d if i == 0 else xc + d
                return _bracketed(p, dp, pts[i], pts[i + 1], fv[i], fv[i + 1], start)
            n += 1
    return math.nan


def poly4_roots(c4: float, c3: float, c2: float, c1: float, c0: float) -> list[float]:
    """The real roots of c4 t⁴ + … + c0, ascending, a double root twice (`poly4_root`)."""
    if c4 == 0.0:
        return []
    b = [c / c4 for c in (c3, c2, c1, c0)]
    x = [crit4(j, *b) for j in range(3)]
    out = [root4(k, *b, *x) for k in range(4)]
    return [v for v in out if not math.isnan(v)]


def _bracketed(f, df, lo: float, hi: float, flo: float, fhi: float,
               start: float = math.nan) -> float:
    """The root of f, monotone on [lo, hi] where f(lo), f(hi) bracket zero: Newton
    steps from the secant point of the bracket, bisection where a step leaves the
    bracket, at most POLY4_ITERATIONS."""
    if flo == 0.0:
        return lo
    if fhi == 0.0:
        return hi
    neg, pos = (lo, hi) if flo < 0.0 else (hi, lo)
    x = start if lo < start < hi else lo - flo * ((hi - lo) / (fhi - flo))  # else the secant
    if not lo < x < hi:
        x = 0.5 * (lo + hi)
    for _ in range(POLY4_ITERATIONS):
        fx = f(x)
        if fx == 0.0:
            return x
        if fx < 0.0:
            neg = x
        else:
            pos = x
        d = df(x)
        xn = x - fx / d if d != 0.0 else x
        if d != 0.0 and abs(xn - x) <= POLY4_STEP * abs(x):
            return xn  # converged: a Newton step within a few ulp (before the bracket test)
        if not min(neg, pos) < xn < max(neg, pos):
            xn = 0.5 * (neg + pos)
        if xn == x or xn == neg or xn == pos:
            return xn
        x = xn
    return x


def guard_math(nan: float = float("nan")) -> dict:
    """Python implementations of the guarded functions (for numeric evaluation)."""

    def acos_c(u, tol):
        return math.acos(min(max(u, -1.0), 1.0)) if abs(u) <= 1 + tol else nan

    def sqrt_c(x, tol):
        return math.sqrt(max(x, 0.0)) if x >= -tol else nan

    def wrap(x):
        return x - 2 * math.pi if x > math.pi else x + 2 * math.pi if x <= -math.pi else x

    def div(num, den, default):
        return num / den if den != 0 else default

    def clamp(u, tol):
        return min(max(u, -1.0), 1.0) if abs(u) <= 1 + tol else nan

    def residue(x2, tol, v, w):
        return v if x2 > tol else w

    return {"acos_clamped": acos_c, "sqrt_clamped": sqrt_c, "wrap_angle": wrap,
            "div_or": div, "clamp_unit": clamp, "residue_or": residue, "poly4_crit": crit4,
            "poly4_root": root4}
