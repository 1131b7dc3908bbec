"""Closed-form inverse kinematics, derived symbolically from the model's structure.

The chain (links only; base and tool are undone on the target first) is read as
``C0 J1 C1 J2 … Jn Cn``: joints J and constant transforms C. Joint offsets and flips
are constant factors and signs inside that chain, so they are undone automatically.

Classes, recognised from the structure:

- *spherical wrist* (6 joints, the last three revolute with intersecting axes): the wrist
  centre is found from the target (Pieper's decoupling), joints 1–3 solve the position
  of that point, joints 4–6 the remaining rotation;
- *three parallel axes* (6R, axes 2, 3, 4 parallel, axes 5 and 6 meeting: the UR
  family; tried when axes 4–6 have no common point): see `parallel`;
- *three axes meeting* (6R, axes 3, 4, 5 meeting in a point; tried after the two above,
  never for a locked chain): q6 from a quartic (axes 1 and 2 skew) or an acos, see `mid`;
- *chain inverted* (6 joints outside the classes above): the arm read from the tool
  back, so that axes 1–3 meeting, axes 3, 4, 5 parallel or axes 2, 3, 4 meeting fit them:
  see `inverted`;
- *position* (3 joints, or planar with 2): joints solve the position of the tool point;
- *SCARA* (R R P R about parallel axes): x, y, z as position, then the yaw (roll and
  pitch of the target are ignored);
- *planar 3R*: the point on the last axis as position, then the heading;
- *yaw + parallel pitch* (4R: axis 1 ⟂ axes 2–4, parallel) and *… + roll* (5R, axis 5
  ⟂ them): position, approach pitch (and roll), see `yaw_pitch`.

Position problems are solved by an equation search (in the spirit of Pieper, Paul and
IKBT): for every split of the chain, ``(C0 J1 … Jk Ck)⁻¹ p = J(k+1) … w`` gives three
equations, plus the invariants of the next joint (a revolute joint keeps the component
along its axis, the norm across it and the full norm). Repeatedly, an equation with a
single unknown joint is solved in one of the forms

- two equations linear in (cos θ, sin θ) with a known determinant: ``θ = atan2(s, c)``;
- ``A cos θ + B sin θ + C = 0``: ``θ = atan2(B, A) ± acos(−C / √(A² + B²))``, a branch;
- prismatic ``A d + C = 0`` or ``A d² + B d + C = 0`` (a branch unless limits exclude a root);

best form first. Every ± is a branch sign σ_k = ±1; a configuration is the vector of
signs; unreachable targets give NaN (arguments of acos/sqrt are clamped only within
`CLAMP`). The spherical wrist uses the same forms in the order that stays finite and
exact at the wrist singularity: q4 from the direction of the wrist axis (the branch is
the sign of sin q5), then q5 and q6 from atan2.
"""

from __future__ import annotations

import sympy as sp

from ...model.values import Robot, joint_symbol
from ..fkine import elementary
from .chain import _axes_parallel, _inv, _perp, _prod, _split, _target
from .forms import _Samples, definer
from .free import derive_free, inverted_samples
from .inverted import derive_inverted
from .mid import CLASS as MID
from .mid import failure as mid_failure
from .mid import solve_mid
from .parallel import CLASS as PARALLEL
from .parallel import failure as parallel_failure
from .parallel import solve_parallel, wrist_failure
from .position import _solve_position
from .solution import IKError, Solution, Step
from .wrist import _solve_wrist, _wrist_centre
from .yaw_pitch import CLASSES as YAW_PITCH
from .yaw_pitch import derive_yaw_pitch

# the spatial classes, for the message of an arm outside them (one list, kept in step)
COVERED = ("closed forms cover 3-joint position arms, SCARA (RRPR), yaw-pitch 4R/5R arms, "
           "6-joint arms with a spherical wrist, three parallel axes or axes 3–5 meeting "
           "(each at either end) and 7-joint arms with a free joint (8-joint arms with "
           "two); use the numerical IK")


def _classify(robot: Robot) -> tuple[str, str]:
    s, n = robot.structure, robot.n
    if robot.planar:
        if n == 2:
            return "position", "p2"
        if n == 3 and s == "RRR":
            return "planar 3R", "T9"
        raise IKError(f"planar {s}: closed forms exist for planar 2-joint arms (position) "
                      "and planar 3R arms (pose) only")
    if n == 3:
        return "position", "p3"
    if n == 4 and s == "RRPR":
        if not _axes_parallel(robot):
            raise IKError("RRPR arm whose joint axes are not all parallel: not a SCARA")
        return "SCARA", "T16"
    if n == 6:
        return "spherical wrist", "T16"
    if n in (4, 5) and s == "R" * n:
        return YAW_PITCH[n - 4], "T16"  # or says which of its conditions fails
    raise IKError(f"{n}-joint spatial arm ({s}): {COVERED}")


