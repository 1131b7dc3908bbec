"""Closed-form Jacobians, symbolically (`kingen.codegen.lower.jacobian` emits them).

Built from the joint axes and origins, in forms that share their subexpressions with
the forward kinematics (`kingen.kinematics.fkine.chain_product` multiplies the same blocks from
the tool end). For the joint at ETS position i (axis e_k, sign σ = -1 if flipped):

- ``S = E_{i+1} ⋯ E_last`` is everything after the joint, tool included (the FK builds
  these suffix products on its way from the tool to the base), with rotation R_S and
  translation s; R_i is the world rotation of the frame just after the joint (prefix
  rotations, multiplied from the base, base included);
- world frame (`jacob0`), "suffix" form: revolute ``v = σ R_i (e_k × s)``,
  ``ω = σ R_i e_k``; prismatic ``v = σ R_i e_k``, ``ω = 0``;
- world frame, "world" form: ``v = σ z_i × (p − p_i)`` with ``p − p_i`` summed from the
  tool end over the world-frame displacements of the translations after the joint
  (cheapest for long chains: the planar 10-link arm's jacob0 costs 122 instead of 526
  operations);
- end-effector frame (`jacobe`, Paul's method): revolute ``v = σ R_Sᵀ (e_k × s)``,
  ``ω = σ R_Sᵀ e_k``; prismatic ``v = σ R_Sᵀ e_k``, ``ω = 0`` (planar chains may use
  ``diag(Rᵀ, 1)·J0`` instead).

``e_k × s`` has two non-zero entries, and ``s = 0`` (wrist
joints whose axes meet at the tool point) gives structural zeros, not ``a*b - b*a`` left
for the compiler. Rows are ``vx vy vz ωx ωy ωz`` (spatial) or ``vx vy ωz`` (planar).
"""

from __future__ import annotations

import functools

import sympy as sp
from sympy.core.parameters import distribute

from ..model.values import ET, ETS, Robot
from .fkine import _mul, _rotation, numeric_constants, segments

# ----------------------------------------------------------------------------- symbolic


def _groups(ets: ETS, numeric) -> list[list[ET]]:
    """The chain's elementary transforms grouped exactly as `segments` merges them."""
    groups: list[list[ET]] = []
    cur: list[ET] = []
    axis: str | None = None
    for e in ets:
        v = e.argument()
        if numeric:
            v = v.xreplace(numeric)
        if v.is_zero:
            continue
        if e.is_rotation:
            if axis is not None and e.axis != axis:
                groups.append(cur)
                cur = []
            axis = e.axis
        cur.append(e)
    if cur:
        groups.append(cur)
    return [g for g in groups if segments(ETS(tuple(g), ets.planar), numeric)]


def _cross_axis(k: int, s: list[sp.Expr], planar: bool) -> list[sp.Expr]:
    """``e_k × s`` (planar: k is z, s 2-D, the result is the 2-D in-plane part)."""
    if planar:
        return [-s[1], s[0]]
    i, j = (k + 1) % 3, (k + 2) % 3
    out = [sp.S.Zero] * 3
    out[i] = -s[j]
    out[j] = s[i]
    return out


def _matvec(m: sp.Matrix, v: list[sp.Expr]) -> list[sp.Expr]:
    out = []
    for r in range(m.shape[0]):
        acc = sp.S.Zero
        for c, x in enumerate(v):
            y = m[r, c]
            if x == 0 or y == 0:
                continue
            acc = acc + (x if y == 1 else y if x == 1 else y * x)
        out.append(acc)
    return out


