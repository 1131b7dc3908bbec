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
    for q, T in zip(Q, poses, strict=True):
        S = solve(target_of(sol, T, q))
        valid = S[~np.isnan(S).any(axis=1)]
        if not len(valid):
            raise IKError("derived closed form failed verification: no solution for a "
                          "reachable target")
        got = reference.fkine(robot, valid)
        err = np.abs(task(sol, got) - task(sol, T[None])).max()
        if err > 1e-8:
            raise IKError(f"derived closed form failed verification (error {err:.1e})")


def at_singularity(robot: Robot, sol: Solution, Q: np.ndarray, threshold: float = 1e-6
                   ) -> np.ndarray:
    """For each row of Q (M, N): is it at a singularity of the task (smallest singular
    value of the central-difference Jacobian of the reference FK below `threshold`)?
    One FK call of 2·N·M poses and one batched SVD."""
    h, n = 1e-6, robot.n
    if not len(Q):
        return np.zeros(0, bool)
    step = h * np.eye(n)
    P = np.concatenate([Q[:, None, :] + step, Q[:, None, :] - step], axis=1)  # (M, 2N, N)
    T = reference.fkine(robot, P.reshape(-1, n))
    X = task(sol, T).reshape(len(Q), 2 * n, -1)
    J = np.swapaxes((X[:, :n] - X[:, n:]) / (2 * h), 1, 2)  # (M, task, N)
    if sol.free is not None:  # the free joints are given: singular means the locked chain is
        J = np.delete(J, list(sol.free), axis=2)
    return np.linalg.svd(J, compute_uv=False)[:, -1] < threshold



@dataclass
class IKStats:
    samples: int = 0
    solutions: int = 0
    recovered: int = 0
    singular_unrecovered: int = 0
    singular_none: int = 0  # free-joint class: no valid row, at a singularity
    wrong: int = 0  # not recovered and not singular
    max_residual: float = 0.0

    def note(self) -> str:
        none = (f", {self.singular_none} singular without a solution" if self.singular_none
                else "")
        return (f"solutions {self.solutions}, recovered {self.recovered}/{self.samples}"
                f" (+{self.singular_unrecovered} singular{none})")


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
    # The free-joint class at a singularity of its locked chain may find no solution: at
    # the arm stretched along axis 1 (iiwa: q2, q4 in {0, pi}) q1 is free, but the acos of
    # the elbow leaves ~1e-8 m of residue where the shoulder equation needs 0. Such
    # samples are counted apart (singular_none), never as recovered.
    none_ok = sol.free is not None
    ask = [m for m in np.nonzero(~recovered & (has_valid | none_ok))[0] if m not in cache]
    cache.update(zip(ask, at_singularity(robot, sol, Q[ask]).tolist(), strict=True))
    for m in np.nonzero(~recovered)[0]:
        if has_valid[m] and cache[m]:
            st.singular_unrecovered += 1
        elif none_ok and cache[m]:
            st.singular_none += 1
        else:
            st.wrong += 1
    return st


def targets(sol: Solution, Q: np.ndarray) -> np.ndarray:
    """Flat targets (M, size) for the configurations Q (the free-joint class: the pose
    alone; its qfree is passed apart)."""
    if sol.free is not None:
        return reference.fkine(sol.robot, Q).reshape(len(Q), -1)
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


def c_ikine_nearest(built, sol: Solution, X: np.ndarray, P: np.ndarray) -> np.ndarray:
    """The compiled `<prefix>ikine_nearest` for every target row of X from q_prev = the
    row of P: (M, N); its status must say whether the row is valid."""
    (q,), status = call(built, "ikine_nearest", [X, P], [(sol.robot.n,)])
    if np.any((status == 0) == np.isnan(q).any(axis=1)):
        raise AssertionError("ikine_nearest's status disagrees with its output")
    return q


