"""What every backend provides; rendering itself is shared (`kingen.codegen.emit`)."""

from __future__ import annotations

from dataclasses import dataclass

from ...model.values import Robot
from .. import ir


@dataclass(frozen=True)
class Backend:
    """One output language and number type."""

    lang: str  # "c" or "python": the template folder and the `--lang` value
    real: str = "double"
    kinds: tuple[str, ...] | None = None  # function kinds it supports (None: all)

    def stem(self, robot: Robot) -> str:
        """File name stem and function prefix: `<name>` (`<name>_f` for float C)."""
        return f"{robot.name}_f" if self.real == "float" else robot.name

    def file_names(self, robot: Robot) -> list[str]:
        raise NotImplementedError

    def supports(self, fn: ir.Function) -> bool:
        return self.kinds is None or fn.kind in self.kinds

    def render(self, robot: Robot, fns: list[ir.Function]) -> dict[str, str]:
        """name → text of every file, nothing written."""
        raise NotImplementedError
