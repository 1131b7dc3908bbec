"""Rendering shared by the backends: jinja2 environment, template context, and printing of
an `ir.Function` with a backend's printer."""

from __future__ import annotations

import functools
import os
import re
import unicodedata
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import jinja2

from ..model.values import Robot
from ..version import __version__
from . import ir

TOLERANCE = 1e-12  # of `kingen --check`, named in the banners
SAMPLES = 1000


def _neutral(ch: str) -> str:
    """A control or format character (Unicode Cc, Cf, Zl, Zp) as visible text: line breaks
    and tabs become a space, anything else `<U+XXXX>` (bidirectional controls in a comment
    fail gcc's -Werror=bidi-chars, and hide what the code says)."""
    if unicodedata.category(ch) not in ("Cc", "Cf", "Zl", "Zp"):
        return ch
    return " " if ch in "\t\n\r\v\f\x85\u2028\u2029" else f"<U+{ord(ch):04X}>"


def comment_text(text: str) -> str:
    """Free text made safe for a C or Python comment: one line, no comment delimiters, no
    control or format characters."""
    text = re.sub(r"\s+", " ", "".join(_neutral(ch) for ch in text))
    return text.replace("*/", "* /").replace("/*", "/ *").strip()


@dataclass
class PrintedFunction:
    """An `ir.Function` printed for one language: strings only, for the templates."""

    fn: ir.Function
    body: list[tuple[str, str]]
    writes: list[tuple[str, int, str]]


def print_function(fn: ir.Function, printer_cls, fmt_input) -> PrintedFunction:
    names = {s: fmt_input(arr, i) for s, (arr, i) in fn.symbols.items()}
    printer = printer_cls(names)
    body = [(a.name.name, printer.doprint(a.expr)) for a in fn.body if isinstance(a, ir.Assign)]
    writes = [(arr, i, printer.doprint(e)) for arr, i, e in fn.writes]
    return PrintedFunction(fn, body, writes)


def _template_root():
    """templates/ of this source tree when run from a checkout, else the installed copy."""
    here = Path(__file__).resolve().parents[2] / "templates"
    return here if (here / "c" / "header.h.j2").is_file() else resources.files("kingen.templates")


def _bytecode_cache(literal: Callable[[float], str]) -> jinja2.BytecodeCache | None:
    """jinja2's on-disk cache of compiled templates, one folder per `literal` (and kingen
    and jinja2 version): ``$KINGEN_CACHE_DIR``, else ``$XDG_CACHE_HOME/kingen`` or
    ``~/.cache/kingen``; none if ``KINGEN_CACHE_DIR`` is set empty or the folder cannot
    be made. Compiling the templates cost 0.4-0.6 s of every run (a fifth of a Puma's
    generation); jinja2 checks each entry against its template's source and writes
    entries atomically, so an edited template or parallel runs are safe."""
    where = os.environ.get("KINGEN_CACHE_DIR")
    if where == "":
        return None
    try:
        base = Path(where) if where else (
            Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "kingen")
        folder = base / (f"templates-{__version__}-jinja2-{jinja2.__version__}-"
                         f"{literal.__module__}.{literal.__qualname__}")
        folder.mkdir(parents=True, exist_ok=True)
    except (OSError, RuntimeError):  # RuntimeError: no home directory
        return None
    return jinja2.FileSystemBytecodeCache(str(folder))


@functools.lru_cache(maxsize=8)
def environment(literal: Callable[[float], str]) -> jinja2.Environment:
    """The templates' environment; the `num` filter spells a number as `literal` does.
    One per `literal`, so that each template is compiled once per process (compiling
    them was a third of rendering), and at all only when its source changed
    (`_bytecode_cache`). jinja's optimiser is off: it would fold `{{ 0.0|num }}` into the
    compiled template, so that a cached template could carry another number type's
    literals, or those of an earlier `literal`, the cache being keyed by template source
    only (the output is the same either way; the optimiser saved no measurable time)."""
    root = _template_root()
    loader = jinja2.FunctionLoader(lambda name: (root / name).read_text(encoding="utf-8"))
    env = jinja2.Environment(loader=loader, undefined=jinja2.StrictUndefined,
                             keep_trailing_newline=True, trim_blocks=True,
                             lstrip_blocks=True, autoescape=False, optimized=False,
                             bytecode_cache=_bytecode_cache(literal))
    env.filters["num"] = literal
    # hand-written runtime sources (templates/<lang>/runtime/), pasted verbatim; read once
    # per process, like the templates
    env.globals["runtime"] = functools.cache(
        lambda name: (root / name).read_text(encoding="utf-8"))
    return env


def context(robot: Robot, fns: list[ir.Function], lang: str) -> dict:
    model_file = Path(robot.path).name if robot.path else "<string>"
    model_args, sha256 = model_file, robot.sha256
    if robot.urdf is not None:  # the URDF, also for its imported model: the same code
        model_file, model_args, sha256 = robot.urdf.file, robot.urdf.arguments, \
            robot.urdf.sha256
    return {
        "robot": robot,
        "name": robot.name,
        "macro": robot.name.upper(),
        "version": __version__,
        "model_file": comment_text(model_file),
        "model_args": comment_text(model_args),
        "description": comment_text(robot.description or robot.name),
        "manufacturer": comment_text(robot.manufacturer),
        "units": comment_text(robot.units),
        "sha256": sha256,
        "kind": "planar" if robot.planar else "spatial",
        "convention": {"ets": "ETS", "standard": "standard DH",
                       "modified": "modified DH"}[robot.convention],
        "samples": SAMPLES,
        "tolerance": f"{TOLERANCE:g}",
        "lang": lang,
        # name, operations, math calls, and what to say instead of a count of 0
        "ops": [(f.name, f.operation_count(), f.function_calls(),
                 f.extra.get("ops_note", "iterative (calls the functions above)")) for f in fns],
    }
