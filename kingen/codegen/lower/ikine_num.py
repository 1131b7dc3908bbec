"""Numerical inverse kinematics: a generated Levenberg–Marquardt solver.

The loop is written once per language, the same text for every model: the C runtime
`templates/c/runtime/kg_lm.c` over a `kg_real` type (so the double `<name>.c` and the
float `<name>_f.c` paste the same source, as static functions) and the Python runtime
`templates/python/runtime/kg_lm.py` (scalar, only `math`, plus a numpy batch variant over
M targets whose restarts come from numpy's generator). What depends on the model is
generated in front of it (`templates/<lang>/kinds/ikine_num.*.j2`): sizes and joint
ranges, and in C the kernels over the structure of the Jacobian — the pose error, the
normal equations JᵀWJ (lower triangle), JᵀWe with the structural zeros of J left out,
the unrolled Cholesky solve of the damped step (factor in locals), the projection onto
the limits and the active set, unrolled with the limits as literals. C and scalar Python
take the same steps with the same restart sequence (identical iterates); both call the
generated `fkine_jacob0`, and the generated closed-form `ikine` for restart seeds where
the robot has one. The options' defaults are `DEFAULTS` (float: `FLOAT_DEFAULTS`),
rendered into both.

- error: ``e = [t* − t; angle-axis(R* Rᵀ)]`` in the world frame (planar
  ``[t* − t; θ* − θ]``), weighted by the task mask W (tx ty tz rx ry rz; planar uses
  tx ty rz); residual ``‖W^½ e‖``; converged iff residual ≤ tol (default 1e-12, float 1e-5);
  the angle-axis factor θ/‖l‖ = asin(s)/(2s) (s = ‖l‖/2) is its series 1/2 + ‖l‖²/48
  below ‖l‖ = 1e-4 (the next term is 5e-19 of it), so no atan2 near a solution;
- step: ``(Jᵀ W J + λ I) Δq = Jᵀ W e`` (Cholesky); first λ = λ0·max diag·min(1, r²)
  (λ0 = 0.1: damped from far, nearly Gauss–Newton from a warm start), then Nielsen's
  update from the gain ratio (× max(1/3, 1 − (2ρ − 1)³) on success, × ν with ν doubling
  on failure), λ ≥ 1e-12·max diag; A and g are computed once per accepted point (kept
  over rejected steps);
- joint limits: every candidate is clamped to the model's limits; revolute joints
  without limits are kept in [−π, π]; active set: a joint at a limit that the gradient
  g pushes out is held (its row and column of A and its g zeroed: Δq_j = 0), so the
  other joints still descend instead of the step being clamped to nothing — in the
  attempts that no closed-form seed follows (a first attempt pinned at a limit ends
  sooner without it, and a seed costs less than sliding along the limit);
- an attempt ends when it converges, when the model predicts no decrease along the
  (clamped) step (``pred ≤ 1e-12·E``: a stationary point, or pinned at a limit), when E
  did not halve in ten iterations, after 20 rejections in a row, or after `max_iter`
  iterations; then it restarts, at most `max_restarts` times: first from the
  closed-form solutions of T where the robot has a closed form (each limited revolute
  joint moved by ±2π into its limits when that brings it there, nearest q0 first, those
  within the limits first), then from pseudo-random configurations within the limits
  (splitmix64 from `seed`); not converged: the best q found, status SINGULAR if that
  attempt stalled, else ITERATION_LIMIT;
- redundant arms (`min_norm` = k > 0, more joints than weighted task rows): after
  convergence, steps ``Δq = Jfᵀ (Jf Jfᵀ)⁻¹ (ea + k Jf q) − k q`` (for k = 1 the smallest
  q + Δq on the linearised constraint; at most 0.5 rad), each followed by Gauss–Newton
  corrections back to the tolerance, kept if ‖q‖ did not grow, else undone with k
  halved; joints at a limit that a step would push out are held (active set). It
  converges linearly to a (local) minimum-norm solution: q has no component left in the
  null space of the free joints' Jacobian. The last point within tolerance is returned.

Input: T must pass the target test of every IK function (`<name>_target_valid`'s, in
the C a template macro, in Python `_pose_valid`), q0 be finite, tol lie in TOL_RANGE and
each weight be 0 or at least WEIGHT_MIN; anything else is INVALID_INPUT with q NaN.

Work bound: at most ``(max_restarts + 1)(max_iter + 1) + max_iter`` FK+Jacobian
evaluations (each iteration at most one), each with O(N³) arithmetic, and at most one
closed-form IK; no heap, fixed-size stack arrays, no globals.
"""

