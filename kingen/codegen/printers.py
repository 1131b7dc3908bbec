"""Expression printers for the emitted languages: small subclasses of sympy's printers.

Only what the languages need differently is overridden: how inputs and temporaries
are named, and how numbers print (shortest round-trip decimal, always floating point
so C never mixes int and double).
"""

from __future__ import annotations

import numpy as np
import sympy as sp
from sympy.codegen.ast import float32, real
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

from ..model.bounds import finite_in
from ..model.errors import CodegenError


def _refuse(value: object, real: str) -> CodegenError:
    """The error for a number that has no finite literal in `real` (C would read `inf` as
    an undeclared name, Python raise NameError): never emit it."""
    return CodegenError(f"internal error: the constant {value} is not finite in {real} and "
                        "has no literal: expected finite constants (kingen refuses to emit "
                        "code that cannot compile; please report this)")


def float_literal(value: float) -> str:
    """Shortest decimal that reads back as the same double, with a '.' or an exponent."""
    if not finite_in(float(value), "double"):
        raise _refuse(value, "double")
    text = repr(float(value))
    return text if any(ch in text for ch in ".en") else text + ".0"


class _Names:
    """Mixin: print input symbols as array elements, numbers as float literals."""

    def __init__(self, names: dict[sp.Symbol, str], settings: dict | None = None):
        # Terms print in sympy's canonical argument order (deterministic): sorting them
        # for display (`order=None`) was a third of rendering for long chains.
        super().__init__({"order": "none"} | (settings or {}))  # type: ignore[call-arg]
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return self._names.get(expr, expr.name)

    def _print_Float(self, expr: sp.Float) -> str:
        return float_literal(float(expr))

    def _print_Integer(self, expr: sp.Integer) -> str:
        return float_literal(float(expr))

    def _print_Rational(self, expr: sp.Rational) -> str:
        return float_literal(float(expr))

    def _print_Infinity(self, expr) -> str:  # sympy would print HUGE_VAL or float('inf')
        raise _refuse(expr, "any precision")

    _print_NegativeInfinity = _print_Infinity
    _print_ComplexInfinity = _print_Infinity

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 2 <= int(exp) <= 4:
            b = self.parenthesize(base, 100)  # type: ignore[attr-defined]
            return "*".join([b] * int(exp))
        if exp == -1:
            return f"1.0/{self.parenthesize(base, 100)}"  # type: ignore[attr-defined]
        return super()._print_Pow(expr)  # type: ignore[misc]


class _Guards:
    """Printing of kingen.ir's guarded functions as conditional expressions."""

    def _cond(self, c: str, a: str, b: str) -> str:
        raise NotImplementedError

    def _nan(self) -> str:
        raise NotImplementedError

    def _fn(self, name: str) -> str:
        return name

    def _print_acos_clamped(self, expr) -> str:
        u, tol = (self._print(a) for a in expr.args)
        acos, fmin, fmax, fabs = (self._fn(n) for n in ("acos", "fmin", "fmax", "fabs"))
        one = self._print(sp.Float(1.0))
        return self._cond(f"{fabs}({u}) <= {one} + ({tol})",
                          f"{acos}({fmin}({fmax}({u}, -{one}), {one}))", self._nan())

    def _print_sqrt_clamped(self, expr) -> str:
        x, tol = (self._print(a) for a in expr.args)
        sqrt, fmax = self._fn("sqrt"), self._fn("fmax")
        zero = self._print(sp.Float(0.0))
        return self._cond(f"{x} >= -({tol})", f"{sqrt}({fmax}({x}, {zero}))", self._nan())

    def _print_div_or(self, expr) -> str:
        num, den, default = (self._print(a) for a in expr.args)
        return self._cond(f"{den} != {self._print(sp.Float(0.0))}", f"({num})/({den})", default)

    def _print_residue_or(self, expr) -> str:
        x2, tol, v, w = (self._print(a) for a in expr.args)
        return self._cond(f"{x2} > ({tol})", v, w)

    def _print_clamp_unit(self, expr) -> str:
        u, tol = (self._print(a) for a in expr.args)
        fabs = self._fn("fabs")
        one = self._print(sp.Float(1.0))
        clamped = self._cond(f"{u} < -{one}", f"-{one}", self._cond(f"{u} > {one}", one, u))
        return self._cond(f"{fabs}({u}) <= {one} + ({tol})", clamped, self._nan())

    POLY4 = "_kg_poly4"  # the quartic's helpers: <POLY4>_crit, <POLY4>_root<POLY4_SUFFIX>
    POLY4_SUFFIX = ""

    def _print_poly4_crit(self, expr) -> str:
        """A critical point of a monic quartic: the file's helper (templates)."""
        return f"{self.POLY4}_crit{self.POLY4_SUFFIX}({', '.join(map(self._print, expr.args))})"

    def _print_poly4_root(self, expr) -> str:
        """The k-th real root of a monic quartic: the file's helper (templates)."""
        return f"{self.POLY4}_root{self.POLY4_SUFFIX}({', '.join(map(self._print, expr.args))})"

    def _print_wrap_angle(self, expr) -> str:
        x = self._print(expr.args[0])
        pi, two = self._print(sp.Float(3.141592653589793)), self._print(sp.Float(6.283185307179586))
        return self._cond(f"{x} > {pi}", f"{x} - {two}",
                          self._cond(f"{x} <= -{pi}", f"{x} + {two}", x))


