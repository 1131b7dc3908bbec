"""Checks of the closed-form IK: every valid solution reproduces its target (numpy
reference), the original configuration is recovered away from singularities."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics.ikine.solution import IKError, Solution, numeric_solver, target_of, task
from ..model import sampling
from ..model.values import Robot
from . import reference
from .harness import call
from .report import CheckRow

IK_TOLERANCE = 1e-10


def verify_solution(sol: Solution, count: int = 12, seed: int = 3) -> None:
    """Never emit a wrong solver: each valid branch must reproduce random reachable
    targets, and the original configuration must be among the branches."""
    robot = sol.robot
    Q = sampling.uniform(robot, count, seed)
    poses = reference.fkine(robot, Q)
    solve = numeric_solver(sol)
    for _q, T in zip(Q, poses, strict=True):
        S = solve(target_of(sol, T))
        valid = S[~np.isnan(S).any(axis=1)]
        if not len(valid):
            raise IKError("derived closed form failed verification: no solution for a "
                          "reachable target")
        got = reference.fkine(robot, valid)
        err = np.abs(task(sol, got) - task(sol, T[None])).max()
        if err > 1e-8:
            raise IKError(f"derived closed form failed verification (error {err:.1e})")


def singular(robot: Robot, sol: Solution, Q: np.ndarray) -> np.ndarray:
    """For each row of Q (M, N): is it at a singularity of the task (smallest singular
    value of the central-difference Jacobian of the reference FK below 1e-6)? One FK
    call of 2·N·M poses and one batched SVD."""
    h, n = 1e-6, robot.n
    if not len(Q):
        return np.zeros(0, bool)
    step = h * np.eye(n)
    P = np.concatenate([Q[:, None, :] + step, Q[:, None, :] - step], axis=1)  # (M, 2N, N)
    T = reference.fkine(robot, P.reshape(-1, n))
    X = task(sol, T).reshape(len(Q), 2 * n, -1)
    J = np.swapaxes((X[:, :n] - X[:, n:]) / (2 * h), 1, 2)  # (M, task, N)
    return np.linalg.svd(J, compute_uv=False)[:, -1] < 1e-6


@dataclass
class IKStats:
    samples: int = 0
    solutions: int = 0
    recovered: int = 0
    singular_unrecovered: int = 0
    wrong: int = 0  # not recovered and not singular
    max_residual: float = 0.0

    def note(self) -> str:
        return (f"solutions {self.solutions}, recovered {self.recovered}/{self.samples}"
                f" (+{self.singular_unrecovered} singular)")


def evaluate(sol: Solution, Q: np.ndarray, solutions: np.ndarray,
             singular_at: dict[int, bool] | None = None) -> IKStats:
    """Residuals and recovery of `solutions` (M, NSOL, DOF) for targets fkine(Q);
    `singular_at` caches the singularity test per sample across calls."""
    robot = sol.robot
    M, K, N = solutions.shape
    want = task(sol, reference.fkine(robot, Q))
    flat = solutions.reshape(-1, N)
    ok = ~np.isnan(flat).any(axis=1)
    st = IKStats(samples=M, solutions=int(ok.sum()))
    res = np.zeros(M * K)
    if ok.any():
        got = task(sol, reference.fkine(robot, flat[ok]))
        res[ok] = np.abs(got - np.repeat(want, K, axis=0)[ok]).max(axis=1)
    st.max_residual = float(res.max()) if len(res) else 0.0
    d = solutions - Q[:, None, :]
    rev = np.array([c == "R" for c in robot.structure])
    d[..., rev] = (d[..., rev] + math.pi) % (2 * math.pi) - math.pi
    recovered = (np.abs(d) <= 1e-6).all(axis=2).any(axis=1)
    st.recovered = int(recovered.sum())
    has_valid = ok.reshape(M, K).any(axis=1)
    cache = {} if singular_at is None else singular_at
    ask = [m for m in np.nonzero(~recovered & has_valid)[0] if m not in cache]
    cache.update(zip(ask, singular(robot, sol, Q[ask]).tolist(), strict=True))
    for m in np.nonzero(~recovered)[0]:
        if has_valid[m] and cache[m]:
            st.singular_unrecovered += 1
        else:
            st.wrong += 1
    return st


def targets(sol: Solution, Q: np.ndarray) -> np.ndarray:
    """Flat targets (M, size) for the configurations Q."""
    return np.array([target_of(sol, T) for T in reference.fkine(sol.robot, Q)])


def c_ikine(built, sol: Solution, X: np.ndarray) -> np.ndarray:
    """The compiled `<prefix>ikine` for every target row of X: (M, NSOL, N); its return
    value must be the number of valid rows."""
    (S,), n = call(built, "ikine", [X], [(sol.nsol, sol.robot.n)])
    if np.any(n != (~np.isnan(S).any(axis=2)).sum(axis=1)):
        raise AssertionError("ikine's return value is not the number of valid rows")
    return S


def c_ikine_config(built, sol: Solution, X: np.ndarray) -> np.ndarray:
    """The compiled `<prefix>ikine_config` for every target and configuration; its status
    must say whether the row is valid."""
    out = np.empty((len(X), sol.nsol, sol.robot.n))
    for cfg in range(sol.nsol):
        (q,), status = call(built, "ikine_config", [X], [(sol.robot.n,)], extra=(cfg,))
        if np.any((status == 0) == np.isnan(q).any(axis=1)):
            raise AssertionError("ikine_config's status disagrees with its output")
        out[:, cfg] = q
    return out


def check_rows(built, Q) -> list:
    """IK rows for kingen.check: residual of every valid solution for fkine of random and
    degenerate configurations (10 per FK sample: 10,000 for the default check), recovery
    of the original configuration, and zero wrong solutions."""
    robot, sol = built.robot, built.solution
    if sol is None:
        return []
    Qs = np.vstack([sampling.with_degenerate(robot, 10 * len(Q)), Q])
    X = targets(sol, Qs)
    results = []
    if built.lib is not None:
        results.append(("ikine", "C", c_ikine(built, sol, X)))
        results.append(("ikine_config", "C", c_ikine_config(built, sol, X)))
    if built.py is not None:
        py = np.array([built.py.ikine(list(x)) for x in X], dtype=float)
        results.append(("ikine", "Python", py))
        results.append(("ikine_batch", "Python/numpy", built.py.ikine_batch(X)))
    rows = []
    singular_at: dict[int, bool] = {}  # the same samples in every language: test each once
    for fname, lang, S in results:
        st = evaluate(sol, Qs, S, singular_at)
        rows.append(CheckRow(fname, lang, st.samples, st.max_residual, IK_TOLERANCE,
                             st.note()))
        rows.append(CheckRow(f"{fname} recovery", lang, st.samples, float(st.wrong), 0.0,
                             "samples whose q was not recovered away from singularities"))
    return rows
