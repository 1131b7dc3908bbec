"""The compiled Python module (`--lang cext`): the `__init__.py` of a package
`<name>_cext` whose extension `_lib` cffi builds from the double C and its batch C
(`kingen.verify.harness.build_package`); numpy in, numpy out."""

from __future__ import annotations

from dataclasses import dataclass

from ...kinematics.jacobian import task_rows
from ...model.values import Robot
from .. import ir
from ..lower.ikine_num import DEFAULTS
from ..printers import float_literal
from ..render import context, environment
from .base import Backend


@dataclass(frozen=True)
class CextBackend(Backend):
    """`<name>_cext/__init__.py`: the numpy entry points over the batch C."""

    lang: str = "cext"

    def package(self, robot: Robot) -> str:
        return f"{robot.name}_cext"

    def file_names(self, robot: Robot) -> list[str]:
        return [f"{self.package(robot)}.py"]

    def render(self, robot: Robot, fns: list[ir.Function]) -> dict[str, str]:
        env = environment(float_literal)
        ikine = next((f for f in fns if f.name == "ikine"), None)
        target = None
        if ikine is not None:
            target = {"T16": (4, 4), "T9": (3, 3), "p3": (3,), "p2": (2,)}[ikine.extra["target"]]
        ctx = context(robot, fns, "cext") | {
            "package": self.package(robot), "pose": robot.pose_shape,
            "jrows": task_rows(robot), "ikine": ikine, "target": target,
            "defaults": DEFAULTS,
        }
        return {self.file_names(robot)[0]:
                env.get_template("cext/module.py.j2").render(ctx)}


CEXT = CextBackend()
