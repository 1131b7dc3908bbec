"""Closed-form Jacobians and manipulability (issue 5).

Built from the joint axes and origins, in forms that share their subexpressions with
the forward kinematics (`kingen.symbolic.chain_product` multiplies the same blocks from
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

Each generated function is built from every applicable form and the one with fewer
operations after CSE is kept. ``e_k × s`` has two non-zero entries, and ``s = 0`` (wrist
joints whose axes meet at the tool point) gives structural zeros, not ``a*b - b*a`` left
for the compiler. Rows are ``vx vy vz ωx ωy ωz`` (spatial) or ``vx vy ωz`` (planar).

Manipulability (Yoshikawa) ``w = sqrt(det(J Jᵀ))`` needs a determinant at run time: the
generated code runs modified Gram-Schmidt on the columns of Jᵀ (or of J when the arm has
fewer joints than task rows), w = the product of the norms left = |det R| = the product
of the singular values (no heap; 0 at a singularity). `manipulability_trans` uses the
translational rows only (spatial vx vy vz, planar vx vy).
"""

from __future__ import annotations

import numpy as np
import sympy as sp
from sympy.core.parameters import distribute

from . import ir, reference
from .codegen import angle_sums, fold_constants, joint_input
from .model import ET, ETS, Robot
from .symbolic import _mul, _rotation, numeric_constants, segments

TOLERANCE = 1e-7  # against central finite differences of the numpy reference
FD_STEP = 1e-5
FK_TOLERANCE = 1e-12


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
                    rot = (_mul(prefix[b], _rotation(axis, angle, planar)) if axis
                           else prefix[b])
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
        self.jacobe_rotated = self._rotate_to_tool(self.jacob0_world, dim)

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
                    rot = (_mul(prefix[b], _rotation(axis, angle + v if e.is_rotation
                                                     else angle, planar))
                           if axis else prefix[b])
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


_cache: dict[tuple, Kinematics] = {}


def kinematics(robot: Robot) -> Kinematics:
    """`Kinematics(robot)` (constants substituted), cached per model content, so the
    numerical IK can read the Jacobian's structure without deriving it again."""
    key = (robot.name, robot.sha256, str(robot.full_chain()), robot.planar,
           tuple(sorted((str(k), str(v)) for k, v in robot.parameters.items())))
    if key not in _cache:
        if len(_cache) > 32:
            _cache.clear()
        _cache[key] = Kinematics(robot)
    return _cache[key]


def structural_zeros(robot: Robot) -> list[int]:
    """Flat indices (row-major) of the world-frame Jacobian that are zero in every form
    the generator may emit (so zero in the generated jacob0 and fkine_jacob0)."""
    kin = kinematics(robot)
    a, b = _flat(kin.jacob0_suffix), _flat(kin.jacob0_world)
    return [i for i, (x, y) in enumerate(zip(a, b, strict=True)) if x == 0 and y == 0]


def jacob0_sym(robot: Robot, symbolic: bool = False) -> sp.Matrix:
    """The world-frame Jacobian J(q) (6xN, rows vx vy vz wx wy wz; planar 3xN: vx vy wz)
    as a sympy Matrix, base and tool included; `symbolic=True` keeps named constants.
    The notebook entry point (`Robot.jacob0_sym()` delegates here)."""
    return sp.Matrix(Kinematics(robot, symbolic).jacob0_world)


def jacobe_sym(robot: Robot, symbolic: bool = False) -> sp.Matrix:
    """The end-effector-frame Jacobian (same rows as `jacob0_sym`) as a sympy Matrix."""
    return sp.Matrix(Kinematics(robot, symbolic).jacobe)


# ----------------------------------------------------------------------------- ir


def _flat(rows: list[list[sp.Expr]]) -> list[sp.Expr]:
    return [e for row in rows for e in row]


def _build(robot: Robot, name: str, doc: str, outputs: list[tuple[ir.Array, list[sp.Expr]]],
           kind: str = "jacobian", extra: dict | None = None) -> ir.Function:
    """Fold constants, angle sums over all outputs, one CSE: as `fkine_function` does."""
    sizes = [len(exprs) for _, exprs in outputs]
    flat = [fold_constants(e) for _, exprs in outputs for e in exprs]
    flat, sums = angle_sums(flat)
    outs, k = [], 0
    for (arr, _), n in zip(outputs, sizes, strict=True):
        outs.append((arr, flat[k:k + n]))
        k += n
    fn = ir.build(name, doc, [joint_input(robot)], outs,
                  definitions=[(sym, fold_constants(e)) for sym, e in sums])
    fn.kind = kind
    used = set().union(*(a.expr.free_symbols for a in fn.body if isinstance(a, ir.Assign)),
                       *(e.free_symbols for _, _, e in fn.writes))
    fn.extra = dict(extra or {}) | {"uses_q": bool(used & set(fn.symbols))}
    return fn


