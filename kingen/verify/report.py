"""Rows and reports of a numerical check: one row per function and language."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

TOLERANCE = 1e-12


@dataclass
class CheckRow:
    function: str
    language: str
    samples: int
    max_error: float
    tolerance: float = TOLERANCE
    note: str = ""

    @property
    def ok(self) -> bool:
        return self.max_error <= self.tolerance


@dataclass
class CheckReport:
    robot: str
    tolerance: float
    rows: list[CheckRow] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return all(r.ok for r in self.rows)

    def table(self) -> str:
        lines = [f"{'function':<22} {'language':<14} {'samples':>8} {'max abs error':>14} "
                 f"{'tolerance':>10}"]
        for r in self.rows:
            flag = "" if r.ok else "  FAIL"
            note = f"  {r.note}" if r.note else ""
            lines.append(f"{r.function:<22} {r.language:<14} {r.samples:>8} "
                         f"{r.max_error:>14.3e} {r.tolerance:>10.0e}{flag}{note}")
        verdict = "ok" if self.ok else "FAILED"
        lines.append(f"{self.robot}: {verdict}")
        return "\n".join(lines)


def max_error(got: np.ndarray, expected: np.ndarray) -> float:
    """max |got - expected|; inf for a shape mismatch or any non-finite difference."""
    if got.shape != expected.shape:
        return float("inf")
    diff = np.abs(got - expected)
    return float("inf") if not np.all(np.isfinite(diff)) else float(diff.max())
