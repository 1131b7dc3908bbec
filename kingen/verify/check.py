"""Numerical check of generated code: compile the C with cffi, import the Python, and
compare every function with the independent numpy reference (`kingen.verify.reference`).
One checker per function kind, in report order."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from ..codegen import backends
from ..codegen.lower.ikine_num import FLOAT_DEFAULTS
from ..kinematics.ikine.solution import Solution, numeric_solver
from ..model import sampling
from ..model.values import Robot
from . import fkine, ikine, ikine_num, jacobian, reference, urdf
from .harness import Built, build, call, compile_c
from .report import TOLERANCE, CheckReport, CheckRow

CHECKERS = (fkine.check_rows, urdf.check_rows, jacobian.check_rows, ikine.check_rows,
            ikine_num.check_rows)
FLOAT_FK_TOLERANCE = 1e-5
FLOAT_IK_TOLERANCE = 1e-3


def check(robot: Robot, files: dict[str, str], solution: Solution | None = None,
          count: int = 1000, seed: int = 1, tolerance: float = TOLERANCE,
          samples: int | None = None) -> CheckReport:
    """Compare every generated language in `files` (double precision) with the numpy
    reference at `count` random and every named configuration; `solution` is the
    closed-form IK the files were generated from, if any. `samples=N` is a quick check
    (e.g. in a notebook): N configurations, and 10 IK targets per configuration."""
    if samples is not None:
        count = samples
    Q = sampling.with_named(robot, count, seed)
    report = CheckReport(robot.name, tolerance)
    with tempfile.TemporaryDirectory(prefix="kingen-check-") as tmp:
        built = build(robot, files, Path(tmp), solution)
        for checker in CHECKERS:
            report.rows.extend(checker(built, Q))
    return report


def _float_manipulability_and_ikine_num(built: Built, Q: np.ndarray) -> list[CheckRow]:
    """Float manipulabilities against the singular values of the central-difference
    Jacobian of the reference (relative to max(1, w)), and the float numerical IK on
    random reachable targets judged with the double reference FK (as
    `ikine_num.check_rows`, at the float tolerance)."""
    robot = built.robot
    rows = []
    j0, _ = jacobian.fd_jacobians(robot, Q)
    ntrans = 2 if robot.planar else 3
    for fname, J in (("manipulability", j0), ("manipulability_trans", j0[:, :ntrans])):
        got = call(built, fname, [Q], [])[1]
        want = jacobian.yoshikawa(J)
        rows.append(CheckRow(fname, "C float", len(Q),
                             float(np.max(np.abs(got - want) / np.maximum(1.0, want))),
                             FLOAT_FK_TOLERANCE, "relative to max(1, w), vs finite differences"))
    k = ikine_num.CHECK_TARGETS["Python/numpy"] // 10
    _, T, Q0 = ikine_num.random_targets(robot, k, ikine_num.CHECK_SEED)
    solve = ikine_num.c_solver(built)
    res = [solve(t, q0) for t, q0 in zip(T, Q0, strict=True)]
    stats = ikine_num.summary(res, T, robot, tol=FLOAT_DEFAULTS["tol"])
    rows.append(ikine_num.row("ikine_num", "C float", stats, k,
                              ikine_num.FLOAT_REPRODUCE_TOLERANCE))
    return rows


def check_float(robot: Robot, files: dict[str, str], solution: Solution | None = None,
                count: int = 1000, seed: int = 1) -> CheckReport:
    """The single-precision C (`<name>_f.c`) against the double numpy reference: FK
    position and rotation errors, manipulability, the numerical IK on 1,000 random
    reachable targets, the IK residual of every valid solution (evaluated in
    double), and that unreachable targets are still flagged."""
    name = backends.C_FLOAT.stem(robot)
    report = CheckReport(name, FLOAT_FK_TOLERANCE)
    Q = sampling.with_named(robot, count, seed)
    with tempfile.TemporaryDirectory(prefix="kingen-float-") as tmp:
        ffi, lib = compile_c(files, name, Path(tmp))
        built = Built(robot, ffi, lib, real="float", solution=solution)
        rows, cols = robot.pose_shape
        d = np.abs(fkine.c_fkine(built, Q) - reference.fkine(robot, Q))
        report.rows.append(CheckRow("fkine position", "C float", len(Q),
                                    float(d[:, :-1, -1].max()), FLOAT_FK_TOLERANCE))
        report.rows.append(CheckRow("fkine rotation", "C float", len(Q),
                                    float(d[:, :-1, :-1].max()), FLOAT_FK_TOLERANCE))
        report.rows.extend(_float_manipulability_and_ikine_num(built, Q))
        sol = solution
        if sol is None:
            return report
        X = ikine.targets(sol, Q)
        if sol.free is not None:
            S = ikine.c_ikine_free(built, sol, X, ikine.free_values(sol, Q))
            st = ikine.evaluate(sol, Q, S)
            report.rows.append(CheckRow("ikine_free residual", "C float", st.samples,
                                        st.max_residual, FLOAT_IK_TOLERANCE, st.note()))
            if len(sol.free) == 1:  # no ikine_nearest for two free joints
                report.rows.extend(ikine.nearest_rows(built, Q, X, FLOAT_IK_TOLERANCE))
            report.rows.append(ikine.free_reachability(built, "C float"))
            return report
        st = ikine.evaluate(sol, Q, ikine.c_ikine(built, sol, X))
        report.rows.append(CheckRow("ikine residual", "C float", st.samples, st.max_residual,
                                    FLOAT_IK_TOLERANCE, st.note()))
        report.rows.extend(ikine.nearest_rows(built, Q, X, FLOAT_IK_TOLERANCE))
        # reachability must agree with double precision: targets 1 km out on each axis
        solve = numeric_solver(sol)
        far = []
        for axis in range(cols - 1):
            if sol.target.startswith("T"):
                T = np.eye(rows)
                T[axis, -1] = 1e3
                far.append(T.reshape(-1))
            else:
                p = np.zeros(cols - 1)
                p[axis] = 1e3
                far.append(p)
        S = ikine.c_ikine(built, sol, np.array(far))
        disagree = sum(int((~np.isnan(s).any(axis=1)).sum())
                       != int((~np.isnan(solve(list(x))).any(axis=1)).sum())
                       for s, x in zip(S, far, strict=True))
        report.rows.append(CheckRow("ikine reachability", "C float", cols - 1, float(disagree),
                                    0.0, "targets 1 km away: float and double agree"))
    return report
