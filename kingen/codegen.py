"""From symbolic kinematics to the intermediate form: one `ir.Function` per API function."""

from __future__ import annotations

import sympy as sp

from . import ir
from .model import Robot, joint_symbol
from .symbolic import fkine_sym


def joint_input(robot: Robot) -> tuple[ir.Array, list[sp.Symbol]]:
    return (ir.Array("q", (robot.n,), "joint coordinates (rad or model units)"),
            [joint_symbol(j) for j in range(robot.n)])


def fkine_function(robot: Robot) -> ir.Function:
    """T = fkine(q): the pose of the tool in the world frame, base and tool included."""
    shape = robot.pose_shape
    pose = fkine_sym(robot)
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
