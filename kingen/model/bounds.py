"""Bounds on the numbers of a model, and finiteness of constants in a target precision.

Every number a model gives — a length, an offset, an angle, a parameter, a joint limit, a
named configuration — must be finite and at most `MAX_MAGNITUDE` (1e6) in magnitude, with
its named constants substituted. That keeps every single value finite in `float` too and
the products the kinematics forms of them (squares in the IK, sums along the chain) well
inside a double. Constants the derivation folds from several values (e.g. 1/a² of a tiny
`a`) are checked against the target precision with `finite_in` once the code is lowered.
"""

from __future__ import annotations

import functools
import math

import sympy as sp

from .expr import ExprError, check_finite

MAX_MAGNITUDE = 1e6  # model units for lengths, radians for angles
# The smallest magnitude that rounds to infinity in IEEE binary32 (FLT_MAX + half an ulp).
_FLOAT_OVERFLOW = 2.0 ** 128 - 2.0 ** 103
_BOUND_HINT = ("expected a magnitude of at most 1e6 (lengths in model units, angles in "
               "radians)")


@functools.lru_cache(maxsize=8192)
def _float30(value: sp.Expr) -> float:
    return float(value.evalf(30))


def check_value(value: sp.Expr, values: dict[sp.Symbol, sp.Expr] | None, column: int
                ) -> sp.Expr:
    """`value` if it is finite and bounded by `MAX_MAGNITUDE`, its named constants taken
    from `values`; else an `ExprError` at `column`. A value whose names have no values
    (an ETS given on the command line) is checked where it is given them."""
    what = "value"
    numeric = value
    key: tuple = (value,)
    if value.free_symbols:
        if not values:
            return value
        key = (value, *((s, values.get(s)) for s in sorted(value.free_symbols, key=str)))
        if key in _PASSED:
            return value
        numeric = value.xreplace(values)
        what = "the value with its parameters substituted"
    elif key in _PASSED:
        return value
    check_finite(numeric, column, what)
    if numeric.is_number:
        x = _float30(numeric)  # a finite real double: checked just above
        if abs(x) > MAX_MAGNITUDE:
            raise ExprError(f"{what} {x:.6g} is out of range: {_BOUND_HINT}", column)
    if len(_PASSED) >= _PASSED_KEEP:
        _PASSED.clear()
    _PASSED.add(key)
    return value


# The (value, its parameters' values) that passed `check_value`: the check depends on
# nothing else, and a model file, or the same table written in both DH conventions,
# repeats them; a check costs ~0.1 ms (sympy's substitution and finiteness tests).
_PASSED: set[tuple] = set()
_PASSED_KEEP = 16384


def finite_in(value: float, real: str) -> bool:
    """Whether the double `value` is finite in `real` ("double" or "float") once rounded."""
    if not math.isfinite(value):
        return False
    return real != "float" or abs(value) < _FLOAT_OVERFLOW


__all__ = ["MAX_MAGNITUDE", "check_value", "finite_in"]
