"""Output backends: one object per language and number type.

A backend owns everything that differs between outputs: its printers, its literal
spelling, NaN, clamping tolerances, file names, the function kinds it supports and its
templates (`templates/<lang>/`). `select` turns the command line's `--lang` and `--real`
into backends; a new language is a new module here plus its templates.
"""

from __future__ import annotations

from collections.abc import Sequence

from .base import Backend
from .c import C_DOUBLE, C_FLOAT, CBackend
from .c_batch import C_BATCH, CBatchBackend
from .cext import CEXT, CextBackend
from .python import PYTHON, PythonBackend

BACKENDS: dict[tuple[str, str], Backend] = {("c", "double"): C_DOUBLE, ("c", "float"): C_FLOAT,
                                            ("python", "double"): PYTHON}
LANGUAGES = ("c", "python")
REALS = ("double", "float")


def select(langs: Sequence[str], reals: Sequence[str] = ("double",),
           batch: bool = False) -> list[Backend]:
    """The backends for `langs`; C once per entry of `reals` (Python is always double);
    `batch` adds the double C's batch files (`<name>_batch.h/.c`), which need the double
    C. "cext" (the compiled Python module) is the double C, its batch C and the
    package's `__init__.py` (`<name>_cext.py`)."""
    out: list[Backend] = []
    for lang in langs:
        if lang == "cext":  # the package's __init__.py, and the C it is built from
            out += [b for b in (C_DOUBLE, C_BATCH, CEXT) if b not in out]
            continue
        for real in (reals if lang == "c" else ("double",)):
            out.append(BACKENDS[(lang, real)])
    if batch and C_BATCH not in out:
        if C_DOUBLE not in out:
            raise ValueError("the batch C needs the double C: expected --lang c or all "
                             "with --real double or both")
        out.append(C_BATCH)
    return out


__all__ = ["Backend", "CBackend", "PythonBackend", "BACKENDS", "LANGUAGES", "REALS", "C_DOUBLE",
           "C_FLOAT", "PYTHON", "C_BATCH", "CBatchBackend", "CEXT",
           "CextBackend", "select"]
