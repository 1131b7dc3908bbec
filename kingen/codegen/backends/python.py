"""Python backend: one module with scalar functions (`math` only) and numpy batch ones."""

from __future__ import annotations

from dataclasses import dataclass

from ...kinematics.guards import POLY4_STEP, POLY4_TANGENT
from ...model.values import Robot
from .. import ir
from ..printers import NumPyBatchPrinter, PythonPrinter, float_literal
from ..render import context, environment, print_function
from .base import Backend


@dataclass(frozen=True)
class PythonBackend(Backend):
    """`<name>.py`: each function printed twice, scalar and numpy batch."""

    lang: str = "python"

    def file_names(self, robot: Robot) -> list[str]:
        return [f"{robot.name}.py"]

    def render(self, robot: Robot, fns: list[ir.Function]) -> dict[str, str]:
        env = environment(float_literal)
        scalar = [print_function(f, PythonPrinter, lambda arr, i: f"{arr}[{i}]") for f in fns]
        batch = [print_function(f, NumPyBatchPrinter, lambda arr, i: f"{arr}[{i}]")
                 for f in fns]
        texts = [rhs for pf in scalar for _, rhs in pf.body] + [w for pf in scalar
                                                                  for *_, w in pf.writes]
        ctx = context(robot, fns, "python") | {
            "functions": list(zip(scalar, batch, strict=True)),
            "kg_poly4": any(f"{PythonPrinter.POLY4}_root(" in t for t in texts),
            "tangent": POLY4_TANGENT, "step_tol": POLY4_STEP,
            "ortho_tol": "1e-9",  # of the target test, as the double C's
        }
        return {self.file_names(robot)[0]: env.get_template("python/module.py.j2").render(ctx)}


PYTHON = PythonBackend()
