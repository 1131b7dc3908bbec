"""Expression printers for the emitted languages: small subclasses of sympy's printers.

Only what the languages need differently is overridden: how inputs and temporaries
are named, and how numbers print (shortest round-trip decimal, always floating point
so C never mixes int and double).
"""

from __future__ import annotations

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter


def float_literal(value: float) -> str:
    """Shortest decimal that reads back as the same double, with a '.' or an exponent."""
    text = repr(float(value))
    return text if any(ch in text for ch in ".en") else text + ".0"


class _Names:
    """Mixin: print input symbols as array elements, numbers as float literals."""

    def __init__(self, names: dict[sp.Symbol, str], settings: dict | None = None):
        super().__init__(settings or {})  # type: ignore[call-arg]
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return self._names.get(expr, expr.name)

    def _print_Float(self, expr: sp.Float) -> str:
        return float_literal(float(expr))

    def _print_Integer(self, expr: sp.Integer) -> str:
        return float_literal(float(expr))

    def _print_Rational(self, expr: sp.Rational) -> str:
        return float_literal(float(expr))

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 2 <= int(exp) <= 4:
            b = self.parenthesize(base, 100)  # type: ignore[attr-defined]
            return "*".join([b] * int(exp))
        if exp == -1:
            return f"1.0/{self.parenthesize(base, 100)}"  # type: ignore[attr-defined]
        return super()._print_Pow(expr)  # type: ignore[misc]


class CPrinter(_Names, C99CodePrinter):
    """C99 expressions over `double`."""


class PythonPrinter(_Names, PythonCodePrinter):
    """Scalar Python using only `math`."""


class NumPyBatchPrinter(_Names, NumPyPrinter):
    """Vectorised Python over numpy arrays (one joint per row of `q`)."""

    def __init__(self, names: dict[sp.Symbol, str]):
        super().__init__(names, {"fully_qualified_modules": True})
