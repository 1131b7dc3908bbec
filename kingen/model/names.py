"""The rules for names in model files: robot names (the C prefix and the Python module),
parameter and configuration names must be identifiers that C and Python both accept."""

from __future__ import annotations

import keyword
import re
import sys

from .expr import shorten

IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z", re.ASCII)
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while _Bool _Complex _Imaginary main".split()
)
RESERVED = C_KEYWORDS | frozenset(keyword.kwlist) | {"math", "numpy", "np", "pi", "deg"}


def check_identifier(text: str, what: str) -> str | None:
    """Why `text` is not usable as an identifier in generated C and Python (None: fine)."""
    if not IDENTIFIER.match(text):
        return (f"{what} {shorten(text)!r} is not a valid identifier: expected letters, "
                "digits and _ ([A-Za-z_][A-Za-z0-9_]*)")
    if text in RESERVED:
        return f"{what} {text!r} is a reserved word in C or Python: expected another name"
    if len(text) > 63:
        return f"{what} {shorten(text)!r} is longer than 63 characters: expected a shorter name"
    return None


# The generated Python module is named after the robot: a standard-library name would
# shadow that module for every program that imports it (`import errno` gets the robot).
STDLIB_MODULES = frozenset(sys.stdlib_module_names) | {"numpy"}


def check_robot_name(text: str, what: str = "name") -> str | None:
    """Why `text` is not usable as a robot name (the C prefix and the Python module)."""
    if (why := check_identifier(text, what)) is not None:
        return why
    if text in STDLIB_MODULES:
        return (f"{what} {text!r} is the name of a Python standard-library module, which "
                "the generated module would shadow: expected another name")
    return None
