"""Lowering of a derived closed-form IK to the IR: every configuration at once (`ikine`),
one configuration chosen by its branch signs (`ikine_config`), and the solution nearest
a previous configuration (`ikine_nearest`, which calls `ikine`)."""

from __future__ import annotations

from dataclasses import replace

import sympy as sp
from sympy.core.parameters import distribute

from ...kinematics.fkine import fkine_sym
from ...kinematics.guards import residue_or, wrap_angle
from ...kinematics.ikine import algebraic_trig, branch_invariant, branch_mirror, flip_branch
from ...kinematics.ikine.solution import (
    TARGET_DOC,
    TASK_DOC,
    Solution,
    Step,
    config_letters,
    joint_values,
    joint_values_sigma,
    letters,
    sigma_bits,
    sign_rule,
)
from ...kinematics.ikine.wrist import wrist_joints
from .. import ir
from .fkine import angle_sums, fold_all, fold_constants, joint_input


def _target_array(sol: Solution) -> ir.Array:
    shape = {"T16": (4, 4), "T9": (3, 3), "p3": (3,), "p2": (2,)}[sol.target]
    name = "T" if sol.target.startswith("T") else "p"
    return ir.Array(name, shape, TARGET_DOC[sol.target])


def _definitions(sol: Solution, config: int | None,
                 invariant: dict[sp.Symbol, set[int]] | None = None,
                 mirror: dict[sp.Symbol, dict[int, str]] | None = None,
                 memo: dict | None = None,
                 ) -> tuple[list[tuple[sp.Symbol, sp.Expr]], dict[sp.Symbol, sp.Symbol]]:
    """Step definitions for one configuration (or with σ symbols, config None), renaming
    each step symbol by the branch signs it depends on so configurations share steps.
    A step in `invariant` does not depend on the signs listed there (`branch_invariant`):
    its name omits them, and the configuration with those signs + defines it (the
    callers define configurations in increasing order of their σ bits). An angle in
    `mirror` (`branch_mirror`) with a listed sign − is the mirror image of its value
    with that sign +, defined there (−φ, π − φ, φ + π: no atan2). `memo` carries the
    substituted steps from one configuration's call to the next: a step's definition
    depends only on the signs and step names it contains, which most configurations
    share."""
    memo = {} if memo is None else memo
    if "free symbols" not in memo:  # the same for every configuration: found once
        frees = [st.expr.free_symbols for st in sol.steps]
        depends: dict[sp.Symbol, set[int]] = {}
        for st, free in zip(sol.steps, frees, strict=True):
            dep = {k for k, s in enumerate(sol.sigmas) if s in free}
            for other in free:
                dep |= depends.get(other, set())
            depends[st.symbol] = dep - (invariant or {}).get(st.symbol, set())
        memo["free symbols"], memo["depends"] = frees, depends
    frees, depends = memo["free symbols"], memo["depends"]

    def tagged(sym: sp.Symbol, bits: int) -> sp.Symbol:
        dep = sorted(depends[sym])
        if config is None or not dep:
            return sym
        tag = "".join(("m" if bits >> k & 1 else "p") for k in dep)
        return sp.Symbol(f"{sym.name}_{tag}", real=True)

    defs: list[tuple[sp.Symbol, sp.Expr]] = []
    names: dict[sp.Symbol, sp.Symbol] = {}
    sig = {} if config is None else {s: (-1 if config >> k & 1 else 1)
                                     for k, s in enumerate(sol.sigmas)}
    # one distribute(False) for all steps: entering and leaving it clears sympy's cache
    with distribute(False):  # keep 0.43*(c1*px + s1*py) a product (shared)
        for st, free in zip(sol.steps, frees, strict=True):
            new = tagged(st.symbol, config or 0)
            names[st.symbol] = new
            flipped = [k for k in sorted((mirror or {}).get(st.symbol, {}))
                       if config is not None and config >> k & 1 and k in depends[st.symbol]]
            if flipped:
                k = flipped[0]
                base = tagged(st.symbol, config & ~(1 << k))
                with distribute(True):  # as the mirrored angle is built everywhere else
                    defs.append((new, _mirrored(mirror[st.symbol][k], base)))
                continue
            key = (st.expr, tuple(sorted(((s, v) for s, v in sig.items() if s in free),
                                         key=lambda sv: sv[0].name)),
                   tuple(sorted(((s, v) for s, v in names.items() if s in free),
                                key=lambda sv: sv[0].name)))
            if key not in memo:
                memo[key] = st.expr.xreplace(sig).xreplace(names)
            defs.append((new, memo[key]))
    return defs, names


