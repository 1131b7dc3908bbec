"""From symbolic kinematics to the intermediate form: one `ir.Function` per API function."""

from __future__ import annotations

import sympy as sp
from sympy.core.parameters import distribute

from . import ir
from .model import Robot, joint_symbol
from .symbolic import fkine_sym


def fold_constants(expr: sp.Expr) -> sp.Expr:
    """Evaluate every constant subexpression (sqrt(2)/2, cos(7*pi/72), …) to a float.

    Evaluated with 30 digits so the value printed (rounded once to a double) is the
    correctly rounded constant; the emitted languages then never see `pi` or `sqrt`
    of a number (C99 has no M_PI, M_SQRT2).
    """
    with distribute(False):  # keep 0.4318*(a + b) a product, as the chain built it
        return sp.sympify(expr).replace(lambda e: e.is_number and not e.is_Number,
                                        lambda e: sp.Float(e.evalf(30), 30))


def joint_input(robot: Robot) -> tuple[ir.Array, list[sp.Symbol]]:
    return (ir.Array("q", (robot.n,), "joint coordinates (rad or model units)"),
            [joint_symbol(j) for j in range(robot.n)])


def fkine_function(robot: Robot) -> ir.Function:
    """T = fkine(q): the pose of the tool in the world frame, base and tool included."""
    shape = robot.pose_shape
    pose = fkine_sym(robot).applyfunc(fold_constants)
    return ir.build(
        "fkine",
        f"Pose of the tool frame, base and tool included: {shape[0]}x{shape[1]} homogeneous "
        "matrix, row-major.",
        [joint_input(robot)],
        [(ir.Array("T", shape, "pose, row-major"), list(pose))],
    )


def functions(robot: Robot) -> list[ir.Function]:
    """Every function kingen generates for `robot`, in emission order."""
    return [fkine_function(robot)]
