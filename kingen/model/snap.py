"""Reading decimal angles as the exact angles they stand for.

Model files and URDFs write ``1.57079632679``, ``-1.5707963267948966`` or ``1.5708`` for
π/2. Left as decimals, cos(α) is 6e-17 (or 4e-6) rather than 0, the axes the closed-form
IK looks for (parallel, intersecting, perpendicular) are not found, and every product
carries the noise. A decimal angle is therefore read as the exact multiple kπ/12 (15°)
it stands for when

- it is within `SNAP_TOLERANCE` (1e-9 rad) of kπ/12 (long decimals, and values computed
  from the file such as a URDF axis's angles), or
- its digits as written are kπ/12 rounded to that many decimal places, with at least
  `MIN_PLACES` (4) of them: ``1.5708``, ``-1.5708``, ``3.14159``, ``3.1416``,
  ``0.7854``, ``1.0472``, ``1.5708e0``, ``15708e-4`` are exact; ``1.571`` and ``1.57``
  (3 and 2 places: 2e-4 and 8e-4 rad from π/2), ``1.5707`` (π/2 rounds to 1.5708) and
  ``1.57080001`` are not. Four places bound the change to 5e-5 rad.

`Robot.snaps` lists each one, and ``snap=False`` (``--no-snap``, ``snap: false``) keeps
the literals. The written digits travel with the value (`ET.written`, `DHLink.written`,
`UrdfJoint.rpy_written`) from the parser, which alone sees them.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import replace

import sympy as sp

from .values import ET, ETS, DHLink, Robot, Snap

SNAP_TOLERANCE = 1e-9
MIN_PLACES = 4  # decimal places a written angle needs to be read by its digits
# more places than this: the digits are within 5e-10 of kπ/12, which SNAP_TOLERANCE covers
_MAX_PLACES = 12
_LITERAL = re.compile(r"[ \t]*([-+]?)[ \t]*([0-9]*)(?:\.([0-9]*))?(?:[eE]([-+]?[0-9]+))?[ \t]*",
                      re.ASCII)


def decimal_literal(text: str) -> str | None:
    """`text` (stripped) if it is one signed decimal number with a fraction or an exponent
    (``-1.5708``, ``1.5708e0``), the form whose written digits `snap_angle` reads; else
    None (integers, expressions, names)."""
    m = _LITERAL.fullmatch(text)
    if not m or not (m.group(2) or m.group(3)) or (m.group(3) is None and m.group(4) is None):
        return None
    return text.strip()


def _written_places(written: str) -> tuple[int, int] | None:
    """(N, d) with `written` = N·10^-d exactly (d the decimal places as written), or None."""
    m = _LITERAL.fullmatch(written)
    if not m:
        return None
    sign, whole, frac, exp = m.groups()
    frac = frac or ""
    if len(exp or "") > 6:
        return None
    n = int((whole + frac) or "0")
    return (-n if sign == "-" else n), len(frac) - int(exp or 0)


@functools.lru_cache(maxsize=4096)
def _rounded(k: int, places: int) -> int:
    """kπ/12 · 10^places rounded to the nearest integer (exactly: sympy evaluates π to
    the digits needed; kπ/12 is irrational for k ≠ 0, so there is no tie)."""
    return int(sp.floor(sp.pi * k * sp.Integer(10) ** places / 12 + sp.S.Half))


def snap_angle(v: float, tolerance: float = SNAP_TOLERANCE,
               written: str | None = None) -> sp.Expr | None:
    """The exact multiple kπ/12 that `v` stands for, or None: within `tolerance` of
    it, or (given the literal `written` as in the file) written as kπ/12 rounded to at
    least `MIN_PLACES` decimal places (see the module docstring)."""
    k = round(v * 12 / math.pi)
    if not abs(v - k * math.pi / 12) <= tolerance:
        nd = _written_places(written) if written is not None and k else None
        if nd is None or not MIN_PLACES <= nd[1] <= _MAX_PLACES or nd[0] != _rounded(k, nd[1]):
            return None
    return sp.pi * sp.Rational(k, 12) if k else sp.S.Zero


def snap_cosine(v: float) -> float:
    """A direction cosine within `SNAP_TOLERANCE` of 0 or ±1 as that value, else `v`."""
    for exact in (0.0, 1.0, -1.0):
        if abs(v - exact) <= SNAP_TOLERANCE:
            return exact
    return v


def _exact(value: sp.Expr, tolerance: float = SNAP_TOLERANCE,
           written: str | None = None) -> sp.Expr | None:
    """`value` snapped, if it is a constant written with decimals (not already exact)."""
    value = sp.sympify(value)
    if value.free_symbols or not value.has(sp.Float):
        return None
    return snap_angle(float(value), tolerance, written if value.is_Float else None)


def _ets(ets: ETS, what: str, snaps: list[Snap], tolerance: float = SNAP_TOLERANCE) -> ETS:
    out = []
    for k, e in enumerate(ets):
        exact = (None if e.is_joint or not e.is_rotation
                 else _exact(e.value, tolerance, e.written))
        if exact is None:
            out.append(e)
            continue
        snaps.append(Snap(f"{what} {e} (transform {k + 1})", e.written or sp.sstr(e.value),
                          sp.sstr(exact)))
        if exact != 0:
            out.append(ET(e.kind, exact))
    return ETS(tuple(out), ets.planar)


def _link(link: DHLink, j: int, snaps: list[Snap], tolerance: float = SNAP_TOLERANCE
          ) -> DHLink:
    angles = ["alpha", "offset" if link.is_revolute else "theta"]
    written = dict(link.written)
    changes = {}
    for f in angles:
        exact = _exact(getattr(link, f), tolerance, written.get(f))
        if exact is not None:
            snaps.append(Snap(f"dh.links[{j}].{f}", written.get(f) or sp.sstr(getattr(link, f)),
                              sp.sstr(exact)))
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