class CPrinter(_Guards, _Names, C99CodePrinter):
    """C99 expressions over `double`. atan2 prints as the file's `kg_atan2` (atan2 from
    atan, templates/c/source.c.j2: glibc's atan2 costs twice its atan)."""

    ATAN2 = "kg_atan2"
    POLY4 = "kg_poly4"

    def _print_atan2(self, expr) -> str:
        y, x = (self._print(a) for a in expr.args)
        return f"{self.ATAN2}({y}, {x})"

    def _cond(self, c: str, a: str, b: str) -> str:
        return f"(({c}) ? ({a}) : ({b}))"

    def _nan(self) -> str:
        return "(double)NAN"

    def _print_NaN(self, expr) -> str:
        return self._nan()  # C's NAN is a float constant: cast where the type is double

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:
        """Inline nested conditionals: ``((c1) ? (e1) : ((c2) ? (e2) : (e3)))``."""
        *pairs, (last, cond) = expr.args
        if cond is not sp.true:
            raise ValueError("Piecewise needs a final (expr, True) branch")
        out = self._print(last)
        for e, c in reversed(pairs):
            out = f"(({self._print(c)}) ? ({self._print(e)}) : ({out}))"
        return out


def float32_literal(value: float) -> str:
    """Shortest decimal (≤ 9 digits) that reads back as the same float, with an F suffix."""
    if not finite_in(float(value), "float"):
        raise _refuse(value, "float")
    v = np.float32(value)
    with np.errstate(over="ignore"):  # a candidate just above FLT_MAX reads back as inf
        for digits in range(1, 10):
            text = f"{float(v):.{digits}g}"
            if np.float32(float(text)) == v:
                break
    if not any(ch in text for ch in ".en"):
        text += ".0"
    return text + "F"


class CFloatPrinter(CPrinter):
    """C99 expressions over `float`: `sinf`, `F` literals, no promotion to double."""

    FLOAT_CLAMP = 1e-5  # clamping tolerances scaled to float (eps 1.2e-7)

    def __init__(self, names: dict[sp.Symbol, str]):
        super().__init__(names, {"type_aliases": {real: float32}})

    def _print_Float(self, expr: sp.Float) -> str:
        return float32_literal(float(expr))

    _print_Integer = _print_Float
    _print_Rational = _print_Float

    def _nan(self) -> str:
        return "NAN"

    def _fn(self, name: str) -> str:
        return name + "f"

    def _print_acos_clamped(self, expr) -> str:
        return super()._print_acos_clamped(expr.func(expr.args[0], sp.Float(self.FLOAT_CLAMP)))

    def _print_clamp_unit(self, expr) -> str:
        return super()._print_clamp_unit(expr.func(expr.args[0], sp.Float(self.FLOAT_CLAMP)))

    def _print_sqrt_clamped(self, expr) -> str:
        x, tol = expr.args
        return super()._print_sqrt_clamped(expr.func(x, tol * self.FLOAT_CLAMP / 1e-10))

    def _print_residue_or(self, expr) -> str:
        # a squared norm's residue: the tolerance scaled by the square of the precision ratio
        x2, tol, v, w = expr.args
        return super()._print_residue_or(expr.func(x2, tol * (self.FLOAT_CLAMP / 1e-10) ** 2,
                                                   v, w))

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, exp = expr.as_base_exp()
        if exp == sp.Rational(1, 2):
            return f"sqrtf({self._print(base)})"
        if exp == -sp.Rational(1, 2):
            return f"1.0F/sqrtf({self._print(base)})"
        if exp == -1:  # a float reciprocal (1.0/x would promote to double)
            return f"1.0F/{self.parenthesize(base, 100)}"  # type: ignore[attr-defined]
        return super()._print_Pow(expr)


class PythonPrinter(_Guards, _Names, PythonCodePrinter):
    """Scalar Python using only `math`."""

    def _cond(self, c: str, a: str, b: str) -> str:
        return f"(({a}) if ({c}) else ({b}))"

    def _nan(self) -> str:
        return "math.nan"

    def _fn(self, name: str) -> str:
        return {"fmin": "min", "fmax": "max", "fabs": "abs"}.get(name, f"math.{name}")


class NumPyBatchPrinter(_Guards, _Names, NumPyPrinter):
    """Vectorised Python over numpy arrays (one joint per row of `q`)."""

    POLY4_SUFFIX = "_batch"

    def _cond(self, c: str, a: str, b: str) -> str:
        return f"numpy.where({c}, {a}, {b})"

    def _nan(self) -> str:
        return "numpy.nan"

    def _fn(self, name: str) -> str:
        return {"fmin": "numpy.minimum", "fmax": "numpy.maximum", "fabs": "numpy.abs",
                "acos": "numpy.arccos"}.get(name, f"numpy.{name}")

    def __init__(self, names: dict[sp.Symbol, str]):
        super().__init__(names, {"fully_qualified_modules": True})
