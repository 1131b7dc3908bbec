"""Errors kingen reports to users: one line naming the file, the line and what was expected.

The CLI prints a `KingenError` as ``kingen: FILE:LINE[:COL]: error: MESSAGE``; messages
say what is wrong and, after a colon, what was expected, on one line.
"""

from __future__ import annotations


class KingenError(Exception):
    """A user-facing error; the CLI prints it and exits with status 2."""

    def __init__(self, message: str, file: str | None = None, line: int | None = None,
                 column: int | None = None):
        message = " ".join(str(message).split())  # always one line
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.column = column

    @property
    def where(self) -> str:
        """``FILE:LINE:COL`` (as much of it as is known), or '' for no file."""
        if self.file is None:
            return ""
        where = str(self.file)
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        return where

    def __str__(self) -> str:
        if self.file is None:  # e.g. an ETS string given directly: say where in it
            where = f"column {self.column}: " if self.column is not None else ""
            return f"error: {where}{self.message}"
        return f"{self.where}: error: {self.message}"


class ModelError(KingenError):
    """A model file (or ETS string) is malformed."""


class CheckError(KingenError):
    """Generated code disagrees with the numpy reference, or did not build."""


class CodegenError(KingenError):
    """kingen was about to emit code that cannot be right (a non-finite literal): a bug in
    kingen, not in the model, which the checks on the model should have caught first.
    The CLI reports it as an internal error (exit status 70)."""


class LimitError(KingenError):
    """The work for a model ran past its CPU-time limit (`kingen --time-limit`)."""