def _representative(robot: Robot, Q: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Each revolute joint of Q moved by 2πk (|k| ≤ 3, by enumeration) to the value within
    its limits nearest P; NaN where none is (prismatic joints: NaN outside the limits)."""
    out = np.full(Q.shape, np.nan)
    for j, (kind, lim) in enumerate(zip(robot.structure, robot.limits(), strict=True)):
        shifts = np.arange(-3, 4) * 2 * math.pi if kind == "R" else np.zeros(1)
        cand = Q[:, j, None] + shifts  # (M, 7)
        if lim is not None:
            cand[(cand < lim[0]) | (cand > lim[1])] = np.nan
        dist = np.where(np.isnan(cand), np.inf, np.abs(cand - P[:, j, None]))
        k = np.argmin(dist, axis=1)
        out[:, j] = cand[np.arange(len(Q)), k]
    return out


@dataclass
class NearestStats:
    samples: int = 0
    found: int = 0
    max_residual: float = 0.0
    recovered: int = 0
    within: int = 0  # samples whose q (moved by 2π toward q_prev) is within the limits
    singular: int = 0  # neither recovered nor nearer than q, at a singularity
    wrong: int = 0  # a solution farther from q_prev than q itself, or none, not singular

    def note(self) -> str:
        return (f"found {self.found}, q recovered {self.recovered}/{self.within} within "
                f"the limits (+{self.singular} singular)")


def evaluate_nearest(sol: Solution, Q: np.ndarray, P: np.ndarray, got: np.ndarray,
                     near: float = 1e-7, recover: float = 1e-6, singular: float = 1e-6,
                     margin: float = 1e-8, single: bool = False) -> NearestStats:
    """`got` (M, N), ikine_nearest of fkine(Q) from q_prev P: every solution reproduces
    its target and lies within the limits, and where q (moved by 2π toward P) is within
    the limits by `margin` (a solution on a limit may be computed just outside it and
    rejected), `got` is no farther from P than q (Euclidean, within `near`), away from
    singularities (`at_singularity` at `singular`); recovered: q to `recover`. `single`: the
    float code, whose limits are the float-rounded ones."""
    robot = sol.robot
    st = NearestStats(samples=len(Q))
    ok = ~np.isnan(got).any(axis=1)
    st.found = int(ok.sum())
    lim = [(-np.inf, np.inf) if v is None else v for v in robot.limits()]
    lo, hi = np.array(lim, dtype=float).T
    if single:  # the limits as the float code spells them
        lo, hi = lo.astype(np.float32).astype(float), hi.astype(np.float32).astype(float)
    if np.any(ok & ((got < lo) | (got > hi)).any(axis=1)):
        st.max_residual = math.inf  # outside the limits counts as wrong
    elif ok.any():
        want = task(sol, reference.fkine(robot, Q[ok]))
        st.max_residual = float(np.abs(task(sol, reference.fkine(robot, got[ok])) - want).max())
    rep = _representative(robot, Q, P)
    has = ~np.isnan(rep).any(axis=1)
    interior = has & ((rep >= lo + margin) & (rep <= hi - margin)).all(axis=1)
    d_got = np.where(ok, np.sqrt(((got - P) ** 2).sum(axis=1)), np.inf)
    d_rep = np.sqrt(((rep - P) ** 2).sum(axis=1))
    recovered = ok & has & (np.abs(got - rep) <= recover).all(axis=1)
    st.recovered = int(recovered.sum())
    doubt = np.nonzero(interior & ~recovered & ~(d_got <= d_rep + near))[0]
    # free-joint class: no solution at a singularity of the locked chain (the arm
    # stretched along axis 1, see `evaluate`) counts as singular too
    asked = doubt if sol.free is not None else doubt[ok[doubt]]
    at = dict(zip(asked.tolist(), at_singularity(robot, sol, Q[asked], singular).tolist(),
                  strict=True))
    for m in doubt:
        if (ok[m] or sol.free is not None) and at[m]:
            st.singular += 1
        else:
            st.wrong += 1
    st.within = int(has.sum())
    return st


def nearest_inputs(robot: Robot, Qs: np.ndarray, seed: int = 11) -> np.ndarray:
    """q_prev for targets fkine(Qs): q plus noise of 1e-5, and on a third of the revolute
    joints ±2π where that stays within the limits (unlimited joints: ±2π or ±4π)."""
    rng = np.random.default_rng(seed)
    P = Qs + rng.uniform(-1e-5, 1e-5, Qs.shape)
    for j, (kind, lim) in enumerate(zip(robot.structure, robot.limits(), strict=True)):
        if kind != "R":
            continue
        turns = rng.choice([-2, -1, 1, 2] if lim is None else [-1, 1], size=len(Qs))
        shifted = Qs[:, j] + 2 * math.pi * turns
        use = rng.random(len(Qs)) < 1 / 3
        if lim is not None:
            use &= (shifted >= lim[0]) & (shifted <= lim[1])
        P[use, j] += 2 * math.pi * turns[use]
    return P


def free_values(sol: Solution, Q: np.ndarray) -> np.ndarray:
    """The free joints' values of the configurations Q (M, N), as ikine_free takes them:
    (M,) for one free joint, (M, 2) for two."""
    return Q[:, sol.free[0]] if len(sol.free) == 1 else Q[:, list(sol.free)]


def c_ikine_free(built, sol: Solution, X: np.ndarray, qfree: np.ndarray) -> np.ndarray:
    """The compiled `<prefix>ikine_free(T, qfree, q)` for every target row of X at the
    free joint's value qfree[m] (two free joints: the pair qfree[m] of (M, 2), passed as
    `qfree[2]`): (M, NSOL, N); its return value must be the number of valid rows."""
    ffi, lib = built.ffi, built.lib
    ctype = "float" if built.real == "float" else "double"
    fn = getattr(lib, built.prefix + "ikine_free")
    t = ffi.new(f"{ctype}[]", X.shape[1])
    pair = ffi.new(f"{ctype}[2]") if len(sol.free) == 2 else None
    out = ffi.new(f"{ctype}[]", sol.nsol * sol.robot.n)
    q = ffi.cast(ffi.typeof(fn).args[2], out)
    S = np.empty((len(X), sol.nsol, sol.robot.n))
    for m, (x, qf) in enumerate(zip(X, qfree, strict=True)):
        t[0:len(x)] = [float(v) for v in x]
        if pair is not None:
            pair[0:2] = [float(v) for v in qf]
        n = fn(t, float(qf) if pair is None else pair, q)
        S[m] = np.array(ffi.unpack(out, sol.nsol * sol.robot.n)).reshape(sol.nsol, -1)
        if n != int((~np.isnan(S[m]).any(axis=1)).sum()):
            raise AssertionError("ikine_free's return value is not the number of valid rows")
    return S


def far_targets(sol: Solution) -> np.ndarray:
    """Targets 1 km out on each axis (unreachable for any arm kingen checks), flat."""
    out = []
    n = 3 if sol.target == "T9" else 4
    for axis in range(n - 1):
        T = np.eye(n)
        T[axis, -1] = 1e3
        out.append(T.reshape(-1))
    return np.array(out)


def free_rows(built, Qs: np.ndarray, X: np.ndarray) -> list[tuple[str, str, np.ndarray]]:
    """(function, language, solutions) of the free-joint class at qfree = each sample's
    own value of the free joints (C, scalar Python, numpy batch)."""
    sol = built.solution
    QF = free_values(sol, Qs)
    results = []
    if built.lib is not None:
        results.append(("ikine_free", "C", c_ikine_free(built, sol, X, QF)))
    if built.py is not None:
        py = np.array([built.py.ikine_free(list(x), qf) for x, qf in zip(X, QF, strict=True)],
                      dtype=float)
        results.append(("ikine_free", "Python", py))
        results.append(("ikine_free_batch", "Python/numpy", built.py.ikine_free_batch(X, QF)))
    return results


def free_reachability(built, lang: str) -> CheckRow:
    """Unreachable targets (1 km out) give NaN rows at every value of the free joint
    (two free joints: 9 pairs, the second value running backwards)."""
    sol = built.solution
    far = far_targets(sol)
    qf = np.linspace(-math.pi, math.pi, 9)
    if len(sol.free) == 2:
        qf = np.column_stack([qf, qf[::-1]])
    X = np.repeat(far, len(qf), axis=0)
    QF = np.tile(qf, (len(far),) + (1,) * (qf.ndim - 1))
    if lang.startswith("C"):
        S = c_ikine_free(built, sol, X, QF)
    else:
        S = np.array([built.py.ikine_free(list(x), f) for x, f in zip(X, QF, strict=True)])
    valid = int((~np.isnan(S).any(axis=2)).sum())
    return CheckRow("ikine_free reachability", lang, len(X), float(valid), 0.0,
                    "valid rows for targets 1 km away, qfree in [-pi, pi]")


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
    if sol.free is not None:
        results = free_rows(built, Qs, X)
    elif built.lib is not None:
        results.append(("ikine", "C", c_ikine(built, sol, X)))
        results.append(("ikine_config", "C", c_ikine_config(built, sol, X)))
    if built.py is not None and sol.free is None:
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
    if sol.free is not None:
        rows += [free_reachability(built, lang) for lang, ok in
                 (("C", built.lib is not None), ("Python", built.py is not None)) if ok]
        if len(sol.free) == 2:  # no ikine_nearest for two free joints
            return rows
        # the scalar Python search (up to MAX_FREE_CALLS ikine_free calls a target) on
        # the first FREE_PYTHON_NEAREST targets: the whole set takes minutes
        return rows + nearest_rows(built, Qs, X, python_samples=FREE_PYTHON_NEAREST)
    return rows + nearest_rows(built, Qs, X)


FREE_PYTHON_NEAREST = 500
# The free-joint search resolves qfree to ~1e-6 rad. Next to the edge of the range of
# qfree for which the locked chain reaches the target (a square-root singularity of it:
# an acos at ±1) the joints move as √(edge − qfree), so the nearest solution is found to
# ~1e-3 rad only; such samples (σ_min of the locked chain's Jacobian below FREE_SINGULAR;
# 6 of 11,022 for the iiwa) count as singular in the nearest rows.
FREE_SINGULAR = 1e-3


# float: margins of distances and recovery, and singular within float precision
FLOAT_NEAREST = {"near": 1e-2, "recover": 1e-3, "singular": 1e-4, "margin": 1e-4,
                 "single": True}


def nearest_rows(built, Qs: np.ndarray, X: np.ndarray, tolerance: float = IK_TOLERANCE,
                 python_samples: int | None = None) -> list:
    """ikine_nearest from q_prev near each q (`nearest_inputs`): residual, and no solution
    farther from q_prev than q itself away from singularities (C, numpy batch, and the
    scalar Python, on the first `python_samples` targets if given; float C with looser
    margins, FLOAT_NEAREST)."""
    robot, sol = built.robot, built.solution
    P = nearest_inputs(robot, Qs)
    single = built.real == "float"
    lang = "C float" if single else "C"
    margins = FLOAT_NEAREST if single else {}
    if sol.free is not None:
        margins = margins | {"singular": FREE_SINGULAR}
    results = []
    if built.lib is not None:
        results.append((lang, Qs, P, c_ikine_nearest(built, sol, X, P)))
    if built.py is not None:
        k = python_samples
        pairs = zip(X[:k], P[:k], strict=True)
        py = np.array([built.py.ikine_nearest(list(x), list(p)) for x, p in pairs], dtype=float)
        results.append(("Python", Qs[:k], P[:k], py))
        if sol.free is not None:  # its batch is a loop over the scalar one
            results.append(("Python/numpy", Qs[:k], P[:k],
                            built.py.ikine_nearest_batch(X[:k], P[:k])))
        else:
            results.append(("Python/numpy", Qs, P, built.py.ikine_nearest_batch(X, P)))
    rows = []
    for lang_, Qk, Pk, got in results:
        st = evaluate_nearest(sol, Qk, Pk, got, **margins)
        fname = "ikine_nearest" if lang_ != "Python/numpy" else "ikine_nearest_batch"
        rows.append(CheckRow(fname, lang_, st.samples, st.max_residual, tolerance, st.note()))
        rows.append(CheckRow(f"{fname} nearest", lang_, st.samples, float(st.wrong), 0.0,
                             "samples with a solution farther from q_prev than q, away from "
                             "singularities"))
    return rows
