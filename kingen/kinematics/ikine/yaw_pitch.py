"""Yaw-pitch class: 4-joint arms whose axis 1 (yaw) is perpendicular to axes 2, 3, 4,
which are parallel (pitch), and 5-joint arms that add a wrist roll (axis 5 perpendicular
to the pitch axes), recognised from the chain's geometry (axis lines at q = 0).

Such an arm has fewer joints than a pose has freedoms, so it solves a *task*, not T:

- 4 joints: the tool position p (T[0..2][3]) and the approach pitch: the approach axis
  v (a tool-frame unit vector perpendicular to the pitch axes: the tool's z axis if it
  is, else x, else y, else z projected) keeps the elevation of T's approach R v to
  axis 1, (R v)·u, in the arm's vertical plane, on the side of T's approach;
- 5 joints: the same with v the roll axis (axis 5), then the roll: T's orientation up
  to a turn about axis 1, i.e. axis 1 as seen from the tool (Rᵀ u), is matched by q5.
  If the tool point is off axis 5, q1 depends on q5: q1_w is first solved for the foot
  of the tool point on axis 5 (T·c, c fixed in the tool frame), ψ and q5 from it (they
  depend on the yaw only through the side of the approach), then q1 for the tool point
  itself with q5 known (the root nearer q1_w), so the position stays exact.

The yaw is what the position leaves (roll and pitch that the arm cannot reach, and the
yaw of T, are ignored); `<name>_ikine_residual(T, q)` reports the angle between the
orientation reached and T's. Frames as `parallel`: F1 = C0 J1 C1 is the frame in which
joint 2 turns about its coordinate axis a; P = J2 C2 J3 C3 J4 = R_a(ψ) P0 in rotation,
ψ = s2 q2 + s3 q3 + s4 q4.

- q1: the a-component of the solved point in F1 is a constant (P keeps it):
  ``A cos q1 + B sin q1 + C = 0``, the shoulder branch (yaw and yaw ± π);
- ψ: in F1, the approach e u + ±√(1 − e²) h (e = T's elevation, h = a × u, the sign
  that of T's approach along h), by atan2, less the angle of the approach at ψ = 0;
- q2, q3: the origin of J4's frame, the point less R_a(ψ) P0 x, a planar 2R problem
  (position search: q3 by acos, the elbow branch);
- q4 = s4 (ψ − s2 q2 − s3 q3); q5 (5 joints): the angle about axis 5 from the arm's
  view of axis 1 to T's (where axis 5 lies along axis 1 and the tool point is offset:
  the rotation about axis 5 nearest T's remaining rotation).

Unreachable targets (the point beyond the reach, or nearer axis 1 than the lateral
offset) give NaN through the clamped acos.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ...model.values import Robot, joint_symbol
from ..fkine import elementary
from ..guards import residue_or, wrap_angle
from .chain import _axis_vec, _Chain, _inv, _perp, _prod, _split, _target
from .forms import _revolute_candidates, _Samples, definer
from .parallel import GEOMETRY_TOL, _angle, _lines, _number, _rot_a, _senses
from .position import _solve_position
from .solution import IKError, Solution, Step

CLASS4 = "yaw + parallel pitch"
CLASS5 = "yaw + parallel pitch + roll"
CLASSES = (CLASS4, CLASS5)
# sin² of the angle between axes 5 and 1 below this: the roll is taken from T's whole
# rotation (a q5 error δ moves an offset tool point by offset·δ: 1e-8 rad from the
# rounding of a 1e-8 vector, 1e-10 m at a 0.01 m offset)
ROLL_TOL = 1e-16


def _perpendicular(l1, l2) -> float:
    """|cos| of the angle between two axes (0 for perpendicular)."""
    return float(abs(np.dot(l1[1], l2[1])))


def failure(structure: str, chain: _Chain) -> str | None:
    """None if the chain is in the class, else which geometric condition fails (axes at
    q = 0, directions within GEOMETRY_TOL rad)."""
    if structure not in ("RRRR", "RRRRR"):
        return "not a 4R or 5R arm: no yaw-pitch closed form"
    lines = _lines(chain)
    ang, k = max((_angle(lines[k], lines[k + 1]), k) for k in (1, 2))
    if ang > GEOMETRY_TOL:
        return (f"axes 2, 3, 4 are not parallel: {math.degrees(ang):.4g}° between "
                f"{k + 1} and {k + 2}")
    if _perpendicular(lines[0], lines[1]) > GEOMETRY_TOL:
        return (f"axis 1 is not perpendicular to the parallel axes 2, 3, 4: "
                f"{90 - math.degrees(math.acos(_perpendicular(lines[0], lines[1]))):.4g}° off")
    if len(lines) == 5 and _perpendicular(lines[3], lines[4]) > GEOMETRY_TOL:
        return (f"axis 5 is not perpendicular to the parallel axes 2, 3, 4 (no wrist roll "
                f"about the approach): "
                f"{90 - math.degrees(math.acos(_perpendicular(lines[3], lines[4]))):.4g}° off")
    return None


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _exact(v: np.ndarray) -> sp.Matrix:
    return sp.Matrix([_number(x) for x in v])


def _approach_axis(n_tool: np.ndarray) -> np.ndarray:
    """The tool's approach axis for 4 joints: the first of z, x, y perpendicular to the
    pitch axes' direction n (tool frame), else z projected onto the plane normal to n."""
    for e in (2, 0, 1):
        if abs(n_tool[e]) <= GEOMETRY_TOL:
            return np.eye(3)[e]
    z = np.eye(3)[2]
    return _unit(z - np.dot(z, n_tool) * n_tool)


