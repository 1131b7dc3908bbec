"""Check of the forward kinematics: every language against the numpy reference."""

from __future__ import annotations

import numpy as np

from . import reference
from .harness import Built, call
from .report import CheckRow, max_error


def c_fkine(built: Built, Q: np.ndarray) -> np.ndarray:
    """The compiled `<prefix>fkine` at every row of Q: (M, rows, cols)."""
    return call(built, "fkine", [Q], [built.robot.pose_shape])[0][0]


def check_rows(built: Built, Q: np.ndarray) -> list[CheckRow]:
    """fkine in every language against `reference.fkine`."""
    robot = built.robot
    expected = reference.fkine(robot, Q)
    rows = []
    if built.lib is not None:
        rows.append(CheckRow("fkine", "C", len(Q), max_error(c_fkine(built, Q), expected)))
    if built.py is not None:
        got = np.array([built.py.fkine(q.tolist()) for q in Q])
        rows.append(CheckRow("fkine", "Python", len(Q), max_error(got, expected)))
        got = built.py.fkine_batch(Q)
        rows.append(CheckRow("fkine_batch", "Python/numpy", len(Q), max_error(got, expected)))
    return rows
