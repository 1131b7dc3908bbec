"""Lowering passes: sympy results of `kingen.kinematics` to `ir.Function`s, one module per
function kind."""

from __future__ import annotations

from ...kinematics.ikine.solution import Solution
from ...model.values import Robot
from .. import ir
from . import ikine, ikine_free, ikine_num, jacobian
from .fkine import fkine_function


def functions(robot: Robot, solution: Solution | None = None) -> list[ir.Function]:
    """Every function kingen generates for `robot`, in emission order (a function may
    call those before it: the numerical IK calls fkine_jacob0). `solution` is the
    verified closed-form IK, if the robot has one."""
    seeds = solution
    if solution is None:
        closed = []
    elif solution.free is not None:
        # free-joint class: ikine_free and its ikine_nearest; no plain ikine to seed
        # the numerical IK's restarts with
        closed, seeds = ikine_free.free_functions(solution), None
    else:
        closed = ikine.ikine_functions(solution)
    return [fkine_function(robot), *jacobian.functions(robot), *closed,
            *ikine_num.functions(robot, seeds)]
