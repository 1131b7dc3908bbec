"""Chain inversion: 6-joint arms that are in a class only when read from the tool back to the
base ("wrist first": axes 1–3 meet in a point, or axes 3, 4, 5 parallel with axes 1 and 2
meeting, or axes 2, 3, 4 meet).

With ``T(q) = B · C0 J1(q1) C1 … J6(q6) C6 · E`` (base B, tool E), the inverse is

    T(q)⁻¹ = E⁻¹ · C6⁻¹ J6(q6)⁻¹ C5⁻¹ … J1(q1)⁻¹ C0⁻¹ · B⁻¹,

again a serial chain: every constant elementary transform inverted (its value negated),
every joint element with its flip toggled (``R_a(q)⁻¹ = R_a(−q)``), so that it keeps the
same variable, and the order reversed. Joint k of the inverted arm (0-based) is joint
n − 1 − k of the arm, with its limits; base and tool swap, inverted. The inverted arm is
derived by the forward classes (`wrist`, `parallel`, `mid`), and its solution mapped back: its
target is ``T⁻¹ = [Rᵀ, −Rᵀ p]`` (the rotation entries are the transposed target entries,
the position three steps), its joints renamed k → n − 1 − k.
"""

from __future__ import annotations

import re
from collections.abc import Callable

import sympy as sp

from ...model.values import ET, ETS, Robot, joint_symbol
from .chain import _split, _target
from .mid import CLASS as MID
from .mid import INVERTED as MID_INVERTED
from .mid import failure as mid_failure
from .parallel import CLASS as PARALLEL
from .parallel import failure as parallel_failure
from .parallel import wrist_failure
from .solution import IKError, Solution, Step
from .wrist import INVERTED as WRIST
from .wrist import _wrist_centre

PARALLEL_INVERTED = "three parallel axes (axes 3–5 parallel, axes 1 and 2 meet, chain inverted)"
CLASSES = {"spherical wrist": WRIST, PARALLEL: PARALLEL_INVERTED, MID: MID_INVERTED}
# the branches of the inverted arm, named for the arm itself: the inverted wrist is the flip
# of the base joints, the inverted shoulder the joint at the tool
BRANCHES = {"wrist": "base wrist", "shoulder": "tool shoulder", "elbow": "elbow"}


def _invert_ets(ets: ETS, n: int) -> ETS:
    """The inverse of an ETS as an ETS: reversed, constants negated, joints renamed
    k → n − 1 − k with their flip toggled (the same variable, the inverse motion)."""
    out = [ET(e.kind, joint=n - 1 - e.joint, flip=not e.flip) if e.is_joint
           else ET(e.kind, -e.value) for e in reversed(ets.ets)]
    return ETS(tuple(out), ets.planar)


def invert(robot: Robot) -> Robot:
    """The arm read from the tool to the base: FK ``T'(q') = T(q)⁻¹`` with q'_k = q_{n−1−k}
    (0-based); limits reversed with the joints, named constants kept."""
    n = robot.n
    return Robot(name=robot.name, chain=_invert_ets(robot.chain, n),
                 base=_invert_ets(robot.tool, n), tool=_invert_ets(robot.base, n),
                 convention="ets", parameters=dict(robot.parameters),
                 qlim=tuple(reversed(robot.qlim)), units=robot.units)


def _renumber(text: str, n: int) -> str:
    """q-numbers of the inverted chain (1-based) in a text, as the arm's."""
    return re.sub(r"\bq(\d+)", lambda m: f"q{n + 1 - int(m.group(1))}", text)


def failure(robot: Robot) -> str | None:
    """Why the inverted chain is in neither 6R class, in the arm's numbering (None if its
    geometry fits one: then the derivation itself said why it failed)."""
    inv = invert(robot)
    chain = _split(inv)
    n = robot.n

    def number(k: int) -> int:  # inverted axis k (0-based) is axis n − k of the arm
        return n - k
    try:
        _wrist_centre(chain)
        return None  # a spherical wrist at the base
    except IKError as no_wrist:
        revolute = all(e.is_rotation for e in chain.joints[3:6])
        wrist = (wrist_failure(chain, number) + ": no spherical wrist at the base" if revolute
                 else "joints 1–3 are not all revolute: no spherical wrist at the base"
                 if "revolute" in no_wrist.message else no_wrist.message)
    why = parallel_failure(inv.structure, chain, number)
    if why is None:
        return None  # three parallel axes
    mid = mid_failure(inv.structure, chain, number)
    if mid is None:
        return None  # axes 2–4 meet
    return f"{wrist}; {why}; {mid}"


def derive_inverted(robot: Robot, derive_forward: Callable[[Robot], Solution]) -> Solution:
    """The closed-form IK of `robot` by inversion (`derive_forward`: the forward classes);
    raises IKError saying why the inverted chain is in no class either."""
    n = robot.n
    try:
        sol = derive_forward(invert(robot))
    except IKError as e:
        why = failure(robot)
        if why is None:  # the geometry fits but the derivation failed: say so as it did
            why = f"chain inverted (joint k there is joint {n + 1} − k): {e.message}"
        raise IKError(why) from None
    if sol.cls not in CLASSES:
        raise IKError(f"chain inverted: unexpected class {sol.cls}")
    return map_back(robot, sol)


def map_back(robot: Robot, sol: Solution) -> Solution:
    """The solution of the inverted arm as one of `robot`: target entries of T⁻¹ from T,
    joints renamed k → n − 1 − k, branches and class named for the arm."""
    n = robot.n
    tsyms, _ = _target(robot, "T16")  # the same symbols as the inverted solution's
    at = {(r, c): tsyms[4 * r + c] for r in range(3) for c in range(4)}
    subs: dict[sp.Symbol, sp.Expr] = {at[r, c]: at[c, r] for r in range(3) for c in range(3)}
    steps: list[Step] = []
    for r in range(3):
        # (−Rᵀ p)_r: the position of T⁻¹
        sym = sp.Symbol(f"pinv_{'xyz'[r]}", real=True)
        steps.append(Step(sym, -sum(at[k, r] * at[k, 3] for k in range(3)), None, None,
                          "position of the inverse target, −Rᵀ p"))
        subs[at[r, 3]] = sym
    subs |= {joint_symbol(k): joint_symbol(n - 1 - k) for k in range(n)}
    for st in sol.steps:  # intermediates named after a joint (q5_n) follow its number
        name = st.symbol.name
        if st.joint is None and re.match(r"q\d+_", name):
            subs[st.symbol] = sp.Symbol(_renumber(name, n), real=True)
    for st in sol.steps:
        joint = None if st.joint is None else n - 1 - st.joint
        form = f"inverted chain: {_renumber(st.form, n)}" if st.form else ""
        split = (tuple(e.xreplace(subs) for e in st.split[:4]) + st.split[4:]
                 if st.split is not None else None)
        steps.append(Step(subs.get(st.symbol, st.symbol), st.expr.xreplace(subs), joint,
                          st.branch, form, st.angle, split=split))
    branches = [BRANCHES.get(b, re.sub(r"joint (\d+)", lambda m: f"joint {n + 1 - int(m[1])}", b))
                for b in sol.branches]
    return Solution(robot, CLASSES[sol.cls], sol.target, tsyms, steps, branches, sol.sigmas,
                    independent=sol.independent)
