"""Numeric evaluation of sympy constants with numpy: names from a mapping of floats or
arrays (vectorised over samples), functions as numpy's. Much cheaper than `evalf`."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import sympy as sp

from .errors import ModelError

_FCACHE: dict[sp.Basic, float] = {}


def constant(e: sp.Expr) -> float:
    """float(e) for a symbol-free expression, cached (float() on sympy is slow)."""
    v = _FCACHE.get(e)
    if v is None:
        if len(_FCACHE) > 20000:
            _FCACHE.clear()
        v = _FCACHE[e] = float(e)
    return v


NUMPY_FUNCTIONS: dict[type, Callable] = {
    sp.cos: np.cos, sp.sin: np.sin, sp.tan: np.tan, sp.acos: np.arccos, sp.asin: np.arcsin,
    sp.atan: np.arctan, sp.atan2: np.arctan2, sp.exp: np.exp, sp.log: np.log, sp.Abs: np.abs,
}


def evaluate(e, env: dict):
    """Evaluate a sympy expression with numpy, symbols from `env` (floats or arrays)."""
    if isinstance(e, (int, float)):
        return float(e)
    if e.is_Symbol:
        return env[e]
    if e.is_Number or e.is_NumberSymbol:
        return constant(e)
    if e.is_Add:
        out = 0.0
        for a in e.args:
            out = out + evaluate(a, env)
        return out
    if e.is_Mul:
        out = 1.0
        for a in e.args:
            out = out * evaluate(a, env)
        return out
    if e.is_Pow:
        return np.power(evaluate(e.base, env), evaluate(e.exp, env))
    f = NUMPY_FUNCTIONS.get(e.func)
    if f is None:
        if e.is_number:
            return constant(e)
        raise ModelError(f"cannot evaluate {e} numerically")
    return f(*(evaluate(a, env) for a in e.args))
