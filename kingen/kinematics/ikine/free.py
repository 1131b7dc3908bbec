"""Free-joint class: 7-joint arms solved by locking one joint (IKFast's free joints).

Joint K (0-based here, 1-based for users) is *locked*: its elementary transform becomes a
constant of the chain that depends on the input ``qfree`` (its value), so the remaining
6-joint chain ``C0 J1 … C(K) Rz(qfree) … J6 C6`` is an ordinary 6R problem handed to the
class dispatcher (`derive.derive`: spherical wrist, three parallel axes, and whatever class
it learns later, e.g. chain inversion). The symbolic derivation is unchanged: ``cos qfree``
and ``sin qfree`` are just further symbols of the constants. Its sign tests (`_Samples`)
need reachable targets of the *locked* chain with consistent values of qfree, so they are
sampled on the 7-joint arm with qfree = q[K].

The result is a `Solution` of the 7-joint arm with ``free = K``: joint K's step is
``q_K = qfree`` (returned as given), the other steps those of the 6R solution with its
joint symbols renamed to the arm's. For every value of qfree it gives all solutions of the
6R class (NaN rows where none).

Default K (`DEFAULT_ORDER`): the first joint whose locking leaves a solvable 6R, tried in
the order 3, 7, then 1, 2, 4, 5, 6 (1-based): joint 3 is the literature's choice for SRS arms
(KUKA LWR/iiwa: shoulder and wrist stay spherical), joint 7 for the Panda (He & Liu 2021).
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
from .solution import QFREE, IKError, Solution, Step

CLASS = "free joint"
DOF = 7
DEFAULT_ORDER = (2, 6, 0, 1, 3, 4, 5)  # 0-based: joints 3, 7, 1, 2, 4, 5, 6


def locked_robot(robot: Robot, k: int) -> Robot:
    """`robot` with joint `k` (0-based) replaced by the constant transform of value
    ``qfree`` (``-qfree`` for a flipped joint; its offset is a separate constant already),
    the joints after it renumbered, its limit dropped. The chain only: base and tool kept."""
    ets = []
    for e in robot.chain:
        if e.joint is None:
            ets.append(e)
        elif e.joint == k:
            ets.append(ET(e.kind, -QFREE if e.flip else QFREE))
        else:
            ets.append(replace(e, joint=e.joint - (e.joint > k)))
    qlim = tuple(v for j, v in enumerate(robot.qlim) if j != k) if robot.qlim else ()
    return replace(robot, chain=ETS(tuple(ets), robot.planar), qlim=qlim, links=(),
                   configs={}, name=f"{robot.name}_lock{k + 1}")


def _locked_samples(robot: Robot, k: int, locked: Robot) -> _Samples:
    """Sample points of the 7-joint arm, read as points of the locked chain: the joint
    symbols renamed (joint j > k of the arm is joint j − 1 of the chain), qfree = q[k]."""
    tsyms, _ = _target(locked, "T16")
    samples = _Samples(robot, tsyms, "T16")
    for env in samples.points:
        q = [env.pop(joint_symbol(j)) for j in range(robot.n)]
        env[QFREE] = q[k]
        for j in range(robot.n):
            if j != k:
                env[joint_symbol(j - (j > k))] = q[j]
    return samples


def inverted_samples(samples: _Samples, n: int) -> _Samples:
    """The sample points of a locked chain read for its inverted chain (`inverted`): the
    target T as T⁻¹ = [Rᵀ, −Rᵀ p], joint k as joint n − 1 − k, qfree kept (intermediates
    of an earlier attempt dropped)."""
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
        new[QFREE] = env[QFREE]
        out.points.append(new)
    return out


Derive6 = Callable[[Robot, _Samples], Solution]


def derive_locked(robot: Robot, k: int, derive: Derive6) -> Solution:
    """The free-joint solution of `robot` with joint `k` (0-based) free (IKError if the
    locked 6R chain fits no closed-form class); `derive(chain, samples)`: the class
    dispatcher of 6-joint arms (`derive.derive`, passed in: it dispatches here)."""
    if robot.n != DOF or robot.planar:
        raise IKError(f"the free-joint class is for spatial 7-joint arms, not "
                      f"{robot.n} joints")
    if robot.structure[k] != "R":
        raise IKError(f"joint {k + 1} is prismatic: only a revolute joint can be free")
    locked = locked_robot(robot, k)
    inner = derive(locked, _locked_samples(robot, k, locked))
    arm = [j for j in range(robot.n) if j != k]  # joint of the arm for each chain joint
    rename = {joint_symbol(i): joint_symbol(arm[i]) for i in range(len(arm))}
    steps = [Step(joint_symbol(k), QFREE, k, None, "the free joint: qfree, as given")]
    for st in inner.steps:
        steps.append(Step(st.symbol.xreplace(rename), st.expr.xreplace(rename),
                          None if st.joint is None else arm[st.joint], st.branch,
                          st.form, st.angle))
    cls = f"{CLASS} {k + 1} ({inner.cls})"
    return Solution(robot, cls, "T16", inner.target_symbols, steps, inner.branches,
                    inner.sigmas, free=k)


def derive_free(robot: Robot, free: int | None, derive: Derive6) -> Solution:
    """The free-joint solution with joint `free` (0-based) free, or, for None, with the
    first joint of `DEFAULT_ORDER` whose locked chain is solvable by `derive`; IKError
    naming the reason for every joint tried otherwise."""
    order = DEFAULT_ORDER if free is None else (free,)
    why = []
    for k in order:
        try:
            return derive_locked(robot, k, derive)
        except IKError as e:
            # the 6R chain's messages number its own axes: say which joints they are
            arm = ", ".join(str(j + 1) for j in range(robot.n) if j != k)
            why.append(f"joint {k + 1} locked (chain axes 1–6 = joints {arm}): {e.message}")
    if free is not None:
        raise IKError(f"7-joint arm, free joint {free + 1}: the 6-joint chain left has no "
                      f"closed form: {why[0]}")
    raise IKError("7-joint arm: locking any one joint leaves a 6-joint chain outside the "
                  "closed-form classes: " + "; ".join(why))


def is_free(sol: Solution) -> bool:
    return sol.free is not None


__all__ = ["CLASS", "DEFAULT_ORDER", "derive_free", "derive_locked", "locked_robot",
           "is_free"]
