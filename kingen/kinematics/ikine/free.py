"""Free-joint class: 7-joint arms solved by locking one joint (IKFast's free joints), and
8-joint arms by locking two (e.g. a 6R arm on a 2-axis linear base).

Joint K (0-based here, 1-based for users) is *locked*: its elementary transform becomes a
constant of the chain that depends on the input ``qfree`` (its value), so the remaining
6-joint chain ``C0 J1 … C(K) Rz(qfree) … J6 C6`` is an ordinary 6R problem handed to the
class dispatcher (`derive.derive`: spherical wrist, three parallel axes, and whatever class
it learns later, e.g. chain inversion). The symbolic derivation is unchanged: ``cos qfree``
and ``sin qfree`` (or ``qfree`` itself for a prismatic joint) are just further symbols of
the constants. Two free joints K1 < K2 are locked alike at ``qfree_1``, ``qfree_2``
(`free_symbols`: the generated code's ``qfree[0]``, ``qfree[1]``). The sign tests
(`_Samples`) need reachable targets of the *locked* chain with consistent values of qfree,
so they are sampled on the whole arm with qfree = q[K].

The result is a `Solution` of the arm with ``free = (K,)`` or ``(K1, K2)``: each free
joint's step is ``q_K = qfree`` (returned as given), the other steps those of the 6R
solution with its joint symbols renamed to the arm's. For every value of qfree it gives all
solutions of the 6R class (NaN rows where none).

Default K of a 7-joint arm (`DEFAULT_ORDER`): the first joint whose locking leaves a solvable
6R, tried in the order 3, 7, then 1, 2, 4, 5, 6 (1-based): joint 3 is the literature's choice
for SRS arms (KUKA LWR/iiwa: shoulder and wrist stay spherical), joint 7 for the Panda (He &
Liu 2021). Only a revolute joint is free in a 7-joint arm (its `_ikine_nearest` searches an
angle).

Default pair of an 8-joint arm (`default_pairs`): the joints ranked prismatic first (in
chain order: a linear base or rail is the usual redundancy), then the revolute ones in the
order above (3, 7, 1, 2, 4, 5, 6, then 8); the pairs (a, b) with a ranked before b, in
lexicographic order of rank: at most C(8, 2) = 28 pairs, each first put to the dispatcher's
geometric tests (axes meeting or parallel, from numbers) before any sympy solve, so a pair
that fits no class costs milliseconds.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import sympy as sp

from ...model.values import ET, ETS, Robot, joint_symbol
from .chain import _target
from .forms import _Samples
from .solution import FREE_SYMBOLS, IKError, Solution, Step, free_symbols

CLASS = "free joint"
DOF = 7
DEFAULT_ORDER = (2, 6, 0, 1, 3, 4, 5)  # 0-based: joints 3, 7, 1, 2, 4, 5, 6
LOCKED_DOF = 6  # the chain left after locking: a 6R (or 6-joint) arm for the dispatcher


def default_pairs(robot: Robot) -> list[tuple[int, int]]:
    """The pairs (0-based, ascending) of free joints an 8-joint arm tries, in order:
    joints ranked prismatic first, then revolute in DEFAULT_ORDER (joint 8 last); every
    pair of two ranked joints, the better-ranked first (at most 28)."""
    order = [*DEFAULT_ORDER, *range(DOF, robot.n)]
    rank = [j for j in range(robot.n) if robot.structure[j] == "P"]
    rank += [j for j in order if robot.structure[j] != "P"]
    return [tuple(sorted((a, b))) for i, a in enumerate(rank) for b in rank[i + 1:]]


def locked_robot(robot: Robot, ks: tuple[int, ...]) -> Robot:
    """`robot` with each joint of `ks` (0-based, ascending: `free_symbols` order) replaced
    by the constant transform of value ``qfree`` (``-qfree`` for a flipped joint; its
    offset is a separate constant already), the joints after it renumbered, its limit
    dropped. The chain only: base and tool kept."""
    value = dict(zip(ks, free_symbols(len(ks)), strict=True))
    ets = []
    for e in robot.chain:
        if e.joint is None:
            ets.append(e)
        elif e.joint in value:
            ets.append(ET(e.kind, -value[e.joint] if e.flip else value[e.joint]))
        else:
            ets.append(replace(e, joint=e.joint - sum(x < e.joint for x in ks)))
    qlim = tuple(v for j, v in enumerate(robot.qlim) if j not in ks) if robot.qlim else ()
    tag = "_".join(str(x + 1) for x in ks)
    return replace(robot, chain=ETS(tuple(ets), robot.planar), qlim=qlim, links=(),
                   configs={}, name=f"{robot.name}_lock{tag}", free_joint=None)


def _locked_samples(robot: Robot, ks: tuple[int, ...], locked: Robot) -> _Samples:
    """Sample points of the whole arm, read as points of the locked chain: the joint
    symbols renamed (joint j of the arm is joint j − #{k < j} of the chain), each free
    symbol = q[k]."""
    tsyms, _ = _target(locked, "T16")
    samples = _Samples(robot, tsyms, "T16")
    arm = [j for j in range(robot.n) if j not in ks]
    for env in samples.points:
        q = [env.pop(joint_symbol(j)) for j in range(robot.n)]
        for k, s in zip(ks, free_symbols(len(ks)), strict=True):
            env[s] = q[k]
        for i, j in enumerate(arm):
            env[joint_symbol(i)] = q[j]
    return samples


def inverted_samples(samples: _Samples, n: int) -> _Samples:
    """The sample points of a locked chain read for its inverted chain (`inverted`): the
    target T as T⁻¹ = [Rᵀ, −Rᵀ p], joint k as joint n − 1 − k, qfree kept (intermediates
    of an earlier attempt dropped), the free joints' values kept."""
    names = [[f"r{r + 1}{c + 1}" for c in range(3)] + [f"p{'xyz'[r]}"] for r in range(3)]
    syms = [[sp.Symbol(x, real=True) for x in row] for row in names]
    out = copy.copy(samples)
    out.points = []
    for env in samples.points:
        T = np.eye(4)
        for r in range(3):
            for c in range(4):
                T[r, c] = env[syms[r][c]]
        Ti = np.eye(4)
        Ti[:3, :3] = T[:3, :3].T
        Ti[:3, 3] = -T[:3, :3].T @ T[:3, 3]
        new = {syms[r][c]: float(Ti[r, c]) for r in range(3) for c in range(4)}
        new |= {joint_symbol(n - 1 - k): env[joint_symbol(k)] for k in range(n)}
        new |= {s: env[s] for s in FREE_SYMBOLS if s in env}
        out.points.append(new)
    return out


Derive6 = Callable[[Robot, _Samples], Solution]


def derive_locked(robot: Robot, ks: tuple[int, ...], derive: Derive6) -> Solution:
    """The free-joint solution of `robot` with the joints `ks` (0-based, ascending; two
    for an 8-joint arm) free (IKError if the locked 6-joint chain fits no closed-form
    class); `derive(chain, samples)`: the class dispatcher of 6-joint arms
    (`derive.derive`, passed in: it dispatches here)."""
    if robot.planar or robot.n - len(ks) != LOCKED_DOF:
        raise IKError(f"the free-joint class is for spatial arms of {LOCKED_DOF} joints plus "
                      f"their free ones, not {robot.n} joints with {len(ks)} free")
    if len(ks) == 1 and robot.structure[ks[0]] != "R":
        raise IKError(f"joint {ks[0] + 1} is prismatic: only a revolute joint can be free")
    locked = locked_robot(robot, ks)
    inner = derive(locked, _locked_samples(robot, ks, locked))
    arm = [j for j in range(robot.n) if j not in ks]  # joint of the arm for each chain joint
    rename = {joint_symbol(i): joint_symbol(arm[i]) for i in range(len(arm))}
    names = ["qfree"] if len(ks) == 1 else [f"qfree[{i}]" for i in range(len(ks))]
    steps = [Step(joint_symbol(k), s, k, None, f"the free joint: {name}, as given")
             for k, s, name in zip(ks, free_symbols(len(ks)), names, strict=True)]
    for st in inner.steps:
        steps.append(Step(st.symbol.xreplace(rename), st.expr.xreplace(rename),
                          None if st.joint is None else arm[st.joint], st.branch,
                          st.form, st.angle))
    joints = ", ".join(str(x + 1) for x in ks)
    cls = f"{CLASS}{'s' if len(ks) > 1 else ''} {joints} ({inner.cls})"
    return Solution(robot, cls, "T16", inner.target_symbols, steps, inner.branches,
                    inner.sigmas, free=ks)


def _joints(ks: tuple[int, ...]) -> str:
    return ("joint " if len(ks) == 1 else "joints ") + ", ".join(str(x + 1) for x in ks)


def derive_free(robot: Robot, free: tuple[int, ...] | None, derive: Derive6) -> Solution:
    """The free-joint solution with the joints `free` (0-based) free, or, for None, with
    the first of `DEFAULT_ORDER` (7 joints) or `default_pairs` (8 joints) whose locked
    chain is solvable by `derive`; IKError naming the reason for every choice tried
    otherwise."""
    nfree = robot.n - LOCKED_DOF
    if free is not None:
        order = [tuple(sorted(free))]
    elif nfree == 1:
        order = [(k,) for k in DEFAULT_ORDER]
    else:
        order = default_pairs(robot)
    why = []
    for ks in order:
        try:
            return derive_locked(robot, ks, derive)
        except IKError as e:
            # the 6R chain's messages number its own axes: say which joints they are
            arm = ", ".join(str(j + 1) for j in range(robot.n) if j not in ks)
            why.append(f"{_joints(ks)} locked (chain axes 1–6 = joints {arm}): {e.message}")
    arm = f"{robot.n}-joint arm"
    if free is not None:
        raise IKError(f"{arm}, free {_joints(order[0])}: the 6-joint chain left has no "
                      f"closed form: {why[0]}")
    if nfree == 1:
        raise IKError(f"{arm}: locking any one joint leaves a 6-joint chain outside the "
                      "closed-form classes: " + "; ".join(why))
    raise IKError(f"{arm}: locking any pair of joints ({len(order)} pairs tried, prismatic "
                  "joints first) leaves a 6-joint chain outside the closed-form classes: "
                  + "; ".join(why))


def is_free(sol: Solution) -> bool:
    return sol.free is not None


__all__ = ["CLASS", "DEFAULT_ORDER", "default_pairs", "derive_free", "derive_locked",
           "locked_robot", "is_free"]