def _mirrored(kind: str, phi: sp.Symbol) -> sp.Expr:
    """The angle of the mirrored vector (`MIRRORS`), in [−π, π] for φ in (−π, π]."""
    return {"neg": -phi, "pi_minus": wrap_angle(sp.pi - phi),
            "plus_pi": wrap_angle(phi + sp.pi)}[kind]


def split_angles(sol: Solution) -> tuple[Solution, dict[sp.Symbol, tuple[sp.Symbol, sp.Symbol]]]:
    """`sol` (its algebraic-trig form) with every joint of a rotation pair (`Step.split`)
    computed as the angle of one vector plus or less that of another, θ = φ_a ± φ_b,
    each φ = atan2(y, x) a step of its own (its sine and cosine are still those of
    θ's own (c, s)); θ = 0 where c, s take their default (a zero vector: the r of
    `algebraic_trig` is 0). Returns it and φ → (y, x) for `branch_mirror`."""
    steps: list[Step] = []
    pairs: dict[sp.Symbol, tuple[sp.Symbol, sp.Symbol]] = {}
    for st in sol.steps:
        if st.split is None or st.joint is None:
            steps.append(st)
            continue
        A, B, C1, C2, k = st.split
        n = st.symbol.name
        r = sp.Symbol(f"r{n}", real=True)
        phis = []
        for tag, (y, x) in (("a", (B, A)), ("b", (-C2, -C1))):
            ys, xs, phi = (sp.Symbol(f"{v}{n}_{tag}", real=True) for v in ("y", "x", "phi"))
            steps += [Step(ys, y), Step(xs, x), Step(phi, sp.atan2(ys, xs))]
            pairs[phi] = (ys, xs)
            phis.append(phi)
        # r > 0, else the direction of a zero vector (r is NaN only where c and s are,
        # and the row with them)
        value = residue_or(r, sp.S.Zero, phis[0] + k * phis[1], sp.S.Zero)
        steps.append(replace(st, expr=value, split=None))
    return replace(sol, steps=steps), pairs


def _all_rows(sol: Solution, flip: int | None, mirror: dict | None = None,
              ) -> tuple[dict[sp.Symbol, sp.Expr], dict[int, list[sp.Expr]]]:
    """The definitions and rows of every configuration (shared steps defined once)."""
    robot = sol.robot
    invariant = branch_invariant(sol)
    seen: dict[sp.Symbol, sp.Expr] = {}
    by_bits: dict[int, list[sp.Expr]] = {}
    steps_memo: dict = {}
    for bits in sorted(range(sol.nsol), key=lambda b: (flip is not None and b >> flip & 1, b)):
        defs, names = _definitions(sol, bits, invariant, mirror, steps_memo)
        for sym, e in defs:
            seen.setdefault(sym, e)
        vals = joint_values(sol, bits)
        row = [vals[j].xreplace(names) for j in range(robot.n)]
        if flip is not None and bits >> flip & 1:
            # the other wrist: q4 + π, −q5, q6 + π of the same arm (checked in flip_branch;
            # for a wrist at the base q3 + π, −q2, q1 + π)
            base = by_bits[bits & ~(1 << flip)]
            a, b, c = wrist_joints(sol)
            row[a], row[b], row[c] = (wrap_angle(base[a] + sp.pi), wrap_angle(-base[b]),
                                      wrap_angle(base[c] + sp.pi))
        by_bits[bits] = row
    return seen, by_bits


def _atan2_calls(seen: dict[sp.Symbol, sp.Expr], by_bits: dict[int, list[sp.Expr]]) -> int:
    exprs = list(seen.values()) + [e for row in by_bits.values() for e in row]
    return sum(len(e.atoms(sp.atan2)) for e in exprs)


