"""Code emission: print the intermediate form with a language's printer and templates.

Languages differ only in their printer (`kingen.printers`) and their jinja2 templates
(`templates/<lang>/`). Files are rendered completely in memory, then written to
temporary names and renamed into place only when all of them succeeded.
"""

from __future__ import annotations

import os
import re
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import jinja2

from . import __version__, ir
from .model import Robot
from .printers import (
    CFloatPrinter,
    CPrinter,
    NumPyBatchPrinter,
    PythonPrinter,
    float32_literal,
    float_literal,
)

LANGUAGES = ("c", "python")
TOLERANCE = 1e-12
SAMPLES = 1000


def comment_text(text: str) -> str:
    """Free text made safe for a C or Python comment: one line, no comment delimiters."""
    text = re.sub(r"[\x00-\x1f\x7f\u2028\u2029]+", " ", text)
    return text.replace("*/", "* /").replace("/*", "/ *").strip()


@dataclass
class PrintedFunction:
    """An `ir.Function` printed for one language: strings only, for the templates."""

    fn: ir.Function
    body: list[tuple[str, str]]
    writes: list[tuple[str, int, str]]


def _print(fn: ir.Function, printer_cls, fmt_input) -> PrintedFunction:
    names = {s: fmt_input(arr, i) for s, (arr, i) in fn.symbols.items()}
    printer = printer_cls(names)
    body = [(a.name.name, printer.doprint(a.expr)) for a in fn.body if isinstance(a, ir.Assign)]
    writes = [(arr, i, printer.doprint(e)) for arr, i, e in fn.writes]
    return PrintedFunction(fn, body, writes)


def _template_root():
    """templates/ of this source tree when run from a checkout, else the installed copy."""
    here = Path(__file__).resolve().parent.parent / "templates"
    return here if (here / "c" / "header.h.j2").is_file() else resources.files("kingen.templates")


def _environment(real: str = "double") -> jinja2.Environment:
    root = _template_root()
    loader = jinja2.FunctionLoader(lambda name: (root / name).read_text(encoding="utf-8"))
    env = jinja2.Environment(loader=loader, undefined=jinja2.StrictUndefined,
                             keep_trailing_newline=True, trim_blocks=True,
                             lstrip_blocks=True, autoescape=False)
    env.filters["num"] = float32_literal if real == "float" else float_literal
    return env


def _context(robot: Robot, fns: list[ir.Function], lang: str) -> dict:
    model_file = Path(robot.path).name if robot.path else "<string>"
    return {
        "robot": robot,
        "name": robot.name,
        "macro": robot.name.upper(),
        "version": __version__,
        "model_file": comment_text(model_file),
        "description": comment_text(robot.description or robot.name),
        "manufacturer": comment_text(robot.manufacturer),
        "units": comment_text(robot.units),
        "sha256": robot.sha256,
        "kind": "planar" if robot.planar else "spatial",
        "convention": {"ets": "ETS", "standard": "standard DH",
                       "modified": "modified DH"}[robot.convention],
        "samples": SAMPLES,
        "tolerance": f"{TOLERANCE:g}",
        "lang": lang,
        "ops": [(f.name, f.operation_count(), f.function_calls()) for f in fns],
    }


# Function kinds the single-precision C supports (the numerical IK and manipulability
# are double only for now).
FLOAT_KINDS = ("expr", "jacobian", "multi", "ikine", "ikine_config")
REALS = ("double", "float")


def render_c(robot: Robot, fns: list[ir.Function], real: str = "double") -> dict[str, str]:
    """`<name>.h/.c` over double, or `<name>_f.h/.c` with `<name>_f_*` functions over float."""
    env = _environment(real)
    single = real == "float"
    printer = CFloatPrinter if single else CPrinter
    if single:
        fns = [f for f in fns if f.kind in FLOAT_KINDS]
    printed = [_print(f, printer, lambda arr, i: f"{arr}[{i}]") for f in fns]
    name = f"{robot.name}_f" if single else robot.name
    ctx = _context(robot, fns, "c") | {
        "functions": printed, "name": name, "macro": name.upper(), "real": real,
        "F": "F" if single else "", "fs": "f" if single else "",
        "nan": "NAN" if single else "(double)NAN",
        "ortho_tol": "1e-5F" if single else "1e-9",
        "lang_note": ("single precision (float): every value, literal and math function "
                      "is float" if single else "double precision"),
    }
    return {f"{name}.h": env.get_template("c/header.h.j2").render(ctx),
            f"{name}.c": env.get_template("c/source.c.j2").render(ctx)}


def render_python(robot: Robot, fns: list[ir.Function]) -> dict[str, str]:
    env = _environment()
    scalar = [_print(f, PythonPrinter, lambda arr, i: f"{arr}[{i}]") for f in fns]
    batch = [_print(f, NumPyBatchPrinter, lambda arr, i: f"{arr}[{i}]") for f in fns]
    ctx = _context(robot, fns, "python") | {"functions": list(zip(scalar, batch,
                                                                  strict=True))}
    return {f"{robot.name}.py": env.get_template("python/module.py.j2").render(ctx)}


def render(robot: Robot, langs: tuple[str, ...] | list[str],
           fns: list[ir.Function] | None = None,
           reals: tuple[str, ...] | list[str] = ("double",)) -> dict[str, str]:
    """All files for `langs` (C once per entry of `reals`), as name → text, nothing
    written."""
    from .codegen import functions

    fns = functions(robot) if fns is None else fns
    files: dict[str, str] = {}
    for lang in langs:
        if lang == "c":
            for real in reals:
                files |= render_c(robot, fns, real)
        else:
            files |= render_python(robot, fns)
    return files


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


__all__ = ["render", "write_files", "comment_text", "LANGUAGES"]