def derive(robot: Robot, samples: _Samples | None = None) -> Solution:
    """Derive the closed-form IK of `robot` (raises IKError outside the classes); a 6-joint
    arm outside the forward classes is tried read from the tool back (`inverted`), a
    7-joint arm with one joint locked (`free`), an 8-joint arm with two. `samples`: the
    consistent sample points for sign tests, when `robot` cannot give them itself (a chain
    with a locked joint)."""
    if robot.n in (7, 8) and not robot.planar and samples is None:
        # 7 (8) joints: lock one (two: the model's free_joint, or the first that leaves a
        # solvable 6R) and solve the rest for each value of it
        return derive_free(robot, robot.free_joint, derive)
    try:
        return _derive(robot, samples)
    except IKError as forward:
        if robot.n != 6 or robot.planar:
            raise

        def backward_classes(inv: Robot) -> Solution:
            # a locked chain's sample points, read for the inverted chain
            return _derive(inv, None if samples is None else inverted_samples(samples, 6))
        try:
            return derive_inverted(robot, backward_classes)
        except IKError as backward:
            raise IKError(f"{forward.message}; nor read from the tool back: "
                          f"{backward.message}") from None


def _derive(robot: Robot, samples: _Samples | None = None) -> Solution:
    """The forward classes (the chain as given, base to tool)."""
    cls, target = _classify(robot)
    if cls in YAW_PITCH:
        try:
            return derive_yaw_pitch(robot)
        except IKError as e:
            raise IKError(f"{robot.n}-joint spatial arm ({robot.structure}): {e.message}; "
                          f"{COVERED}") from None
    chain = _split(robot)
    tsyms, Tm = _target(robot, target)
    size = chain.size
    base = _prod([elementary(e, robot.planar, robot.parameters) for e in robot.base], size)
    tool = _prod([elementary(e, robot.planar, robot.parameters) for e in robot.tool], size)
    steps: list[Step] = []
    branches: list[str] = []
    sigmas: list[sp.Symbol] = []
    dim = size - 1
    locked = samples  # given only for a locked chain (free-joint classes)
    if samples is None:
        samples = _Samples(robot, tsyms, target)

    define = definer(steps, samples)

    if target in ("p2", "p3"):
        # the tool point, in the end frame of the links, must reach base⁻¹ p
        p = define("p_", (_inv(base) * Tm)[:dim, dim])
        w = tool[:dim, dim]
        _solve_position(robot, chain, robot.n, w, p, steps, branches, sigmas, samples)
    else:
        Tc = _inv(base) * Tm * _inv(tool)
        n = robot.n
        if cls == "spherical wrist":
            try:
                c, c6 = _wrist_centre(chain)
            except IKError as no_wrist:
                # not a spherical wrist: three parallel axes (UR family), axes 3–5 meeting,
                # or say why not
                why = parallel_failure(robot.structure, chain)
                if why is not None:
                    revolute = all(e.is_rotation for e in chain.joints[3:6])
                    wrist = (wrist_failure(chain) + ": no spherical wrist" if revolute
                             else str(no_wrist))
                    # (not for a locked chain of the free-joint classes: their choice of
                    # the free joint stays as it was)
                    mid = mid_failure(robot.structure, chain) if locked is None else ""
                    if mid is not None:
                        raise IKError(f"{wrist}; {why}" + (f"; {mid}" if mid else "")) from None
                    independent = solve_mid(chain, Tc, steps, branches, sigmas)
                    return Solution(robot, MID, target, tsyms, steps, branches, sigmas,
                                    independent=independent)
                solve_parallel(chain, Tc, define, steps, branches, sigmas, samples, robot)
                return Solution(robot, PARALLEL, target, tsyms, steps, branches, sigmas)
            upto, w = 3, c
            pt = (Tc * c6.col_join(sp.Matrix([1])))[:3, 0]
        else:  # SCARA / planar 3R: the point on the last joint's axis
            last = chain.consts[n]
            upto = n - 1
            tl = last[:dim, dim]
            if cls == "SCARA":
                e = chain.joints[-1]
                a = "xyz".index(e.axis)
                if any(tl[i] != 0 for i in range(3) if i != a):
                    raise IKError("SCARA tool point is off the last joint's axis")
                w = sp.zeros(3, 1)
                w[a] = tl[a]
                pt = Tc[:3, 3]
            else:
                w = sp.zeros(dim, 1)
                pt = (Tc * _inv(last))[:dim, dim]
        p = define("w_", pt)
        _solve_position(robot, chain, upto, w, p, steps, branches, sigmas, samples)
        # the rotation the last joints must produce
        F = _prod([m for k in range(upto) for m in (chain.consts[k], chain.mats[k])]
                  + [chain.consts[upto]], size)
        Rt = define("R_", list(F[:dim, :dim].T * Tc[:dim, :dim]))
        Rt = sp.Matrix(dim, dim, list(Rt))
        if cls == "spherical wrist":
            _solve_wrist(chain, Rt, steps, branches, sigmas)
        else:
            e = chain.joints[-1]
            M = Rt * chain.consts[n][:dim, :dim].T
            i, k = _perp(e.axis) if not robot.planar else (0, 1)
            sgn = -1 if e.flip else 1
            # The rotation about the axis closest to M (max trace of R_a(θ)ᵀ M): exact
            # for a reachable target; for a SCARA target with roll and pitch, the yaw
            # that zeroes the rotation error about the tool axis.
            form = "yaw; roll and pitch ignored" if cls == "SCARA" else "heading"
            steps.append(Step(joint_symbol(n - 1),
                              sp.atan2(sgn * (M[k, i] - M[i, k]), M[i, i] + M[k, k]), n - 1,
                              None, form))
    # (kingen.verify.ikine.verify_solution checks it on reachable targets before use)
    return Solution(robot, cls, target, tsyms, steps, branches, sigmas)
