"""Symbolic forward kinematics with sympy.

T(q) is the product of the elementary transforms of ``base · links · tool``, built
from sparse blocks (runs of rotations about one axis merged into sums of angles), so
that zeros and ones vanish as the product is formed and no `simplify()` is needed.
`distribute(False)` keeps sympy from multiplying numeric constants into sums
(``0.4318*(a + b)`` stays one product), which keeps the expressions in the nested,
cheap-to-evaluate form of the chain product.
"""

from __future__ import annotations

import sympy as sp
from sympy.core.parameters import distribute

from ..model.values import ET, ETS, Robot


def elementary(e: ET, planar: bool, numeric: dict[sp.Symbol, sp.Expr] | None = None
               ) -> sp.Matrix:
    """The homogeneous matrix of one elementary transform (3x3 planar, 4x4 spatial)."""
    v = e.argument()
    if numeric:
        v = v.xreplace(numeric)
    if planar:
        if e.kind == "Rz":
            c, s = sp.cos(v), sp.sin(v)
            return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        m = sp.eye(3)
        m["xy".index(e.axis), 2] = v
        return m
    m = sp.eye(4)
    i = "xyz".index(e.axis)
    if e.is_rotation:
        c, s = sp.cos(v), sp.sin(v)
        j, k = (i + 1) % 3, (i + 2) % 3
        m[j, j], m[j, k], m[k, j], m[k, k] = c, -s, s, c
    else:
        m[i, 3] = v
    return m


def _mul(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    """Matrix product that skips structural zeros and ones (cheap on sparse factors)."""
    n = a.shape[0]
    out = sp.zeros(n, n)
    for r in range(n):
        for c in range(n):
            acc = sp.S.Zero
            for k in range(n):
                x, y = a[r, k], b[k, c]
                if x == 0 or y == 0:
                    continue
                acc = acc + (y if x == 1 else x if y == 1 else x * y)
            out[r, c] = acc
    return out


def _translation(axis: str, v: sp.Expr, size: int) -> sp.Matrix:
    t = sp.zeros(size - 1, 1)
    t["xyz".index(axis), 0] = v
    return t


def _rotation(axis: str, angle: sp.Expr, planar: bool) -> sp.Matrix:
    # sin(−q4 − q5) evaluates as −sin(q4 + q5): under distribute(False) the negated sum
    # stays −1·(−q4 − q5) and sympy extracts the sign again without end (RecursionError
    # for any run of flipped joints about one axis, e.g. an inverted chain)
    with distribute(True):
        return elementary(ET("R" + axis, angle), planar)[:-1, :-1]


def segments(ets: ETS, numeric: dict[sp.Symbol, sp.Expr] | None = None) -> list[sp.Matrix]:
    """The chain as a few homogeneous matrices: runs about one axis are merged.

    A run ``R_k(θ1) T(t) R_k(θ2) …`` (rotations about the same axis k, joint or
    constant, with any translations between them) is one block ``T(t') R_k(θ1+θ2+…)``
    using ``R(θ) T(w) = T(R(θ) w) R(θ)``. Parallel joints thus appear as sums of angles
    (``cos(q2 + q3)``), as in hand-derived kinematics, instead of products of products.
    """
    size = 3 if ets.planar else 4
    out: list[sp.Matrix] = []
    axis: str | None = None
    angle: sp.Expr = sp.S.Zero
    t = sp.zeros(size - 1, 1)

    def close():
        nonlocal axis, angle, t
        if axis is None and not any(t):
            return
        m = sp.eye(size)
        if axis is not None:
            m[:-1, :-1] = _rotation(axis, angle, ets.planar)
        m[:-1, -1] = t
        out.append(m)
        axis, angle, t = None, sp.S.Zero, sp.zeros(size - 1, 1)

    for e in ets:
        v = e.argument()
        if numeric:
            v = v.xreplace(numeric)
        if v.is_zero:  # Rx(0.0) is the identity; it must not break a run about z
            continue
        if e.is_rotation:
            if axis is not None and e.axis != axis:
                close()
            axis = e.axis
            angle = angle + v
        else:
            w = _translation(e.axis, v, size)
            t = t + (_rotation(axis, angle, ets.planar) * w if axis is not None else w)
    close()
    return out


def chain_product(ets: ETS, numeric: dict[sp.Symbol, sp.Expr] | None = None) -> sp.Matrix:
    """∏ of the chain's blocks (see `segments`), multiplied from the tool end.

    Right to left, the first joints' sines and cosines multiply the accumulated
    forearm terms last, so rows share them instead of each carrying c1·(…).
    """
    size = 3 if ets.planar else 4
    with distribute(False):
        t = sp.eye(size)
        for m in reversed(segments(ets, numeric)):
            t = _mul(m, t)
    return t


def numeric_constants(robot: Robot) -> dict[sp.Symbol, sp.Expr]:
    """Named constants → their values, as given in the model (exact where exact)."""
    return dict(robot.parameters)


def fkine_sym(robot: Robot, symbolic: bool = False) -> sp.Matrix:
    """Pose T(q) as a sympy Matrix; named constants substituted unless `symbolic`."""
    return chain_product(robot.full_chain(), None if symbolic else numeric_constants(robot))
