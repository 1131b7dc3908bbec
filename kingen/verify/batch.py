"""Check of the batch C (`--batch`, `<name>_batch.c`): built with the vector flags, each
batch function against the numpy reference and against the scalar C function it
vectorises (libmvec's sin and cos are not libm's: within `BATCH_TOLERANCE`)."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from ..kinematics.ikine.solution import Solution
from ..model import sampling
from ..model.values import Robot
from . import ikine, reference
from .harness import Built, call, compile_c
from .report import TOLERANCE, CheckReport, CheckRow, max_error

BATCH_TOLERANCE = 4e-15  # against the scalar function, element by element


def _array(ffi, a: np.ndarray, writable: bool = False):
    return ffi.from_buffer("double[]", a, require_writable=writable) if a.size else ffi.NULL


def check_batch(robot: Robot, files: dict[str, str], solution: Solution | None = None,
                count: int = 1000, seed: int = 1) -> CheckReport:
    """fkine_batch (reference and scalar), jacob0_batch (scalar) at `count` random and
    the named configurations; ikine_batch (scalar, angles compared modulo 2π, and the
    residual of every valid row) on 10 targets per configuration."""
    report = CheckReport(f"{robot.name}_batch", TOLERANCE)
    Q = sampling.with_named(robot, count, seed)
    m = len(Q)
    with tempfile.TemporaryDirectory(prefix="kingen-batch-") as tmp:
        ffi, lib = compile_c(files, robot.name, Path(tmp), batch=True)
    built = Built(robot, ffi, lib, solution=solution)
    rows, cols = robot.pose_shape
    for fname, size in (("fkine", rows * cols), ("jacob0", (3 if robot.planar else 6) * robot.n)):
        out = np.empty((m, size))
        getattr(lib, f"{robot.name}_{fname}_batch")(m, _array(ffi, Q), _array(ffi, out, True))
        (scalar,), _ = call(built, fname, [Q], [(size,)])
        report.rows.append(CheckRow(f"{fname}_batch", "C batch", m, max_error(out, scalar),
                                    BATCH_TOLERANCE, "vs the scalar C"))
        if fname == "fkine":
            report.rows.append(CheckRow("fkine_batch", "C batch", m, max_error(
                out, reference.fkine(robot, Q).reshape(m, size)), TOLERANCE,
                "vs the reference FK"))
    # the free-joint classes have no _ikine_batch (their batch C has fkine, jacob0 and
    # ikine_num only): nothing to check there
    if solution is not None and solution.free is None:
        Qs = np.vstack([sampling.with_degenerate(robot, 10 * m), Q])
        X = np.ascontiguousarray(ikine.targets(solution, Qs))
        S = np.empty((len(X), solution.nsol, robot.n))
        n = np.empty(len(X), dtype=np.intc)
        getattr(lib, f"{robot.name}_ikine_batch")(
            len(X), _array(ffi, X), _array(ffi, S, True),
            ffi.from_buffer("int[]", n, require_writable=True))
        scalar = ikine.c_ikine(built, solution, X)
        same = np.array_equal(np.isnan(S), np.isnan(scalar)) and bool(
            (n == (~np.isnan(scalar).any(axis=2)).sum(axis=1)).all())
        # angles wrapped to (-pi, pi]: one at ±pi may land on the other end
        d = np.remainder(S - scalar + math.pi, 2 * math.pi) - math.pi
        err = float(np.nanmax(np.abs(d), initial=0.0)) if same else math.inf
        report.rows.append(CheckRow("ikine_batch", "C batch", len(X), err, BATCH_TOLERANCE,
                                    "vs the scalar C (mod 2π; same valid rows and counts)"))
        st = ikine.evaluate(solution, Qs, S)
        report.rows.append(CheckRow("ikine_batch", "C batch", st.samples, st.max_residual,
                                    ikine.IK_TOLERANCE, st.note()))
    return report