def _roll_axis(v: np.ndarray) -> np.ndarray:
    """A tool-frame reference perpendicular to the approach v (compared for the roll):
    the first of x, y, z perpendicular to v, else x projected."""
    for e in (0, 1, 2):
        if abs(v[e]) <= GEOMETRY_TOL:
            return np.eye(3)[e]
    x = np.eye(3)[0]
    return _unit(x - np.dot(x, v) * v)


def _numeric(m: sp.Matrix) -> np.ndarray:
    return np.array(m.evalf(), dtype=float)


def derive_yaw_pitch(robot: Robot) -> Solution:
    """The closed-form IK of a yaw-pitch arm (4 joints) or yaw-pitch-roll arm (5 joints);
    raises IKError (saying which condition fails) outside the class."""
    chain = _split(robot)
    if robot.planar:
        raise IKError("planar arm: no yaw-pitch closed form")
    why = failure(robot.structure, chain)
    if why is not None:
        raise IKError(why)
    n = robot.n
    tsyms, Tm = _target(robot, "T16")
    base = _prod([elementary(e, False, robot.parameters) for e in robot.base], 4)
    tool = _prod([elementary(e, False, robot.parameters) for e in robot.tool], 4)
    Tb = _inv(base) * Tm  # the base undone (exact); the tool is part of the last constant
    steps: list[Step] = []
    branches: list[str] = []
    sigmas: list[sp.Symbol] = []
    samples = _Samples(robot, tsyms, "T16")

    define = definer(steps, samples)

    joints = chain.joints
    a = joints[1].axis
    ia = "xyz".index(a)
    i, k = _perp(a)
    q = [joint_symbol(j) for j in range(n)]
    zero = {s: 0 for s in q}
    F1 = _prod([chain.consts[0], chain.mats[0], chain.consts[1]], 4)
    P = _prod([chain.mats[1], chain.consts[2], chain.mats[2], chain.consts[3], chain.mats[3]], 4)
    P0 = P.subs(zero)
    P0R = P0[:3, :3]
    s2, s3, s4 = _senses(chain, a, q)
    at = {q[1]: 0.37, q[2]: -1.1, q[3]: 2.3}
    err = (P[:3, :3].subs(at) - _rot_a(a, s2 * 0.37 + s3 * -1.1 + s4 * 2.3) * P0R).evalf()
    if max(abs(float(e)) for e in err) > 1e-9:
        raise IKError("axes 2, 3, 4 are parallel but their rotation is not planar")
    avec = _axis_vec(a, 3)
    origin = sp.Matrix([0, 0, 0, 1])
    # u: axis 1 in F1 (C1ᵀ e1: J1 turns about it, so it is constant there); h = a × u:
    # the arm's horizontal; (u, h) span the plane the pitch axes are normal to
    u = chain.consts[1][:3, :3].T * _axis_vec(joints[0].axis, 3)
    h = avec.cross(u)
    yaw_axis = _numeric(base[:3, :3] * chain.consts[0][:3, :3]
                        * _axis_vec(joints[0].axis, 3)).ravel()  # axis 1 in the world
    coupled = False  # 5 joints, tool point off axis 5: q1 depends on q5
    if n == 4:
        E = chain.consts[4] * tool  # frame after J4 → tool
        n_tool = _numeric((P0R * E[:3, :3]).T * avec).ravel()
        v = _approach_axis(n_tool)
        d0 = P0R * E[:3, :3] * _exact(v)  # approach in F1 at ψ = 0
        x4 = E * origin  # the tool point after J4
        x_tool = origin
    else:
        E4, E = chain.consts[4], chain.consts[5] * tool
        a5 = _axis_vec(joints[4].axis, 3)
        e5 = E[:3, 3]  # tool point in J5's frame; J5 fixes the points on its axis
        foot = a5 * (a5.T * e5)[0]
        v = _numeric(E[:3, :3].T * a5).ravel()
        d0 = P0R * E4[:3, :3] * a5
        x4 = E4 * foot.col_join(sp.Matrix([1]))
        if float(np.abs(_numeric(e5 - foot)).max()) <= GEOMETRY_TOL:
            x_tool = origin
        else:  # first the foot of the tool point on axis 5 (fixed in the tool frame too)
            x_tool = _inv(E) * foot.col_join(sp.Matrix([1]))
            coupled = True
    if abs(float(_numeric(d0)[ia, 0])) > GEOMETRY_TOL:
        raise IKError("the approach axis is not perpendicular to the pitch axes")
    psi = sp.Symbol("psi", real=True)
    q1w = sp.Symbol("q1_w", real=True) if coupled else q[0]
    for env in samples.points:
        env[psi] = s2 * env[q[1]] + s3 * env[q[2]] + s4 * env[q[3]]
        env[q1w] = env[q[0]]
    sigma = sp.Symbol(f"sigma{len(sigmas) + 1}", real=True)
    sigmas.append(sigma)
    branches.append("shoulder")

    def yaw(point: sp.Matrix, x: sp.Matrix, sym: sp.Symbol, what: str,
            near: sp.Symbol | None = None) -> None:
        """q1 (as `sym`) from: the a-component of `point` in F1 is that of P0 x; with
        `near`, the root of the two nearest it instead of a branch of its own."""
        p1 = (_inv(F1) * point.col_join(sp.Matrix([1])))[:3, 0]
        eq = sp.expand(p1[ia] - (P0 * x)[ia])
        cands = [c for c in _revolute_candidates([eq], 0, q[0], sigma, samples) if c.branch]
        if not eq.has(q[0]) or not cands:
            raise IKError("q1: the pitch axes' plane does not depend on joint 1")
        best = min(cands, key=lambda c: c.ops)
        joint = sym == q[0]
        expr = best.expr
        if near is not None:
            # atan2(B, A) ± α: the root nearer `near` is + iff sin(near − atan2(B, A)) ≥ 0
            # (α = acos ∈ [0, π]), i.e. A sin(near) − B cos(near) ≥ 0
            phi = expr.subs(sigma, 0)
            alpha = sp.expand((expr - phi) / sigma)
            B, A = phi.args
            expr = phi + sp.Piecewise((alpha, A * sp.sin(near) - B * sp.cos(near) >= 0),
                                      (-alpha, True))
        steps.append(Step(sym, expr, 0 if joint else None,
                          0 if near is None else None,
                          f"a-component of {what} in F1 is constant: {best.form}"
                          + (", the root nearer q1_w" if near is not None else ""),
                          angle=not joint))

    px = define("w_", (Tb * x_tool)[:3, 0])
    yaw(px, x4, q1w, "the point" if not coupled else "the foot of the tool point on axis 5")
    # ψ: the approach direction d1 (in F1) keeps its elevation e = d1·u (the angle to
    # axis 1, which the yaw does not change); its horizontal part, of length √(1 − e²),
    # goes along ±h, the sign of d1·h (the side of T's approach)
    W = define("R_", list((F1[:3, :3].T * Tb[:3, :3]).xreplace({q[0]: q1w})))
    W = sp.Matrix(3, 3, list(W))
    d1 = W * _exact(v)
    el = define("e_", [d1.dot(u), d1.dot(h), d1.dot(avec)])
    r = sp.sqrt(el[1] ** 2 + el[2] ** 2)
    hz = sp.Symbol("hz", real=True)
    steps.append(Step(hz, sp.Piecewise((-r, el[1] < 0), (r, True))))
    samples.define(hz, steps[-1].expr)
    direction = el[0] * u + hz * h
    d0n = _numeric(d0)
    phi0 = sp.atan2(_number(d0n[k, 0]), _number(d0n[i, 0]))
    steps.append(Step(psi, sp.atan2(direction[k], direction[i]) - phi0, None, None,
                      "ψ = s2 q2 + s3 q3 + s4 q4: the approach keeps T's elevation to "
                      "axis 1", angle=True))
    if n == 5:
        # roll: axis 1 as seen from J5's frame (T's: E Wᵀ u; the arm's before J5:
        # (R_a(ψ) P0 E4)ᵀ u) turned by q5 about axis 5
        x5 = define("x_", list(E[:3, :3] * W.T * u))
        y4 = (_rot_a(a, psi) * P0R * E4[:3, :3]).T * u
        j5 = joints[4]
        i5, k5 = _perp(j5.axis)
        sgn = -1 if j5.flip else 1
        ys = x5[i5] * y4[k5] - x5[k5] * y4[i5]
        xs = x5[i5] * y4[i5] + x5[k5] * y4[k5]
        if coupled:
            # Axis 5 along axis 1 (x5 has no component across axis 5): the roll and the
            # yaw turn about one line and q5 is free for the orientation but not for the
            # offset tool point: take the rotation about axis 5 nearest T's (exact on
            # T's yaw, q1_w), (M[k,i] − M[i,k], M[i,i] + M[k,k]) of the remaining M
            M = (_rot_a(a, psi) * P0R * E4[:3, :3]).T * W * E[:3, :3].T
            r2 = x5[i5] ** 2 + x5[k5] ** 2
            ys = residue_or(r2, ROLL_TOL, ys, M[k5, i5] - M[i5, k5])
            xs = residue_or(r2, ROLL_TOL, xs, M[i5, i5] + M[k5, k5])
        steps.append(Step(q[4], sgn * sp.atan2(ys, xs), 4, None,
                          "roll: axis 1 as T sees it from the tool, turned about axis 5"))
        if coupled:  # now the tool point after J4 is known: q1 from it
            px = define("p_", Tb[:3, 3])
            x4 = E4 * chain.mats[4] * E * origin
            yaw(px, x4, q[0], "the tool point", near=q1w)

    # q2, q3: the origin of J4's frame in F1, a planar 2R problem
    p1 = (_inv(F1) * px.col_join(sp.Matrix([1])))[:3, 0]
    off = _rot_a(a, psi) * P0R * x4[:3, 0]
    w4 = [0, 0, 0]
    w4[i], w4[k] = p1[i] - off[i], p1[k] - off[k]
    w4[ia] = P0[ia, 3]  # a constant (J2 keeps it): not recomputed from the target
    w4 = define("v_", w4)
    sub = _Chain([sp.eye(4), chain.consts[2], chain.consts[3]], joints[1:3], chain.mats[1:3],
                 False)
    _solve_position(robot, sub, 2, sp.zeros(3, 1), w4, steps, branches, sigmas, samples,
                    first=1)
    steps.append(Step(q[3], s4 * (wrap_angle(psi) - s2 * q[1] - s3 * wrap_angle(q[2])), 3,
                      None, "q4 = s4 (ψ − s2 q2 − s3 q3)"))
    axes = {"yaw_axis": tuple(float(x) for x in yaw_axis),
            "approach": tuple(float(x) for x in v) if n == 4 else None}
    cls = CLASS4 if n == 4 else CLASS5
    return Solution(robot, cls, "T16", tsyms, steps, branches, sigmas, **axes)

