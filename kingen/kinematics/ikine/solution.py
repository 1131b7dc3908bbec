"""The derived closed-form IK: solution steps, branch signs and configuration names."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ...model import sampling
from ...model.errors import KingenError
from ...model.values import Robot, joint_symbol
from .. import display
from ..guards import wrap_angle
from ..numeric import compile_lines, pose_function, printer

QFREE = sp.Symbol("qfree", real=True)  # the free joint's value, an input of _ikine_free
# two free joints (8-joint arms): their values, qfree[0] and qfree[1] of _ikine_free
QFREE_PAIR = (sp.Symbol("qfree_1", real=True), sp.Symbol("qfree_2", real=True))
FREE_SYMBOLS = (QFREE, *QFREE_PAIR)  # every symbol a locked chain's constants may hold


def free_symbols(count: int) -> tuple[sp.Symbol, ...]:
    """The input symbols of `count` free joints: (QFREE,) for one, QFREE_PAIR for two."""
    return (QFREE,) if count == 1 else QFREE_PAIR[:count]


class IKError(KingenError):
    """The model is outside every closed-form class (the message says why)."""


@dataclass
class Step:
    """``symbol = expr``: a joint (joint index set) or a named intermediate."""

    symbol: sp.Symbol
    expr: sp.Expr
    joint: int | None = None
    branch: int | None = None  # index of the σ this step introduces
    form: str = ""
    angle: bool = False  # a non-joint angle whose sine and cosine later steps use
    # the value for one configuration (`ikine_config`) where it costs fewer library calls
    # than `expr` (`algebraic_trig`: atan2(sin θ, cos θ) for atan2(B, A) ± acos(u)); None:
    # `expr`
    single: sp.Expr | None = None
    # θ = atan2(s, c) of a rotation pair as atan2(B1, A1) + k atan2(−C2, −C1):
    # (A1, B1, C1, C2, k) (`forms._rotation_pair`); the lowering uses it where the two
    # angles cost fewer atan2 calls over the configurations than θ (`split_angles`)
    split: tuple | None = None


@dataclass
class Solution:
    """A derived closed-form solver for one robot."""

    robot: Robot
    cls: str  # "spherical wrist", "three parallel axes", "position", "SCARA", "planar 3R"
    target: str  # "T16", "T9", "p3", "p2"
    target_symbols: list[sp.Symbol]
    steps: list[Step]
    branches: list[str]  # a name per σ: "shoulder", "elbow", "wrist"
    sigmas: list[sp.Symbol] = field(default_factory=list)
    # free-joint class: the 0-based indices of the joints whose values are the inputs
    # (`free_symbols(len(free))`: one joint of a 7-joint arm, two of an 8-joint arm)
    free: tuple[int, ...] | None = None
    # yaw-pitch arms: axis 1 in the world (its direction in the tool frame, Rᵀ u, is the
    # orientation up to the yaw), and for 4 joints the tool-frame approach axis v (whose
    # elevation (R v)·u is the task's pitch); None for the other classes
    yaw_axis: tuple[float, float, float] | None = None
    approach: tuple[float, float, float] | None = None
    # branch signs whose − branch may have a solution where the + branch has none (axes
    # 3–5 meeting, axes 1 and 2 coplanar: q6's two branches): no step is shared across
    # them (`branch_invariant`), since the shared one is computed on the + branch
    independent: tuple[int, ...] = ()

    @property
    def nsol(self) -> int:
        return 2 ** len(self.branches)

    def joint_steps(self) -> dict[int, Step]:
        return {s.joint: s for s in self.steps if s.joint is not None}

    def describe(self) -> str:
        """The solution steps, readably (``kingen ik MODEL --show``)."""
        lines = [f"{self.robot.name}: {self.cls} ({self.robot.structure}), "
                 f"{self.nsol} solutions; target {TARGET_DOC[self.target]}"]
        if self.yaw_axis is not None:
            lines.append("  task: " + TASK_DOC[self.cls])
        for k, name in enumerate(self.branches):
            lines.append(f"  σ{k + 1} = ±1: {name} branch")
        lines.append("  configurations: " + ", ".join(
            f"{i} = {n}" for i, n in enumerate(config_letters(self))))
        for s in self.steps:
            lhs = f"q{s.joint + 1}" if s.joint is not None else s.symbol.name
            form = f"    [{s.form}]" if s.form else ""
            lines.append(f"  {lhs} = {sp.sstr(s.expr, full_prec=False)}{form}")
        return "\n".join(lines)

    def latex(self, readable: bool = False) -> list[str]:
        """Every step as ``lhs = rhs`` in LaTeX; `readable` drops guard terms and
        rounds decimals (`kingen.kinematics.display`), for reading only."""
        out = []
        for s in self.steps:
            lhs = sp.latex(joint_symbol(s.joint)) if s.joint is not None else sp.latex(s.symbol)
            rhs = display.latex(display.readable(s.expr)) if readable else sp.latex(s.expr)
            out.append(f"{lhs} = {rhs}")
        return out

    def __repr__(self) -> str:
        return (f"Solution({self.robot.name}: {self.cls}, {self.nsol} solutions, "
                f"{len(self.steps)} steps)")

    def _repr_latex_(self) -> str:
        """The steps, readable, as one LaTeX block (Jupyter shows it)."""
        return display.latex_block(self.latex(readable=True))

TASK_DOC = {  # what the yaw-pitch classes solve of T (`yaw_pitch`)
    "yaw + parallel pitch": "position and approach pitch (the approach's elevation to axis "
                            "1); the yaw follows from the position, T's roll and yaw are "
                            "ignored (ikine_residual: the angle to T's orientation)",
    "yaw + parallel pitch + roll": "position, approach pitch and wrist roll (T's orientation "
                                   "up to a turn about axis 1); the yaw follows from the "
                                   "position (ikine_residual: the angle to T's orientation)",
}
TARGET_DOC = {"T16": "pose T[16] (4x4 row-major)", "T9": "pose T[9] (3x3 row-major)",
              "p3": "point p[3] (x, y, z)", "p2": "point p[2] (x, y)"}


def output(sol: Solution, j: int, st: Step) -> sp.Expr:
    """A joint's output: revolute angles wrapped to (−π, π], except a bare atan2 (already
    in that range)."""
    v = joint_symbol(j)
    if sol.robot.structure[j] != "R" or isinstance(st.expr, sp.atan2) or st.expr in FREE_SYMBOLS:
        return v
    return wrap_angle(v)


def joint_values(sol: Solution, config: int) -> dict[int, sp.Expr]:
    """Final (wrapped) joint values of one configuration, in step symbols."""
    subs = {s: (-1 if config >> k & 1 else 1) for k, s in enumerate(sol.sigmas)}
    return {j: output(sol, j, st).xreplace(subs) for j, st in sol.joint_steps().items()}


def joint_values_sigma(sol: Solution) -> dict[int, sp.Expr]:
    return {j: output(sol, j, st) for j, st in sol.joint_steps().items()}


def numeric_solver(sol: Solution):
    """A pure-Python evaluator of all configurations (for verification), printed with
    the generated-code printer: target (flat) → (NSOL, N) in configuration order."""
    names = {s: f"t[{i}]" for i, s in enumerate(sol.target_symbols)}
    names |= {s: f"g[{k}]" for k, s in enumerate(sol.sigmas)}
    if sol.free is not None:  # the free joints' values follow the target: t[16], t[17]
        for i, s in enumerate(free_symbols(len(sol.free))):
            names[s] = f"t[{len(sol.target_symbols) + i}]"
    p = printer(names)
    lines = ["def solve(t, g):"]
    lines += [f"    {st.symbol.name} = {p.doprint(st.expr)}" for st in sol.steps]
    joints = sol.joint_steps()
    lines.append("    return [" + ", ".join(joints[j].symbol.name for j in range(sol.robot.n))
                 + "]")
    one = compile_lines(lines, names)["solve"]
    signs = [[-1.0 if sigma_bits(sol, c) >> k & 1 else 1.0 for k in range(len(sol.sigmas))]
             for c in range(sol.nsol)]

    def solve(target_flat: list[float]) -> np.ndarray:
        out = np.full((sol.nsol, sol.robot.n), np.nan)
        for cfg, g in enumerate(signs):
            try:
                out[cfg] = one(target_flat, g)
            except (ValueError, ZeroDivisionError, OverflowError):
                pass
        return out
    return solve


def target_of(sol: Solution, T: np.ndarray, q: np.ndarray | None = None) -> list[float]:
    """The target values (flat, in target_symbols order) for a pose T from fkine; for
    the free-joint class followed by the free joints' values, q[free] (q: T's joints)."""
    if sol.free is not None:
        if q is None:
            raise ValueError("a free-joint solver needs the free joint's value")
        return [float(x) for x in np.asarray(T).reshape(-1)] + [float(q[k]) for k in sol.free]
    if sol.target in ("T16", "T9"):
        return [float(x) for x in np.asarray(T).reshape(-1)]
    dim = 2 if sol.target == "p2" else 3
    return [float(x) for x in np.asarray(T)[:dim, -1]]


def task(sol: Solution, T: np.ndarray) -> np.ndarray:
    """The part of the pose the IK controls (all of it, position, x y z + yaw, or for
    yaw-pitch arms x y z and the
    orientation up to the yaw: the approach's elevation, or axis 1 seen from the tool)."""
    if sol.target in ("p2", "p3"):
        dim = 2 if sol.target == "p2" else 3
        return T[:, :dim, -1]
    if sol.cls == "SCARA":
        return np.concatenate([T[:, :3, 3], T[:, :2, 0]], axis=1)
    if sol.yaw_axis is not None:  # position, and the orientation up to the yaw
        u = np.array(sol.yaw_axis)
        R = T[:, :3, :3]
        if sol.approach is not None:  # pitch: the elevation of the approach to axis 1
            return np.concatenate([T[:, :3, 3], (R @ np.array(sol.approach)) @ u[:, None]],
                                  axis=1)
        return np.concatenate([T[:, :3, 3], np.swapaxes(R, 1, 2) @ u], axis=1)
    return T.reshape(len(T), -1)

LETTERS = {"shoulder": ("r", "l"), "elbow": ("u", "d"), "wrist": ("n", "f")}


def letters(sol: Solution) -> bool:
    """Configurations are named by letters (as in the reference and the oracle) for
    spherical-wrist arms; other classes name each branch by its sign (+ / −)."""
    return sol.cls == "spherical wrist"


def sign_rule(sol: Solution) -> list[tuple[int, int]]:
    """Per σ_k: (mask, invert) with σ_k = −1 ⇔ parity(config & mask) XOR invert.

    For spherical-wrist arms the configuration bits are letters: bit 0 shoulder (0 r,
    1 l), bit 1 elbow (0 u, 1 d), bit 2 wrist (0 n, 1 f). The signs that realise them
    were matched against the 54 × 8 oracle solutions of the Puma 560 (Paul & Zhang's
    definitions): right ⇔ σ_shoulder = −1; elbow up ⇔ σ_shoulder·σ_elbow = −1; no flip
    ⇔ σ_wrist = −1. Other classes: bit k set ⇔ σ_k = −1.
    """
    if not letters(sol):
        return [(1 << k, 0) for k in range(len(sol.branches))]
    bit = {b: k for k, b in enumerate(sol.branches)}
    rule = []
    for k, b in enumerate(sol.branches):
        if b == "elbow" and "shoulder" in bit:
            rule.append(((1 << k) | (1 << bit["shoulder"]), 0))
        else:
            rule.append((1 << k, 1))
    return rule


def sigma_bits(sol: Solution, config: int) -> int:
    """The σ assignment (bit k set ⇔ σ_k = −1) of a public configuration index."""
    out = 0
    for k, (mask, inv) in enumerate(sign_rule(sol)):
        if (bin(config & mask).count("1") & 1) ^ inv:
            out |= 1 << k
    return out


def config_letters(sol: Solution) -> list[str]:
    """Configuration k by name: letters (spherical wrist) or branch signs."""
    out = []
    for cfg in range(sol.nsol):
        out.append("".join((LETTERS.get(b, ("+", "-")) if letters(sol) else ("+", "-"))
                           [cfg >> k & 1] for k, b in enumerate(sol.branches)))
    return out


def _branch_values(sol: Solution, count: int, seed: int) -> dict[int, list[dict]]:
    """Every step's value at `count` reachable targets, per σ assignment (bit k set ⇔
    σ_k = −1): values[bits][target][step name]; NaN where a step is undefined."""
    robot = sol.robot
    names = {s: f"t[{i}]" for i, s in enumerate(sol.target_symbols)}
    names |= {s: f"g[{k}]" for k, s in enumerate(sol.sigmas)}
    p = printer(names)
    lines = ["def solve(t, g):", "    v = {}"]
    for st in sol.steps:
        lines.append("    try:")
        lines.append(f"        {st.symbol.name} = {p.doprint(st.expr)}")
        lines.append("    except (ValueError, ZeroDivisionError, OverflowError):")
        lines.append(f"        {st.symbol.name} = float('nan')")
        lines.append(f"    v[{st.symbol.name!r}] = {st.symbol.name}")
    lines.append("    return v")
    solve = compile_lines(lines, names)["solve"]
    targets = [target_of(sol, T) for T in
               pose_function(robot)(sampling.uniform(robot, count, seed))]
    nsig = len(sol.sigmas)
    values = {}
    for bits in range(2 ** nsig):
        g = [-1.0 if bits >> k & 1 else 1.0 for k in range(nsig)]
        values[bits] = [solve(t, g) for t in targets]
    return values


def branch_invariant(sol: Solution, count: int = 24, seed: int = 29,
                     rtol: float = 1e-9) -> dict[sp.Symbol, set[int]]:
    """Per step symbol, the branch signs σ_k it does not depend on although its inputs do
    (e.g. the elbow cosine of a Puma, a function of the squared reach the two shoulder
    branches share; or the norm of q2's atan2 arguments), checked numerically on reachable
    targets: flipping σ_k changes the value by at most `rtol` (relative) wherever both
    are finite, on at least half of the targets, and the NaN pattern not at all. The code
    then computes such a step once for both branches. `sol` is evaluated as given (the
    lowering passes its algebraic-trig form)."""
    if not sol.sigmas:
        return {}
    nsig = len(sol.sigmas)
    values = _branch_values(sol, count, seed)
    out: dict[sp.Symbol, set[int]] = {}
    for st in sol.steps:
        name = st.symbol.name
        free = set()
        for k in range(nsig):
            if k in sol.independent:
                continue
            ok, finite = True, 0
            for bits in range(2 ** nsig):
                if bits >> k & 1:
                    continue
                for a, b in zip(values[bits], values[bits | 1 << k], strict=True):
                    x, y = complex(a[name]), complex(b[name])
                    if (x != x) != (y != y):
                        ok = False
                    elif x == x:
                        finite += 1
                        ok &= abs(x - y) <= rtol * max(1.0, abs(x))
                if not ok:
                    break
            if ok and 2 * finite >= count * 2 ** (nsig - 1):
                free.add(k)
        # never a joint value itself: each branch rounds its own (a value exactly on a
        # joint limit must stay within it, kingen.verify.ikine.evaluate_nearest)
        if free and st.joint is None:
            out[st.symbol] = free
    return out


def _real(v) -> float:
    c = complex(v)
    return c.real if c.imag == 0 else float("nan")


# the angle of (x', y') from that of (x, y): the relations `branch_mirror` looks for
MIRRORS = {"neg": (1, -1), "pi_minus": (-1, 1), "plus_pi": (-1, -1)}


def branch_mirror(sol: Solution, pairs: dict[sp.Symbol, tuple[sp.Symbol, sp.Symbol]],
                  count: int = 24, seed: int = 31, rtol: float = 1e-9,
                  ) -> dict[sp.Symbol, dict[int, str]]:
    """Per angle step φ = atan2(y, x) of `pairs` (φ → (y, x), steps of `sol`), the branch
    signs σ_k whose flip mirrors (x, y): (x, −y) gives −φ (`neg`), (−x, y) π − φ
    (`pi_minus`), (−x, −y) φ + π (`plus_pi`), checked numerically on reachable targets
    as `branch_invariant` checks invariance, which it leaves to that (within `rtol`, the NaN
    pattern unchanged, finite on at least half). The code then computes φ for σ_k = +1
    only (the Puma's q2 = φ_a − φ_b: the arm plane's (±X, z) under the shoulder flip, the
    elbow's (a2 + K, ±W) under the elbow flip)."""
    if not sol.sigmas or not pairs:
        return {}
    nsig = len(sol.sigmas)
    values = _branch_values(sol, count, seed)
    out: dict[sp.Symbol, dict[int, str]] = {}
    for phi, (ys, xs) in pairs.items():
        found: dict[int, str] = {}
        for k in range(nsig):
            for kind, (mx, my) in MIRRORS.items():
                ok, finite = True, 0
                for bits in range(2 ** nsig):
                    if bits >> k & 1:
                        continue
                    for a, b in zip(values[bits], values[bits | 1 << k], strict=True):
                        xa, ya, xb, yb = (_real(v) for v in (a[xs.name], a[ys.name],
                                                            b[xs.name], b[ys.name]))
                        if any(v != v for v in (xa, ya)) != any(v != v for v in (xb, yb)):
                            ok = False
                        elif xa == xa and ya == ya:
                            finite += 1
                            scale = rtol * max(1.0, abs(xa), abs(ya))
                            ok &= abs(xb - mx * xa) <= scale and abs(yb - my * ya) <= scale
                    if not ok:
                        break
                if ok and 2 * finite >= count * 2 ** (nsig - 1):
                    found[k] = kind
                    break
        if found:
            out[phi] = found
    return out
