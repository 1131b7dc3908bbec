"""Numeric evaluation of the maths layer's own sympy expressions.

The IK derivation decides signs and branch relations on reachable targets, so it needs
T(q) at random configurations. It evaluates its own symbolic FK (`fkine.fkine_sym`) with
`math`, printed by sympy's Python printer, which is much cheaper than lambdify; it never
uses the numpy reference, which belongs to the checks (`kingen.verify`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from ..model.values import Robot, joint_symbol
from .fkine import fkine_sym
from .guards import guard_math


class _Printer(PythonCodePrinter):
    """Python over `math`; symbols by `names`, guarded functions as calls to `guard_math`."""

    def __init__(self, names: dict[sp.Symbol, str]):
        super().__init__({"allow_unknown_functions": True, "fully_qualified_modules": True})
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return self._names.get(expr, expr.name)


ENV = {"math": math, **guard_math()}


def compile_lines(lines: Sequence[str], names: dict[sp.Symbol, str]) -> dict:
    """Run Python source made of `lines` (printed by `printer(names)`) and return its
    namespace (our own printed expressions only)."""
    env = dict(ENV)
    exec("\n".join(lines), env)  # noqa: S102 - our own printed expressions
    return env


def printer(names: dict[sp.Symbol, str]) -> _Printer:
    return _Printer(names)


def fast_function(args: Sequence[sp.Symbol], expr) -> Callable[[Sequence[float]], object]:
    """A Python function of the list `a` of values of `args` evaluating `expr` (or a list
    of expressions) with `math` and the guarded functions."""
    names = {s: f"a[{i}]" for i, s in enumerate(args)}
    p = _Printer(names)
    body = ("[" + ", ".join(p.doprint(e) for e in expr) + "]" if isinstance(expr, list)
            else p.doprint(expr))
    return compile_lines([f"def f(a):\n    return {body}"], names)["f"]


_poses: dict[str, Callable[[np.ndarray], np.ndarray]] = {}


def pose_function(robot: Robot) -> Callable[[np.ndarray], np.ndarray]:
    """Q (M, N) → T(q) (M, rows, cols) from the symbolic FK, constants substituted;
    built once per model content (the derivation's samples and its wrist-flip test
    both need it)."""
    key = robot.fingerprint()
    if key not in _poses:
        if len(_poses) > 32:
            _poses.clear()
        _poses[key] = _pose_function(robot)
    return _poses[key]


def _pose_function(robot: Robot) -> Callable[[np.ndarray], np.ndarray]:
    T = fkine_sym(robot)
    f = fast_function([joint_symbol(j) for j in range(robot.n)], list(T))
    shape = T.shape

    def poses(Q: np.ndarray) -> np.ndarray:
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        return np.array([f(q) for q in Q.tolist()], dtype=float).reshape(len(Q), *shape)
    return poses