class Kinematics:
    """Pose and both Jacobians of a robot as sympy expressions sharing their parts.

    `pose` is T(q) exactly as `kingen.symbolic.fkine_sym` builds it. The world-frame
    Jacobian comes in two equal forms (lists of 6 or 3 rows of N entries):
    `jacob0_suffix` (``σ R_i (e_k × s)``, sharing the FK's suffix products) and
    `jacob0_world` (``σ z_i × (p - p_i)`` with ``p - p_i`` summed from the tool end over
    world-frame displacements, cheapest for long chains); the code generator emits
    whichever costs fewer operations after CSE. `jacobe` is in the tool frame.
    """

    def __init__(self, robot: Robot, symbolic: bool = False):
        self.robot = robot
        planar = robot.planar
        numeric = None if symbolic else numeric_constants(robot)
        full = robot.full_chain()
        size = 3 if planar else 4
        dim = size - 1
        groups = _groups(full, numeric)
        with distribute(False):
            blocks = [segments(ETS(tuple(g), planar), numeric)[0] for g in groups]
            if blocks != segments(full, numeric):
                raise AssertionError("Jacobian blocks differ from the FK segments")
            suffix = [sp.eye(size)] * (len(blocks) + 1)
            for b in reversed(range(len(blocks))):
                suffix[b] = _mul(blocks[b], suffix[b + 1])
            self.pose = suffix[0]
            prefix = [sp.eye(dim)]
            for m in blocks:
                prefix.append(_mul(prefix[-1], m[:dim, :dim]))
            rows = 3 if planar else 6
            rotations: dict[tuple[int, str, sp.Expr], sp.Matrix] = {}

            def world_rotation(b: int, axis: str | None, angle: sp.Expr) -> sp.Matrix:
                """prefix[b]·R_axis(angle), the world rotation inside block b; the
                columns and the world form ask for the same ones."""
                if axis is None:
                    return prefix[b]
                key = (b, axis, angle)
                if key not in rotations:
                    rotations[key] = _mul(prefix[b], _rotation(axis, angle, planar))
                return rotations[key]

            self._world_rotation = world_rotation
            j0: list[list[sp.Expr]] = [[sp.S.Zero] * robot.n for _ in range(rows)]
            je: list[list[sp.Expr]] = [[sp.S.Zero] * robot.n for _ in range(rows)]
            for b, g in enumerate(groups):
                angle = sp.S.Zero  # rotation about the block's axis so far
                axis = next((e.axis for e in g if e.is_rotation), None)
                for r, e in enumerate(g):
                    v = e.argument()
                    if numeric:
                        v = v.xreplace(numeric)
                    if e.is_rotation:
                        angle = angle + v
                    if not e.is_joint:
                        continue
                    rest = segments(ETS(tuple(g[r + 1:]), planar), numeric)
                    after = _mul(rest[0], suffix[b + 1]) if rest else suffix[b + 1]
                    s = [after[i, dim] for i in range(dim)]
                    rs_t = after[:dim, :dim].T
                    rot = world_rotation(b, axis, angle)
                    sign = -1 if e.flip else 1
                    k = "xyz".index(e.axis)
                    col0: list[sp.Expr]
                    cole: list[sp.Expr]
                    if e.is_rotation:
                        cross = _cross_axis(k, s, planar)
                        if planar:
                            col0 = _matvec(rot, cross) + [sp.S.One]
                            cole = _matvec(rs_t, cross) + [sp.S.One]
                        else:
                            col0 = _matvec(rot, cross) + [rot[i, k] for i in range(3)]
                            cole = _matvec(rs_t, cross) + [rs_t[i, k] for i in range(3)]
                    else:
                        col0 = [rot[i, k] for i in range(dim)] + [sp.S.Zero] * (rows - dim)
                        cole = [rs_t[i, k] for i in range(dim)] + [sp.S.Zero] * (rows - dim)
                    for i in range(rows):
                        j0[i][e.joint] = -col0[i] if sign < 0 else col0[i]
                        je[i][e.joint] = -cole[i] if sign < 0 else cole[i]
        self.jacob0_suffix = j0
        self.jacobe = je
        self.jacob0_world = self._jacob0_world(groups, prefix, numeric, rows, dim)

    @functools.cached_property
    def jacobe_rotated(self) -> list[list[sp.Expr]]:
        """``diag(Rᵀ, Rᵀ)·J0`` of the world form: built on first use (only planar
        chains offer it to the code generator, where 2x2 rotations make it cheap)."""
        return self._rotate_to_tool(self.jacob0_world, 2 if self.robot.planar else 3)

    def _rotate_to_tool(self, j0: list[list[sp.Expr]], dim: int) -> list[list[sp.Expr]]:
        """``diag(Rᵀ, Rᵀ) J0``: the tool-frame Jacobian from a world-frame one."""
        rt = self.pose[:dim, :dim].T
        n = self.robot.n
        out = [[sp.S.Zero] * n for _ in j0]
        with distribute(False):
            for j in range(n):
                v = _matvec(rt, [j0[i][j] for i in range(dim)])
                w = [j0[dim][j]] if dim == 2 else _matvec(rt, [j0[i][j] for i in (3, 4, 5)])
                for i, x in enumerate(v + w):
                    out[i][j] = x
        return out

    def _jacob0_world(self, groups, prefix, numeric, rows, dim) -> list[list[sp.Expr]]:
        """World-frame Jacobian from tail sums of world-frame displacements: for the
        joint at ETS position i, ``p - p_i = Σ R(j) t_j`` over the translations j after
        it, ``R(j)`` the world rotation where translation j acts."""
        robot = self.robot
        planar = robot.planar
        items = []  # (kind, data) in chain order: ("t", world vector) or ("j", joint info)
        with distribute(False):
            for b, g in enumerate(groups):
                angle = sp.S.Zero
                axis = next((e.axis for e in g if e.is_rotation), None)
                for e in g:
                    v = e.argument()
                    if numeric:
                        v = v.xreplace(numeric)
                    rot = self._world_rotation(b, axis, angle + v if e.is_rotation
                                               else angle)
                    k = "xyz".index(e.axis)
                    if e.is_rotation:
                        angle = angle + v
                    if e.is_joint:
                        z = [] if planar and e.is_rotation else [rot[i, k] for i in range(dim)]
                        items.append(("j", (e, z)))
                    if not e.is_rotation:
                        items.append(("t", [rot[i, k] * v for i in range(dim)]))
            j0: list[list[sp.Expr]] = [[sp.S.Zero] * robot.n for _ in range(rows)]
            tail = [sp.S.Zero] * dim
            for kind, data in reversed(items):
                if kind == "t":
                    tail = [a + b for a, b in zip(tail, data, strict=True)]
                    continue
                e, z = data
                sign = -1 if e.flip else 1
                if e.is_rotation:
                    if planar:
                        col = [-tail[1], tail[0], sp.S.One]
                    else:
                        col = [z[1] * tail[2] - z[2] * tail[1], z[2] * tail[0] - z[0] * tail[2],
                               z[0] * tail[1] - z[1] * tail[0]] + z
                else:
                    col = z + [sp.S.Zero] * (rows - dim)
                for i in range(rows):
                    j0[i][e.joint] = -col[i] if sign < 0 else col[i]
        return j0


