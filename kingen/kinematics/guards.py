"""Guarded functions: acos, sqrt and division that are defined at the workspace boundary.

The closed-form IK uses them where rounding may push an argument just outside the
domain (|u| = 1 + 1e-16 at a fully stretched arm). Each is an opaque sympy function
(no automatic simplification) that every language's printer spells out, and that
`guard_math` evaluates in Python.
"""

from __future__ import annotations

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
            "div_or": div, "clamp_unit": clamp, "residue_or": residue}