def _cheapest(robot: Robot, forms: list, name: str, doc: str, outputs, rows: int,
              kind: str = "jacobian", extra: dict | None = None) -> tuple[ir.Function, list]:
    """Build with each of the equal `forms` (first `rows` rows); keep the one with fewer
    operations (ties: the first). `outputs(J)` gives the output list."""
    best = None
    for form in forms:
        fn = _build(robot, name, doc, outputs(form[:rows]), kind, extra)
        if best is None or fn.operation_count() < best[0].operation_count():
            best = (fn, form)
    assert best is not None
    return best


def task_rows(robot: Robot) -> int:
    """Rows of the Jacobian: 6 (vx vy vz wx wy wz), planar 3 (vx vy wz)."""
    return 3 if robot.planar else 6


def row_names(robot: Robot) -> str:
    return "vx vy wz" if robot.planar else "vx vy vz wx wy wz"


def functions(robot: Robot) -> list[ir.Function]:
    """jacob0, jacobe, fkine_jacob0, manipulability, manipulability_trans.

    Each is built from the equal forms of its Jacobian that `Kinematics` offers and the
    one with fewer operations after CSE is kept (deterministic: ties keep the first).
    """
    kin = kinematics(robot)
    n, rows = robot.n, task_rows(robot)
    shape = robot.pose_shape
    names = row_names(robot)
    jarr = ir.Array("J", (rows, n), f"Jacobian, row-major {rows}x{n}, rows {names}")
    tarr = ir.Array("T", shape, "pose, row-major")
    world = [kin.jacob0_suffix, kin.jacob0_world]
    # diag(Rᵀ, Rᵀ)·J0 pays off only for planar chains (2x2 rotations, long tail sums).
    tool = [kin.jacobe] + ([kin.jacobe_rotated] if robot.planar else [])
    j0, j0_form = _cheapest(
        robot, world, "jacob0",
        f"World-frame Jacobian, base and tool included: {rows}x{n} row-major, rows "
        f"{names}; J[{n}*row + joint].", lambda J: [(jarr, _flat(J))], rows)
    je, je_form = _cheapest(
        robot, tool, "jacobe",
        f"End-effector-frame Jacobian (velocities in the tool frame): {rows}x{n} "
        f"row-major, rows {names}.", lambda J: [(jarr, _flat(J))], rows)
    fkj, _ = _cheapest(
        robot, world, "fkine_jacob0",
        f"Pose T ({shape[0]}x{shape[1]}, as fkine) and world-frame Jacobian J ({rows}x{n}, "
        "as jacob0) in one pass.", lambda J: [(tarr, list(kin.pose)), (jarr, _flat(J))],
        rows, kind="multi")
    fns = [j0, je, fkj]
    ntrans = 2 if robot.planar else 3
    for fname, nrows, what in (("manipulability", rows, "all rows"),
                               ("manipulability_trans", ntrans, "translational rows")):
        arr = ir.Array("J", (nrows, n), "Jacobian rows")
        gram = "J^T J" if n < nrows else "J J^T"
        # sqrt(det(J Jᵀ)) is the same in the world and the tool frame (an orthogonal
        # change of frame of the rows): the cheaper of the two Jacobians chosen above.
        fn, _ = _cheapest(
            robot, [j0_form, je_form], fname,
            f"Yoshikawa manipulability sqrt(det({gram})) of the Jacobian, {what} "
            f"({nrows}x{n}): the product of its singular values, 0 at a singularity.",
            lambda J, arr=arr: [(arr, _flat(J))], nrows, kind="manipulability",
            extra={"rows": nrows, "cols": n, "gram": min(nrows, n), "transpose": n < nrows})
        fns.append(fn)
    return fns


# ----------------------------------------------------------------------------- checks


