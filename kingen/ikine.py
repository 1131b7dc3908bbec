"""(in progress) Generated functions of this stage; see the module of the same name in README."""

from __future__ import annotations

from .model import Robot


def functions(robot: Robot) -> list:
    """The ir.Functions this stage adds for `robot` (none yet)."""
    return []


def check_rows(built, Q) -> list:
    """Check rows for kingen.check (none yet)."""
    return []