def ikine_functions(sol: Solution) -> list[ir.Function]:
    robot = sol.robot
    sol = algebraic_trig(sol)
    memo: dict = {}  # the configurations share their steps: fold each part once
    tarr = _target_array(sol)
    inputs = [(tarr, sol.target_symbols)]
    # all configurations: shared steps are defined once
    rows = []
    flip = flip_branch(sol)
    seen, by_bits = _all_rows(sol, flip)
    if any(st.split is not None for st in sol.steps):
        # θ = φ_a ± φ_b where the mirror images of φ_a and φ_b save atan2 calls
        split, pairs = split_angles(sol)
        mirror = branch_mirror(split, pairs)
        seen2, by_bits2 = _all_rows(split, flip, mirror)
        if _atan2_calls(seen2, by_bits2) < _atan2_calls(seen, by_bits):
            seen, by_bits = seen2, by_bits2
    for cfg in range(sol.nsol):
        rows += by_bits[sigma_bits(sol, cfg)]
    defs_all = list(zip(seen, fold_all(list(seen.values()), memo), strict=True))
    qarr = ir.Array("q", (sol.nsol, robot.n), "solutions, one row per configuration")
    doc = (f"All {sol.nsol} closed-form solutions for a {TARGET_DOC[sol.target]}: row k is "
           "configuration k, invalid rows are NaN.")  # each language says what it returns
    f_all = ir.build("ikine", doc, inputs, [(qarr, fold_all(rows, memo))], defs_all)
    f_all.kind = "ikine"
    # one configuration: σ as inputs; a joint value of fewer library calls where there is
    # one (`Step.single`: what the branches share costs more when only one is computed)
    one = replace(sol, steps=[replace(st, expr=st.single) if st.single is not None else st
                              for st in sol.steps])
    defs, names = _definitions(one, None)
    vals = joint_values_sigma(one)
    sig_arr = ir.Array("sigma", (len(sol.sigmas),), "branch signs")
    q1 = ir.Array("q", (robot.n,), "the solution")
    doc1 = "One configuration (bit k of `config` set selects the − branch of σ(k+1))."
    f_one = ir.build("ikine_config", doc1, inputs + [(sig_arr, sol.sigmas)],
                     [(q1, fold_all([vals[j].xreplace(names) for j in range(robot.n)], memo))],
                     list(zip([s for s, _ in defs], fold_all([e for _, e in defs], memo),
                              strict=True)))
    f_one.kind = "ikine_config"
    extra = {"nsol": sol.nsol, "target": sol.target, "cls": sol.cls,
             "branches": sol.branches, "target_doc": TARGET_DOC[sol.target],
             "letters": config_letters(sol), "named": letters(sol),
             "task": TASK_DOC.get(sol.cls, ""),
             "rule": [([b for b in range(len(sol.branches)) if mask >> b & 1], inv)
                      for mask, inv in sign_rule(sol)]}
    f_all.extra = f_one.extra = extra
    out = [f_all, f_one, nearest_function(sol, tarr, extra)]
    if sol.yaw_axis is not None:  # a task smaller than the pose: say how far T is
        out.append(residual_function(sol, tarr, inputs[0][1]))
    return out


def residual_function(sol: Solution, target: ir.Array, tsyms: list[sp.Symbol]
                      ) -> ir.Function:
    """`ikine_residual(T, q)`: the angle between the orientation fkine(q) reaches and T's,
    θ = atan2(|v| / 2, (tr M − 1) / 2) with M = R(q)ᵀ R_T and v its skew part
    (M32 − M23, M13 − M31, M21 − M12) = 2 sin θ · axis: exact at 0 and π alike. The
    IR computes tr M and v; the templates the atan2."""
    robot = sol.robot
    R = fkine_sym(robot)[:3, :3]
    RT = sp.Matrix(4, 4, tsyms)[:3, :3]
    M = R.T * RT
    exprs = [M.trace(), M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]]
    exprs, sums = angle_sums([fold_constants(sp.expand(e)) for e in exprs])
    doc = ("The angle (rad, in [0, pi]) between the orientation the arm reaches at q and "
           "the orientation of T: 0 if q reaches T, else how far the solved task (position "
           "and the orientation up to the yaw) is from T. NaN for a NaN or Inf in T or q.")
    fn = ir.build("ikine_residual", doc, [(target, tsyms), joint_input(robot)],
                  [(ir.Array("m", (4,), "tr M and the skew part of M = R(q)^T R_T"), exprs)],
                  definitions=[(sym, fold_constants(e)) for sym, e in sums])
    fn.kind = "ikine_residual"
    fn.extra = {"cls": sol.cls}
    return fn


def nearest_function(sol: Solution, target: ir.Array, extra: dict) -> ir.Function:
    """`ikine_nearest(T, q_prev, q)`: no expressions of its own; the templates call
    `ikine`, unwrap each revolute joint by 2π toward q_prev within its limits, and keep
    the row nearest q_prev (sum of squared joint differences)."""
    robot = sol.robot
    joints = [(kind, lim) for kind, lim in zip(robot.structure, robot.limits(), strict=True)]
    doc = ("The valid solution within the joint limits nearest q_prev: every revolute joint "
           "unwrapped by 2 pi to its representative within its limits nearest q_prev, "
           "distance the sum of squared joint differences (rad and m alike), ties to the "
           "lower configuration.")
    fn = ir.Function("ikine_nearest", doc,
                     (target, ir.Array("q_prev", (robot.n,), "previous configuration")),
                     (ir.Array("q", (robot.n,), "the nearest solution"),), {},
                     kind="ikine_nearest")
    unlimited = [j for j, (kind, lim) in enumerate(joints) if kind == "R" and lim is None]
    fn.extra = extra | {"joints": joints, "unlimited": unlimited,
                        "ops_note": "calls ikine, then picks one row"}
    return fn
