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


class poly4_root(sp.Function):  # noqa: N801
    """The k-th real root (0-based, ascending) of c4 t⁴ + c3 t³ + c2 t² + c1 t + c0, NaN
    if it has fewer than k + 1 (or c4 = 0). Bounded work: the roots of p'' in closed form
    split [−R, R] (R the Cauchy bound) into intervals where p' is monotone, each root of
    p' is bracketed there, and each root of p between consecutive critical points, found
    by Newton steps safeguarded by bisection (`poly4_roots`); a critical point where
    |p| is rounding residue (≤ `POLY4_TANGENT` of its scale) is a double root.

    Arguments: (k, c4, c3, c2, c1, c0)."""

    nargs = 6

    def _eval_evalf(self, prec):
        return _numeric(self, prec)

    def _sympystr(self, printer):
        k, *c = (printer._print(a) for a in self.args)
        return f"root{k}({', '.join(c)})"

    def _latex(self, printer):
        k, *c = (printer._print(a) for a in self.args)
        return rf"\operatorname{{root}}_{{{k}}}\left({', '.join(c)}\right)"


POLY4_TANGENT = 1e-12  # |p| at a critical point, relative to its scale: a double root
POLY4_ITERATIONS = 100  # Newton/bisection steps per root at most (bisection alone: 2R/2^100)


def poly4_roots(c4: float, c3: float, c2: float, c1: float, c0: float,
                tangent: float = POLY4_TANGENT) -> list[float]:
    """The real roots of the quartic, ascending, a double root twice (see `poly4_root`)."""
    vals = (c4, c3, c2, c1, c0)
    if c4 == 0 or not all(math.isfinite(v) for v in vals):
        return []
    b3, b2, b1, b0 = c3 / c4, c2 / c4, c1 / c4, c0 / c4
    big = 1.0 + max(abs(b3), abs(b2), abs(b1), abs(b0))

    def p(t):
        return (((t + b3) * t + b2) * t + b1) * t + b0

    def dp(t):
        return ((4.0 * t + 3.0 * b3) * t + 2.0 * b2) * t + b1

    def ddp(t):
        return (12.0 * t + 6.0 * b3) * t + 2.0 * b2

    def scale(t):
        a = abs(t)
        return (((a + abs(b3)) * a + abs(b2)) * a + abs(b1)) * a + abs(b0)

    # p'' = 12 t² + 6 b3 t + 2 b2: its roots split [−R, R] where p' is monotone
    ends = [-big]
    disc = 36.0 * b3 * b3 - 96.0 * b2
    if disc > 0.0:
        s = math.sqrt(disc)
        ends += [min(max((-6.0 * b3 - s) / 24.0, -big), big),
                 min(max((-6.0 * b3 + s) / 24.0, -big), big)]
    ends.append(big)
    crit = []
    for lo, hi in itertools.pairwise(ends):
        x = _bracketed(dp, ddp, lo, hi, dp(lo), dp(hi))
        if x is not None:
            crit.append(x)
    pts = [-big] + crit + [big]
    fv = [p(x) for x in pts]
    for i in range(1, len(pts) - 1):  # a tangency lost to rounding: a double root there
        if abs(fv[i]) <= tangent * scale(pts[i]):
            fv[i] = 0.0
    out = []
    for i in range(len(pts) - 1):
        x = _bracketed(p, dp, pts[i], pts[i + 1], fv[i], fv[i + 1])
        if x is not None:
            out.append(x)
    return out


def _bracketed(f, df, lo: float, hi: float, flo: float, fhi: float) -> float | None:
    """The root of f, monotone on [lo, hi], if f(lo), f(hi) bracket zero: Newton steps,
    bisection where a step leaves the bracket, at most POLY4_ITERATIONS."""
    if flo == 0.0:
        return lo
    if fhi == 0.0:
        return hi
    if (flo < 0.0) == (fhi < 0.0):
        return None
    neg, pos = (lo, hi) if flo < 0.0 else (hi, lo)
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

    def root(k, c4, c3, c2, c1, c0):
        r = poly4_roots(c4, c3, c2, c1, c0)
        k = int(k)
        return r[k] if 0 <= k < len(r) else nan

    return {"acos_clamped": acos_c, "sqrt_clamped": sqrt_c, "wrap_angle": wrap,
            "div_or": div, "clamp_unit": clamp, "residue_or": residue, "poly4_root": root}
