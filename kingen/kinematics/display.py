"""Expressions made readable for people (notebooks, `_repr_latex_`): not for code.

The derived steps carry what generated code needs and a reader does not: guard terms
(``+ 1e-300`` that keeps a denominator nonzero), ``1.0·px`` from decimal lengths, and
15-digit decimals. `readable` drops the guards, makes decimals that are small rationals
or rational multiples of π exact, and rounds the rest to a few significant digits.
"""

from __future__ import annotations

import math

import sympy as sp
from sympy.printing.latex import LatexPrinter

GUARD = 1e-200  # constants this small are guards added to denominators


def _number(x: float, digits: int) -> sp.Expr:
    if abs(x) < GUARD:
        return sp.S.Zero
    for den in (1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20, 24, 100, 1000):
        num = round(x * den)
        if abs(num - x * den) <= 1e-12 * max(1.0, abs(x * den)):
            return sp.Rational(num, den)
    c = x / math.pi
    for den in (1, 2, 3, 4, 6, 8, 12, 24, 180):
        num = round(c * den)
        if num and abs(num - c * den) <= 1e-12 * max(1.0, abs(c * den)):
            return sp.pi * sp.Rational(num, den)
    return sp.Float(float(f"{x:.{digits}g}"), digits)


def readable(expr: sp.Expr, digits: int = 6) -> sp.Expr:
    """`expr` with guard terms dropped and its decimals made exact where they are small
    rationals or rational multiples of π, else rounded to `digits` significant digits."""
    expr = sp.sympify(expr)
    return expr.xreplace({f: _number(float(f), digits) for f in expr.atoms(sp.Float)})


class ReadableLatex(LatexPrinter):
    """sympy's LaTeX printer with the textbook's spellings: ``\\arccos``, ``atan2(y, x)``
    as an operator name, and point coordinates subscripted (``px`` → ``p_{x}``)."""

    def __init__(self, settings: dict | None = None) -> None:
        super().__init__({"inv_trig_style": "full", **(settings or {})})

    def _print_Symbol(self, expr: sp.Symbol, style: str = "plain") -> str:
        name = expr.name
        if len(name) == 2 and name[1] in "xyz" and name[0].isalpha():
            return f"{name[0]}_{{{name[1]}}}"
        return super()._print_Symbol(expr, style)

    def _print_atan2(self, expr: sp.atan2) -> str:
        y, x = (self._print(a) for a in expr.args)
        return rf"\operatorname{{atan2}}\left({y}, {x}\right)"


def latex(expr: sp.Expr) -> str:
    """`expr` as LaTeX for reading (see `ReadableLatex`)."""
    return ReadableLatex().doprint(expr)


def latex_block(lines: list[str]) -> str:
    """Lines of LaTeX equations as one displayed block (for `_repr_latex_`)."""
    return "$$\\begin{aligned}" + " \\\\ ".join(
        line.replace(" = ", " &= ", 1) for line in lines) + "\\end{aligned}$$"
