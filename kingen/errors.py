"""Errors kingen reports to users: one line naming the file, the line and what was expected."""

from __future__ import annotations


class KingenError(Exception):
    """A user-facing error; the CLI prints it and exits with status 2."""

    def __init__(self, message: str, file: str | None = None, line: int | None = None,
                 column: int | None = None):
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.column = column

    def __str__(self) -> str:
        where = ""
        if self.file is not None:
            where = str(self.file)
            if self.line is not None:
                where += f":{self.line}"
                if self.column is not None:
                    where += f":{self.column}"
            where += ": "
        return f"{where}error: {self.message}"


class ModelError(KingenError):
    """A model file (or ETS string) is malformed."""


class CheckError(KingenError):
    """Generated code disagrees with the numpy reference, or did not build."""