_cache: dict[str, Kinematics] = {}


def kinematics(robot: Robot) -> Kinematics:
    """`Kinematics(robot)` (constants substituted), cached per model content, so the
    numerical IK can read the Jacobian's structure without deriving it again."""
    key = robot.fingerprint()
    if key not in _cache:
        if len(_cache) > 32:
            _cache.clear()
        _cache[key] = Kinematics(robot)
    return _cache[key]


def structural_zeros(robot: Robot) -> list[int]:
    """Flat indices (row-major) of the world-frame Jacobian that are zero in every form
    the generator may emit (so zero in the generated jacob0 and fkine_jacob0)."""
    kin = kinematics(robot)
    a, b = flat(kin.jacob0_suffix), flat(kin.jacob0_world)
    return [i for i, (x, y) in enumerate(zip(a, b, strict=True)) if x == 0 and y == 0]


def jacob0_sym(robot: Robot, symbolic: bool = False) -> sp.Matrix:
    """The world-frame Jacobian J(q) (6xN, rows vx vy vz wx wy wz; planar 3xN: vx vy wz)
    as a sympy Matrix, base and tool included; `symbolic=True` keeps named constants.
    The notebook entry point (`Robot.jacob0_sym()` delegates here)."""
    return sp.Matrix(Kinematics(robot, symbolic).jacob0_world)


def jacobe_sym(robot: Robot, symbolic: bool = False) -> sp.Matrix:
    """The end-effector-frame Jacobian (same rows as `jacob0_sym`) as a sympy Matrix."""
    return sp.Matrix(Kinematics(robot, symbolic).jacobe)


def flat(rows: list[list[sp.Expr]]) -> list[sp.Expr]:
    return [e for row in rows for e in row]


def task_rows(robot: Robot) -> int:
    """Rows of the Jacobian: 6 (vx vy vz wx wy wz), planar 3 (vx vy wz)."""
    return 3 if robot.planar else 6


def row_names(robot: Robot) -> str:
    return "vx vy wz" if robot.planar else "vx vy vz wx wy wz"
