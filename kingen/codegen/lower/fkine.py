"""Lowering of the forward kinematics to the IR, and the passes every lowering shares:
constant folding and sines and cosines of angle sums as named products."""

from __future__ import annotations

import sympy as sp
from sympy.core.parameters import distribute

from ...kinematics.fkine import fkine_sym
from ...model.values import Robot, joint_symbol
from .. import ir


def fold_constants(expr: sp.Expr) -> sp.Expr:
    """Evaluate every constant subexpression (sqrt(2)/2, cos(7*pi/72), …) to a float.

    Evaluated with 30 digits so the value printed (rounded once to a double) is the
    correctly rounded constant; the emitted languages then never see `pi` or `sqrt`
    of a number (C99 has no M_PI, M_SQRT2).
    """
    with distribute(False):  # keep 0.4318*(a + b) a product, as the chain built it
        return sp.sympify(expr).replace(
            lambda e: e.is_number and not e.is_Integer and not e.is_Float
            and not isinstance(e, sp.core.numbers.NaN),
            lambda e: sp.Float(e.evalf(30), 30))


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

    def rewrite(e: sp.Expr) -> sp.Expr:
        return e.replace(lambda x: isinstance(x, (sp.sin, sp.cos)) and x.args[0].is_Add,
                         lambda x: trig("c" if isinstance(x, sp.cos) else "s", x.args[0]))

    with distribute(False):
        out = [rewrite(e) for e in exprs]
    return out, order


def joint_input(robot: Robot) -> tuple[ir.Array, list[sp.Symbol]]:
    return (ir.Array("q", (robot.n,), "joint coordinates (rad or model units)"),
            [joint_symbol(j) for j in range(robot.n)])


def fkine_function(robot: Robot) -> ir.Function:
    """T = fkine(q): the pose of the tool in the world frame, base and tool included."""
    shape = robot.pose_shape
    pose, sums = angle_sums(list(fkine_sym(robot).applyfunc(fold_constants)))
    return ir.build(
        "fkine",
        f"Pose of the tool frame, base and tool included: {shape[0]}x{shape[1]} homogeneous "
        "matrix, row-major.",
        [joint_input(robot)],
        [(ir.Array("T", shape, "pose, row-major"), pose)],
        definitions=[(sym, fold_constants(e)) for sym, e in sums],
    )
