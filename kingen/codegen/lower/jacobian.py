"""Lowering of the Jacobians and manipulability to the IR (`kingen.kinematics.jacobian`
derives them).

Each generated function is built from every equal form of its Jacobian that
`Kinematics` offers and the one with fewer operations after CSE is kept
(deterministic: ties keep the first).

Manipulability (Yoshikawa) ``w = sqrt(det(J Jᵀ))`` needs a determinant at run time: the
generated code runs modified Gram-Schmidt on the columns of Jᵀ (or of J when the arm has
fewer joints than task rows), w = the product of the norms left = |det R| = the product
of the singular values (no heap; 0 at a singularity). `manipulability_trans` uses the
translational rows only (spatial vx vy vz, planar vx vy).
"""

from __future__ import annotations

import dataclasses

import sympy as sp

from ...kinematics.jacobian import flat, kinematics, row_names, task_rows
from ...model.values import Robot
from .. import ir
from .fkine import angle_sums, fold_all, joint_input


def _build(robot: Robot, name: str, doc: str, outputs: list[tuple[ir.Array, list[sp.Expr]]],
           kind: str = "jacobian", extra: dict | None = None,
           memo: dict | None = None) -> ir.Function:
    """Fold constants, angle sums over all outputs, one CSE: as `fkine_function` does.
    `memo`: the folded subexpressions, shared by every build of the model (the columns
    and the equal forms share the FK's suffix products: fold each part once)."""
    sizes = [len(exprs) for _, exprs in outputs]
    memo = {} if memo is None else memo
    flat = fold_all([e for _, exprs in outputs for e in exprs], memo)
    flat, sums = angle_sums(flat)
    outs, k = [], 0
    for (arr, _), n in zip(outputs, sizes, strict=True):
        outs.append((arr, flat[k:k + n]))
        k += n
    fn = ir.build(name, doc, [joint_input(robot)], outs,
                  definitions=list(zip([sym for sym, _ in sums],
                                       fold_all([e for _, e in sums], memo), strict=True)))
    fn.kind = kind
    # (a Jacobian constant for the model still reads q: the NaN guard every function has)
    fn.extra = dict(extra or {})
    return fn


def _cheapest(robot: Robot, forms: list, name: str, doc: str, outputs, rows: int,
              kind: str = "jacobian", extra: dict | None = None,
              memo: dict | None = None) -> tuple[ir.Function, list]:
    """Build with each of the equal `forms` (first `rows` rows); keep the one with fewer
    operations (ties: the first). `outputs(J)` gives the output list."""
    best = None
    for form in forms:
        fn = _build(robot, name, doc, outputs(form[:rows]), kind, extra, memo)
        if best is None or fn.operation_count() < best[0].operation_count():
            best = (fn, form)
    assert best is not None
    return best


def functions(robot: Robot) -> list[ir.Function]:
    """jacob0, jacobe, fkine_jacob0, manipulability, manipulability_trans.

    Each is built from the equal forms of its Jacobian that `Kinematics` offers and the
    one with fewer operations after CSE is kept (deterministic: ties keep the first).
    """
    kin = kinematics(robot)
    memo: dict = {}  # folded subexpressions, shared by all the builds below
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
        f"{names}; J[{n}*row + joint].", lambda J: [(jarr, flat(J))], rows, memo=memo)
    je, je_form = _cheapest(
        robot, tool, "jacobe",
        f"End-effector-frame Jacobian (velocities in the tool frame): {rows}x{n} "
        f"row-major, rows {names}.", lambda J: [(jarr, flat(J))], rows, memo=memo)
    fkj, _ = _cheapest(
        robot, world, "fkine_jacob0",
        f"Pose T ({shape[0]}x{shape[1]}, as fkine) and world-frame Jacobian J ({rows}x{n}, "
        "as jacob0) in one pass.", lambda J: [(tarr, list(kin.pose)), (jarr, flat(J))],
        rows, kind="multi", memo=memo)
    fns = [j0, je, fkj]
    ntrans = 2 if robot.planar else 3
    for fname, nrows, what in (("manipulability", rows, "all rows"),
                               ("manipulability_trans", ntrans, "translational rows")):
        arr = ir.Array("J", (nrows, n), "Jacobian rows")
        gram = "J^T J" if n < nrows else "J J^T"
        # sqrt(det(J Jᵀ)) is the same in the world and the tool frame (an orthogonal
        # change of frame of the rows): the cheaper of the two Jacobians chosen above.
        doc = (f"Yoshikawa manipulability sqrt(det({gram})) of the Jacobian, {what} "
               f"({nrows}x{n}): the product of its singular values, 0 at a singularity.")
        extra = {"rows": nrows, "cols": n, "gram": min(nrows, n), "transpose": n < nrows}
        if nrows == rows:
            # all rows: the same expressions as jacob0's and jacobe's builds; relabel the
            # cheaper one (ties: the world frame) instead of running CSE on it again
            src = je if je.operation_count() < j0.operation_count() else j0
            fns.append(dataclasses.replace(src, name=fname, doc=doc, outputs=(arr,),
                                           kind="manipulability", extra=extra))
            continue
        fn, _ = _cheapest(robot, [j0_form, je_form], fname, doc,
                          lambda J, arr=arr: [(arr, flat(J))], nrows, kind="manipulability",
                          extra=extra, memo=memo)
        fns.append(fn)
    return fns
