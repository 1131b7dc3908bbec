"""C99 backends: `<name>.h/.c` over double, `<name>_f.h/.c` with `<name>_f_*` over float."""

from __future__ import annotations

from dataclasses import dataclass

from ...kinematics.guards import POLY4_STEP, POLY4_STEP_FLOAT, POLY4_TANGENT, POLY4_TANGENT_FLOAT
from ...model.values import Robot
from .. import ir
from ..printers import CFloatPrinter, CPrinter, float32_literal, float_literal
from ..render import context, environment, print_function
from .base import Backend


@dataclass(frozen=True)
class CBackend(Backend):
    """C99 over `double` or `float`: printer, literals, NaN and tolerances per type."""

    lang: str = "c"

    @property
    def single(self) -> bool:
        return self.real == "float"

    def file_names(self, robot: Robot) -> list[str]:
        stem = self.stem(robot)
        return [f"{stem}.h", f"{stem}.c"]

    def render(self, robot: Robot, fns: list[ir.Function]) -> dict[str, str]:
        single = self.single
        env = environment(float32_literal if single else float_literal)
        printer = CFloatPrinter if single else CPrinter
        fns = [f for f in fns if self.supports(f)]
        printed = [print_function(f, printer, lambda arr, i: f"{arr}[{i}]") for f in fns]
        name = self.stem(robot)
        uses_atan2 = any(f"{printer.ATAN2}(" in text for pf in printed
                         for text in [rhs for _, rhs in pf.body] + [w for *_, w in pf.writes])
        uses_poly4 = any(f"{printer.POLY4}_root(" in text for pf in printed
                         for text in [rhs for _, rhs in pf.body] + [w for *_, w in pf.writes])
        ctx = context(robot, fns, "c") | {
            "kg_atan2": uses_atan2, "kg_poly4": uses_poly4,
            # a critical point's |p| that is rounding residue: a double root (`poly4_root`)
            "tangent": POLY4_TANGENT_FLOAT if single else POLY4_TANGENT,
            "step_tol": POLY4_STEP_FLOAT if single else POLY4_STEP,
            "functions": printed, "name": name, "macro": name.upper(), "real": self.real,
            "F": "F" if single else "", "fs": "f" if single else "",
            "nan": "NAN" if single else "(double)NAN",
            "ortho_tol": "1e-5F" if single else "1e-9",
            "lang_note": ("single precision (float): every value, literal and math "
                          "function is float" if single else "double precision"),
        }
        header, source = self.file_names(robot)
        return {header: env.get_template("c/header.h.j2").render(ctx),
                source: env.get_template("c/source.c.j2").render(ctx)}


C_DOUBLE = CBackend(real="double")
C_FLOAT = CBackend(real="float")
