"""Lowering of the free-joint class (`kinematics.ikine.free`): `ikine_free(T, qfree, q)`,
every configuration for one value of the free joint, and `ikine_nearest(T, q_prev, q)`,
which searches the free joint near q_prev[K] with a bounded number of `ikine_free` calls.
Two free joints (8-joint arms): `ikine_free(T, qfree[2], q)` only. No `ikine_nearest` for
them: the 1-D search below would become a 2-D one (the 11 offsets squared, 121 calls of
ikine_free before any refinement, and golden section has no 2-D counterpart that keeps the
bracket), so it is not emitted; callers who track a path hold the free joints at their
previous values instead (`kingen.traj.ikine_path` does).

The search of `ikine_nearest` (the templates implement it, C and Python alike), with
d(qf) the least squared distance to q_prev over the rows of ikine_free(T, qf) within the
limits (revolute joints unwrapped by 2π toward q_prev, as the other classes'
ikine_nearest), +inf where none:

1. d at qf = q_prev[K] + o for the offsets `OFFSETS` (rad), len(OFFSETS) calls;
2. golden-section refinement of d on the interval between the neighbours of the best
   offset, `GOLDEN` iterations (one call each, two to start);
3. one parabolic step through the better inner point of the last bracket and its two
   neighbours (one call), kept if it is better: golden section alone leaves qf within
   the bracket's width (~1e-4 rad), the parabola brings it to ~1e-8 rad where d is
   smooth.

At most `max_calls()` calls of ikine_free; the least d seen wins (ties: the first).
"""

from __future__ import annotations

import sympy as sp

from ...kinematics.ikine import algebraic_trig
from ...kinematics.ikine.solution import (
    QFREE_PAIR,
    TARGET_DOC,
    Solution,
    config_letters,
    joint_values,
    sigma_bits,
)
from .. import ir
from .fkine import fold_all
from .ikine import _definitions  # one renaming of steps per configuration for both

# offsets (rad) of the free joint from q_prev[K] tried first, in order; sorted copy brackets
OFFSETS = (0.0, -0.001, 0.001, -0.01, 0.01, -0.05, 0.05, -0.2, 0.2, -0.6, 0.6)
GOLDEN = 16  # golden-section iterations: the bracket shrinks by 0.618^15 ≈ 7e-4


def max_calls() -> int:
    """The most ikine_free calls one ikine_nearest makes."""
    return len(OFFSETS) + 2 + (GOLDEN - 1) + 1


def free_functions(sol: Solution) -> list[ir.Function]:
    """`ikine_free` (all configurations at the given qfree) and its `ikine_nearest`."""
    robot = sol.robot
    sol = algebraic_trig(sol)
    tarr = ir.Array("T", (4, 4), TARGET_DOC[sol.target])
    seen: dict[sp.Symbol, sp.Expr] = {}
    rows: list[sp.Expr] = []
    by_bits: dict[int, list[sp.Expr]] = {}
    steps_memo: dict = {}  # the configurations share most substituted steps
    for bits in range(sol.nsol):
        defs, names = _definitions(sol, bits, memo=steps_memo)
        for sym, e in defs:
            seen.setdefault(sym, e)
        vals = joint_values(sol, bits)
        by_bits[bits] = [vals[j].xreplace(names) for j in range(robot.n)]
    for cfg in range(sol.nsol):
        rows += by_bits[sigma_bits(sol, cfg)]
    # one fold memo and one distribute(False) for all (entering it clears sympy's cache)
    memo: dict = {}
    defs_all = list(zip(seen, fold_all(list(seen.values()), memo), strict=True))
    qarr = ir.Array("q", (sol.nsol, robot.n), "solutions, one row per configuration")
    inputs = [(tarr, sol.target_symbols)]
    if len(sol.free) == 1:
        k = sol.free[0]
        doc = (f"All {sol.nsol} closed-form solutions for a {TARGET_DOC[sol.target]} with "
               f"joint {k + 1} (the free joint) at qfree: row k is configuration k, invalid "
               "rows are NaN.")
    else:  # qfree[2] is an input array, printed qfree[0], qfree[1] like T's entries
        k = None
        inputs.append((ir.Array("qfree", (2,), "the free joints' values"), list(QFREE_PAIR)))
        a, b = (j + 1 for j in sol.free)
        doc = (f"All {sol.nsol} closed-form solutions for a {TARGET_DOC[sol.target]} with "
               f"joints {a} and {b} (the free joints) at qfree[0] and qfree[1]: row k is "
               "configuration k, invalid rows are NaN.")
    fn = ir.build("ikine_free", doc, inputs, [(qarr, fold_all(rows, memo))],
                  defs_all)
    fn.kind = "ikine_free"
    fn.extra = {"nsol": sol.nsol, "target": sol.target, "cls": sol.cls, "free": k,
                "frees": list(sol.free), "branches": sol.branches,
                "target_doc": TARGET_DOC[sol.target],
                "letters": config_letters(sol), "named": False}
    if k is None:
        return [fn]
    joints = [(kind, lim) for kind, lim in zip(robot.structure, robot.limits(), strict=True)]
    unlimited = [j for j, (kind, lim) in enumerate(joints) if kind == "R" and lim is None]
    near = ir.Function(
        "ikine_nearest",
        "The valid solution within the joint limits nearest q_prev, the free joint searched "
        "near q_prev[free] (bounded: at most " f"{max_calls()} calls of ikine_free).",
        (tarr, ir.Array("q_prev", (robot.n,), "previous configuration")),
        (ir.Array("q", (robot.n,), "the nearest solution"),), {}, kind="ikine_free_nearest")
    near.extra = fn.extra | {"joints": joints, "unlimited": unlimited,
                             "offsets": list(OFFSETS),
                             "order": sorted(range(len(OFFSETS)), key=OFFSETS.__getitem__),
                             "golden": GOLDEN,
                             "max_calls": max_calls(),
                             "ops_note": f"calls ikine_free at most {max_calls()} times"}
    return [fn, near]


__all__ = ["free_functions", "max_calls", "OFFSETS", "GOLDEN"]
