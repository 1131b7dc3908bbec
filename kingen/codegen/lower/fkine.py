"""Lowering of the forward kinematics to the IR, and the passes every lowering shares:
constant folding and sines and cosines of angle sums as named products."""

from __future__ import annotations

import sympy as sp
from sympy.core.parameters import distribute

from ...kinematics.fkine import fkine_sym
from ...model.values import Robot, joint_symbol
from .. import ir


def _fold(e: sp.Basic, memo: dict) -> tuple[sp.Basic, bool]:
    """`fold_constants` of `e` and whether it holds a symbol, each node visited once.

    The chain product and the Jacobian columns share their subexpressions (a DAG), so
    a tree walk (`Basic.replace`) visits a shared suffix product once per use and its
    cost grows exponentially with the chain; `memo` maps each distinct node to its
    result. `is_number` (itself a tree walk) is asked only of nodes without symbols.
    """
    hit = memo.get(e)
    if hit is not None:
        return hit
    args = e.args
    if not args:
        new, sym = e, bool(e.free_symbols)
    else:
        done = [_fold(a, memo) for a in args]
        sym = any(s for _, s in done)
        new = e if all(n is a for (n, _), a in zip(done, args, strict=True)) else \
            e.func(*[n for n, _ in done])
    if not sym and new.is_number and not new.is_Integer and not new.is_Float \
            and not isinstance(new, sp.core.numbers.NaN):
        new = sp.Float(new.evalf(30), 30)
    memo[e] = (new, sym)
    return new, sym


def fold_constants(expr: sp.Expr, memo: dict | None = None) -> sp.Expr:
    """Evaluate every constant subexpression (sqrt(2)/2, cos(7*pi/72), …) to a float.

    Evaluated with 30 digits so the value printed (rounded once to a double) is the
    correctly rounded constant; the emitted languages then never see `pi` or `sqrt`
    of a number (C99 has no M_PI, M_SQRT2). `memo` may be shared between calls over
    expressions with common parts (each distinct subexpression is folded once).
    """
    return fold_all([expr], memo)[0]


def fold_all(exprs, memo: dict | None = None) -> list[sp.Expr]:
    """`fold_constants` of each of `exprs`, under one `distribute(False)` (entering and
    leaving it clears sympy's cache: once per expression was a tenth of the Jacobians'
    lowering), sharing `memo`."""
    memo = {} if memo is None else memo
    with distribute(False):  # keep 0.4318*(a + b) a product, as the chain built it
        return [_fold(sp.sympify(e), memo)[0] for e in exprs]


def dag_replace(e: sp.Basic, query, value, memo: dict) -> sp.Basic:
    """`e.replace(query, value)` (bottom up: arguments first, then the rebuilt node),
    visiting each distinct subexpression once (`memo`: node → result), so shared parts
    of a DAG cost once instead of once per path to them."""
    hit = memo.get(e)
    if hit is not None:
        return hit
    args = e.args
    new = e
    if args:
        done = [dag_replace(a, query, value, memo) for a in args]
        if any(n is not a for n, a in zip(done, args, strict=True)):
            new = e.func(*done)
    if query(new):
        v = value(new)
        if v is not None:
            new = v
    memo[e] = new
    return new


def _sum_key(term: sp.Expr) -> tuple[int, str]:
    syms = sorted(term.free_symbols, key=lambda x: x.name)
    if not syms:
        return (10**6, sp.srepr(term))  # constants last
    return (int(syms[0].name[1:]), sp.srepr(term))


def angle_sums(exprs: list[sp.Expr]) -> tuple[list[sp.Expr], list[tuple[sp.Symbol, sp.Expr]]]:
    """Replace sin/cos of sums of joint angles by named products of the parts.

    ``cos(q2 + q3)`` becomes ``c_2_3 = cos(q2)*cos(q3) - sin(q2)*sin(q3)`` (and longer
    sums recursively from their prefix), so each joint needs only its own sin and cos
    — one libm `sincos` — and a sum costs 2 multiplications and an addition.
    """
    defs: dict[sp.Expr, sp.Symbol] = {}
    order: list[tuple[sp.Symbol, sp.Expr]] = []
    counter = [0]

    def name(kind: str, arg: sp.Expr) -> sp.Symbol:
        terms = sorted(sp.Add.make_args(arg), key=_sum_key)
        parts = [str(_sum_key(t)[0]) if t.free_symbols else "k" for t in terms]
        counter[0] += "k" in parts
        label = "_".join(parts) + (str(counter[0]) if "k" in parts else "")
        return sp.Symbol(f"{kind}_{label}", real=True)

    def trig(kind: str, arg: sp.Expr) -> sp.Expr:
        terms = sorted(sp.Add.make_args(arg), key=_sum_key)
        if len(terms) == 1:
            return sp.cos(arg) if kind == "c" else sp.sin(arg)
        key = (kind, arg)
        if key not in defs:
            head, last = sp.Add(*terms[:-1]), terms[-1]
            ch, sh = trig("c", head), trig("s", head)
            cl, sl = sp.cos(last), sp.sin(last)
            for k2 in ("c", "s"):
                sym = name(k2, arg)
                defs[(k2, arg)] = sym
                order.append((sym, ch * cl - sh * sl if k2 == "c" else sh * cl + ch * sl))
        return defs[key]

    memo: dict = {}

    def rewrite(e: sp.Expr) -> sp.Expr:
        return dag_replace(e, lambda x: isinstance(x, (sp.sin, sp.cos)) and x.args[0].is_Add,
                           lambda x: trig("c" if isinstance(x, sp.cos) else "s", x.args[0]),
                           memo)

    with distribute(False):
        out = [rewrite(e) for e in exprs]
    return out, order


def joint_input(robot: Robot) -> tuple[ir.Array, list[sp.Symbol]]:
    return (ir.Array("q", (robot.n,), "joint coordinates (rad or model units)"),
            [joint_symbol(j) for j in range(robot.n)])


def fkine_function(robot: Robot) -> ir.Function:
    """T = fkine(q): the pose of the tool in the world frame, base and tool included."""
    shape = robot.pose_shape
    memo: dict = {}
    pose, sums = angle_sums(fold_all(fkine_sym(robot), memo))
    return ir.build(
        "fkine",
        f"Pose of the tool frame, base and tool included: {shape[0]}x{shape[1]} homogeneous "
        "matrix, row-major.",
        [joint_input(robot)],
        [(ir.Array("T", shape, "pose, row-major"), pose)],
        definitions=[(sym, fold_constants(e, memo)) for sym, e in sums],
    )