def fd_jacobians(robot: Robot, Q, h: float = FD_STEP) -> tuple[np.ndarray, np.ndarray]:
    """World- and tool-frame Jacobians by central differences of `kingen.reference.fkine`
    (independent of the symbolic path): shape (M, rows, N) each.

    Column j: ``v = dt/dq_j`` (tool frame: ``Rᵀ dt``), ``ω = vee(dR Rᵀ)`` (tool frame:
    ``vee(Rᵀ dR)``), the skew part taken symmetrically. Truncation error ~h²/6 per unit
    length, rounding ~1e-16/h: about 1e-10 for h = 1e-5 and arms of metres.
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    m, n = Q.shape
    d = 2 if robot.planar else 3
    rows = task_rows(robot)
    T = reference.fkine(robot, Q)
    R = T[:, :d, :d]
    Rt = np.swapaxes(R, 1, 2)
    j0 = np.zeros((m, rows, n))
    je = np.zeros((m, rows, n))
    for j in range(n):
        qp, qm = Q.copy(), Q.copy()
        qp[:, j] += h
        qm[:, j] -= h
        dT = (reference.fkine(robot, qp) - reference.fkine(robot, qm)) / (2 * h)
        dR, dt = dT[:, :d, :d], dT[:, :d, d]
        j0[:, :d, j] = dt
        je[:, :d, j] = np.einsum("mij,mj->mi", Rt, dt)
        for W, J in ((dR @ Rt, j0), (Rt @ dR, je)):
            if robot.planar:
                J[:, 2, j] = (W[:, 1, 0] - W[:, 0, 1]) / 2
            else:
                J[:, 3, j] = (W[:, 2, 1] - W[:, 1, 2]) / 2
                J[:, 4, j] = (W[:, 0, 2] - W[:, 2, 0]) / 2
                J[:, 5, j] = (W[:, 1, 0] - W[:, 0, 1]) / 2
    return j0, je


def yoshikawa(J: np.ndarray) -> np.ndarray:
    """Product of the singular values of each (rows, N) matrix: sqrt(det(J Jᵀ)) for
    rows ≤ N, sqrt(det(Jᵀ J)) otherwise."""
    return np.prod(np.linalg.svd(J, compute_uv=False), axis=-1)


def c_call(built, fname: str, Q: np.ndarray, shapes: list[tuple[int, ...]]):
    """Evaluate the compiled `<name>_<fname>(q, out...)` at every row of Q."""
    ffi, lib = built.ffi, built.lib
    fn = getattr(lib, f"{built.robot.name}_{fname}")
    sizes = [int(np.prod(s)) for s in shapes]
    outs = [np.empty((len(Q), k)) for k in sizes]
    qbuf = ffi.new("double[]", built.robot.n)
    bufs = [ffi.new("double[]", k) for k in sizes]
    for i, q in enumerate(Q):
        qbuf[0:built.robot.n] = q.tolist()
        fn(qbuf, *bufs)
        for o, b, k in zip(outs, bufs, sizes, strict=True):
            o[i] = ffi.unpack(b, k)
    return [o.reshape((len(Q), *s)) for o, s in zip(outs, shapes, strict=True)]


def c_scalar(built, fname: str, Q: np.ndarray) -> np.ndarray:
    """Evaluate the compiled `double <name>_<fname>(q)` at every row of Q."""
    ffi, lib = built.ffi, built.lib
    fn = getattr(lib, f"{built.robot.name}_{fname}")
    qbuf = ffi.new("double[]", built.robot.n)
    out = np.empty(len(Q))
    for i, q in enumerate(Q):
        qbuf[0:built.robot.n] = q.tolist()
        out[i] = fn(qbuf)
    return out


def check_rows(built, Q) -> list:
    """jacob0, jacobe and fkine_jacob0 against central differences of the numpy reference
    (≤ 1e-7; the pose of fkine_jacob0 against the reference itself, ≤ 1e-12), and both
    manipulabilities against the singular values of the finite-difference Jacobian."""
    from .check import CheckRow, _err

    robot = built.robot
    Q = np.asarray(Q, dtype=float)
    rows, n = task_rows(robot), robot.n
    j0, je = fd_jacobians(robot, Q)
    T = reference.fkine(robot, Q)
    ntrans = 2 if robot.planar else 3
    w_all, w_trans = yoshikawa(j0), yoshikawa(j0[:, :ntrans])
    expected = {"jacob0": j0, "jacobe": je}
    out: list = []

    def row(fname, lang, got, exp, tol=TOLERANCE):
        note = "vs finite differences" if tol == TOLERANCE else "vs the reference FK"
        out.append(CheckRow(fname, lang, len(Q), _err(np.asarray(got, dtype=float), exp), tol,
                            note))

    jshape = (rows, n)
    if built.lib is not None:
        for f in ("jacob0", "jacobe"):
            row(f, "C", c_call(built, f, Q, [jshape])[0], expected[f])
        t, j = c_call(built, "fkine_jacob0", Q, [robot.pose_shape, jshape])
        row("T, fkine_jacob0", "C", t, T, FK_TOLERANCE)
        row("J, fkine_jacob0", "C", j, j0)
        row("manipulability", "C", c_scalar(built, "manipulability", Q), w_all)
        row("manipulability_trans", "C", c_scalar(built, "manipulability_trans", Q), w_trans)
    if built.py is not None:
        py = built.py
        qs = Q.tolist()
        for f in ("jacob0", "jacobe"):
            row(f, "Python", [getattr(py, f)(q) for q in qs], expected[f])
            row(f"{f}_batch", "Python/numpy", getattr(py, f"{f}_batch")(Q), expected[f])
        pairs = [py.fkine_jacob0(q) for q in qs]
        row("T, fkine_jacob0", "Python", [p[0] for p in pairs], T, FK_TOLERANCE)
        row("J, fkine_jacob0", "Python", [p[1] for p in pairs], j0)
        tb, jb = py.fkine_jacob0_batch(Q)
        row("T, fkine_jacob0_batch", "Python/numpy", tb, T, FK_TOLERANCE)
        row("J, fkine_jacob0_batch", "Python/numpy", jb, j0)
        for f, w in (("manipulability", w_all), ("manipulability_trans", w_trans)):
            row(f, "Python", [getattr(py, f)(q) for q in qs], w)
            row(f"{f}_batch", "Python/numpy", getattr(py, f"{f}_batch")(Q), w)
    return out
