"""Reading decimal angles as the exact angles they stand for.

Model files and URDFs write ``1.57079632679`` or ``-1.5707963267948966`` for π/2. Left as
decimals, cos(α) is 6e-17 rather than 0, the axes the closed-form IK looks for (parallel,
intersecting) are not found, and every product carries the noise. A decimal angle within
`SNAP_TOLERANCE` of a multiple of π/12 (15°) is therefore read as that exact multiple;
`Robot.snaps` lists each one, and ``snap=False`` (``--no-snap``, ``snap: false``) keeps
the literals.
"""

from __future__ import annotations

import math
from dataclasses import replace

import sympy as sp

from .values import ET, ETS, DHLink, Robot, Snap

SNAP_TOLERANCE = 1e-9


def snap_angle(v: float, tolerance: float = SNAP_TOLERANCE) -> sp.Expr | None:
    """The exact multiple of π/12 within `tolerance` of `v`, or None."""
    k = round(v * 12 / math.pi)
    if abs(v - k * math.pi / 12) <= tolerance:
        return sp.pi * sp.Rational(k, 12) if k else sp.S.Zero
    return None


def snap_cosine(v: float) -> float:
    """A direction cosine within `SNAP_TOLERANCE` of 0 or ±1 as that value, else `v`."""
    for exact in (0.0, 1.0, -1.0):
        if abs(v - exact) <= SNAP_TOLERANCE:
            return exact
    return v


def _exact(value: sp.Expr, tolerance: float = SNAP_TOLERANCE) -> sp.Expr | None:
    """`value` snapped, if it is a constant written with decimals (not already exact)."""
    value = sp.sympify(value)
    if value.free_symbols or not value.has(sp.Float):
        return None
    return snap_angle(float(value), tolerance)


def _ets(ets: ETS, what: str, snaps: list[Snap], tolerance: float = SNAP_TOLERANCE) -> ETS:
    out = []
    for k, e in enumerate(ets):
        exact = None if e.is_joint or not e.is_rotation else _exact(e.value, tolerance)
        if exact is None:
            out.append(e)
            continue
        snaps.append(Snap(f"{what} {e} (transform {k + 1})", sp.sstr(e.value), sp.sstr(exact)))
        if exact != 0:
            out.append(ET(e.kind, exact))
    return ETS(tuple(out), ets.planar)


def _link(link: DHLink, j: int, snaps: list[Snap], tolerance: float = SNAP_TOLERANCE
          ) -> DHLink:
    angles = ["alpha", "offset" if link.is_revolute else "theta"]
    changes = {}
    for f in angles:
        exact = _exact(getattr(link, f), tolerance)
        if exact is not None:
            snaps.append(Snap(f"dh.links[{j}].{f}", sp.sstr(getattr(link, f)), sp.sstr(exact)))
            changes[f] = exact
    return replace(link, **changes) if changes else link


def snap_robot(robot: Robot, tolerance: float = SNAP_TOLERANCE) -> Robot:
    """`robot` with its decimal angles read as exact (see the module docstring); a
    larger `tolerance` reads angles written with fewer digits (1.5708 for π/2: 1e-5)."""
    snaps: list[Snap] = []
    if robot.convention == "ets":
        chain = _ets(robot.chain, "ets", snaps, tolerance)
        links = robot.links
    else:
        links = tuple(_link(lk, j, snaps, tolerance) for j, lk in enumerate(robot.links))
        chain = ETS(tuple(e for j, lk in enumerate(links) for e in lk.ets(j, robot.convention)),
                    robot.planar)
    base = _ets(robot.base, "base", snaps, tolerance)
    tool = _ets(robot.tool, "tool", snaps, tolerance)
    if not snaps:
        return robot
    return replace(robot, chain=chain, links=links, base=base, tool=tool,
                   snaps=robot.snaps + tuple(snaps))
