"""Code emission: render every backend's files in memory, then write them all or none.

Files are rendered completely in memory, then written to temporary names and renamed
into place only when all of them succeeded. Before rendering, every folded constant must
be finite in each backend's precision: that needs the whole derivation (1/a² of a tiny
length is finite in double but not in float), so it is checked here, on the lowered
functions, and refused as a `ModelError` naming the model file.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import sympy as sp

from ..model.bounds import finite_in
from ..model.errors import ModelError
from ..model.values import Robot
from . import ir
from .backends import Backend


def render(robot: Robot, fns: list[ir.Function], backends: Sequence[Backend]) -> dict[str, str]:
    """All files of `backends` for the lowered functions `fns`, as name → text."""
    check_constants(robot, fns, {b.real for b in backends})
    files: dict[str, str] = {}
    for backend in backends:
        files |= backend.render(robot, fns)
    return files


_RANGE = {"double": "1.8e308", "float": "3.4e38"}


def _expressions(items) -> list[sp.Expr]:
    out: list[sp.Expr] = []
    for item in items:
        if isinstance(item, ir.Branch):
            out += [item.cond, *_expressions(item.then), *_expressions(item.otherwise)]
        else:
            out.append(item.expr)
    return out


def check_constants(robot: Robot, fns: list[ir.Function], reals: set[str]) -> None:
    """A `ModelError` naming the model file if a folded constant of `fns` is not finite
    in one of `reals` ("double", "float"); NaN, the guards' deliberate result, is kept."""
    order = [r for r in ("double", "float") if r in reals]
    for fn in fns:
        for expr in _expressions(fn.body) + [e for _, _, e in fn.writes]:
            for number in sp.sympify(expr).atoms(sp.Number):
                if number is sp.nan:
                    continue
                x = float(number)
                for real in order:
                    if not finite_in(x, real):
                        raise ModelError(
                            f"the model's constants fold to {x:.6g} in {fn.name}, which is "
                            f"not finite in {real}: expected lengths and angles whose "
                            f"products along the chain stay within ±{_RANGE[real]} (the "
                            f"range of a {real})", robot.path or "<string>")


def write_files(files: dict[str, str], outdir: str | Path) -> list[Path]:
    """Write all files or none: temporary names first, then rename into place."""
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    umask = os.umask(0)
    os.umask(umask)
    staged: list[tuple[str, Path]] = []
    try:
        for name, text in files.items():
            fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=out)
            with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
                fh.write(text)
            os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; outputs are ordinary files
            staged.append((tmp, out / name))
        for tmp, final in staged:
            os.replace(tmp, final)
    finally:
        for tmp, _ in staged:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return [final for _, final in staged]