from __future__ import annotations

from ...kinematics.ikine.solution import Solution
from ...kinematics.jacobian import structural_zeros
from ...model.values import Robot
from .. import ir
from ..printers import float_literal

STATUS = ("converged", "iteration limit", "singular", "invalid input")
CONVERGED, ITERATION_LIMIT, SINGULAR, INVALID_INPUT = range(4)
# The options' defaults: the one place they are written (rendered into the C headers'
# KG_IK_OPTIONS_DEFAULT / KG_IK_OPTIONS_F_DEFAULT and the Python IK_DEFAULTS).
DEFAULTS = {"tol": 1e-12, "max_iter": 100, "max_restarts": 50, "mask": (1.0,) * 6,
            "use_limits": True, "min_norm": 0.0, "lambda0": 0.1, "seed": 1}
# Single precision (`--real float`): the tolerance on the residual (m and rad) is 1e-5,
# about 100 float epsilons (1.19e-7) for an arm of a metre, whose float FK is exact to
# ~1e-7..1e-6; every other default is the double one. The residual is absolute: for
# lengths in other units than metres scale tol with them.
FLOAT_DEFAULTS = DEFAULTS | {"tol": 1e-5}
# The accepted options, the same in every language and precision: a tolerance below 1e-15
# is below the rounding of any pose, one above 1e-3 (or DBL_MAX) calls a pose 1 mm or
# 1 mrad away converged; a weight in (0, 1e-6) (a denormal) shrinks its error row until any
# target "converges". Anything else gives the INVALID_INPUT status.
TOL_RANGE = (1e-15, 1e-3)
WEIGHT_MIN = 1e-6  # each task weight is 0 (row ignored) or in [WEIGHT_MIN, inf)


def seed_target(solution: Solution | None) -> dict | None:
    """How the restarts call the closed-form IK for seeds: its target (the pose itself,
    or the position elements of the pose for a point target) and its number of rows;
    None without a closed form."""
    if solution is None:
        return None
    point = {"p2": [2, 5], "p3": [3, 7, 11]}.get(solution.target)
    return {"nsol": solution.nsol, "point": point, "target": solution.target}


def extra(robot: Robot, solution: Solution | None = None) -> dict:
    """What the ikine_num templates need, numbers preformatted; `solution` is the
    closed-form IK whose solutions seed the restarts, if the robot has one."""
    lim = robot.joint_limits()
    limited = bool(robot.qlim)
    bounded = [lim is not None for lim in robot.limits()]
    n = robot.n
    rows = 3 if robot.planar else 6
    zero = set(structural_zeros(robot))
    g_rows = [[i for i in range(rows) if i * n + j not in zero] for j in range(n)]
    a_rows = [[[i for i in g_rows[j] if i * n + k not in zero] for k in range(j + 1)]
              for j in range(n)]
    return {
        "g_rows": g_rows, "a_rows": a_rows,  # rows i of J that contribute (structural zeros)
        "n": n, "rows": rows, "rows_min": 1, "K": max(n, rows), "planar": robot.planar,
        "pose_size": robot.pose_shape[0] * robot.pose_shape[1],
        "pose_rows": robot.pose_shape[0], "limited": limited,
        "lo": [float_literal(a) for a, _ in lim], "hi": [float_literal(b) for _, b in lim],
        "lo_v": [float(a) for a, _ in lim], "hi_v": [float(b) for _, b in lim],
        "defaults": DEFAULTS, "defaults_float": FLOAT_DEFAULTS,
        "tol_range": TOL_RANGE, "weight_min": WEIGHT_MIN,
        "clamp": [int(b) for b in bounded],  # limited joints are clamped to their limits,
        "wrap": [int(not b and c == "R") for b, c in zip(bounded, robot.structure,
                                                        strict=True)],  # unlimited wrapped
        "revolute": [int(c == "R") for c in robot.structure],
        "seed": seed_target(solution),
    }


def functions(robot: Robot, solution: Solution | None = None) -> list[ir.Function]:
    """One function of kind ``ikine_num`` (it calls the generated fkine_jacob0, and the
    closed-form ikine of `solution` for restart seeds when there is one)."""
    shape = robot.pose_shape
    fn = ir.Function(
        "ikine_num",
        "Numerical IK (Levenberg-Marquardt with restarts) on the generated fkine_jacob0.",
        (ir.Array("T", shape, "target pose"), ir.Array("q0", (robot.n,), "initial guess")),
        (ir.Array("q", (robot.n,), "solution"),), {}, kind="ikine_num",
        extra=extra(robot, solution))
    return [fn]
