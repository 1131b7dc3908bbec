"""Code emission: render every backend's files in memory, then write them all or none.

Files are rendered completely in memory, then written to temporary names and renamed
into place only when all of them succeeded.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from ..model.values import Robot
from . import ir
from .backends import Backend


def render(robot: Robot, fns: list[ir.Function], backends: Sequence[Backend]) -> dict[str, str]:
    """All files of `backends` for the lowered functions `fns`, as name → text."""
    files: dict[str, str] = {}
    for backend in backends:
        files |= backend.render(robot, fns)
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
