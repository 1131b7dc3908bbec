"""Human-readable description of a model: `kingen show MODEL`."""

from __future__ import annotations

import sympy as sp

from .model import ETS, Robot


def _v(x: sp.Expr) -> str:
    return sp.sstr(x, full_prec=False)


def describe(robot: Robot) -> str:
    """The model as its DH table or ETS string, with structure, base, tool and poses."""
    kind = "planar (SE(2), 3x3 poses)" if robot.planar else "spatial (SE(3), 4x4 poses)"
    lines = [f"{robot.name}: {robot.description}".rstrip(": ")]
    if robot.manufacturer:
        lines.append(f"manufacturer: {robot.manufacturer}")
    lines += [f"structure:    {robot.structure} ({robot.n} joints, {kind})",
              f"model:        {'ETS' if robot.convention == 'ets' else robot.convention + ' DH'}"]
    if robot.convention == "ets":
        lines.append(f"ets:          {robot.chain}")
    else:
        head = ["j", "theta", "d", "a", "alpha", "offset", "type"]
        rows = []
        for j, lk in enumerate(robot.links):
            q = f"{'-' if lk.flip else ''}q{j + 1}"
            rows.append([str(j + 1), q if lk.is_revolute else _v(lk.theta),
                         _v(lk.d) if lk.is_revolute else q, _v(lk.a), _v(lk.alpha),
                         _v(lk.offset), lk.sigma])
        widths = [max(len(r[i]) for r in [head] + rows) for i in range(len(head))]
        for r in [head] + rows:
            lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))
        lines.append(f"as ETS:       {robot.chain}")
    lines.append(f"base:         {_pose(robot.base)}")
    lines.append(f"tool:         {_pose(robot.tool)}")
    if robot.parameters:
        lines.append("parameters:   " + ", ".join(f"{s} = {_v(v)}" for s, v in
                                                  robot.parameters.items()))
    lim = ", ".join(f"[{lo:.4g}, {hi:.4g}]" for lo, hi in robot.joint_limits())
    lines.append(f"qlim:         {lim}{'' if robot.qlim else ' (defaults)'}")
    for name, values in robot.configs.items():
        lines.append(f"config {name}:".ljust(14) + "(" + ", ".join(_v(v) for v in values) + ")")
    return "\n".join(lines)


def _pose(ets: ETS) -> str:
    return str(ets) if len(ets) else "identity"
