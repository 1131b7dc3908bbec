"""Pictures with matplotlib (the optional extra ``kingen[plot]``): a robot's skeleton and
joint trajectories. matplotlib is imported when a picture is drawn, so the rest of
kingen works without it; figures are `matplotlib.figure.Figure`s with an Agg canvas, so
saving a PNG needs no display (headless), and Jupyter shows them inline.

The skeleton is a polyline through the origins of `kingen.fkine_all`'s frames (the base,
each joint's frame before its motion, the tool); each joint's axis is drawn as a short
segment along its frame's x, y or z axis (a dot for a planar revolute joint), and the
tool frame as its x (red), y (green) and z (blue) axes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from . import api
from .model.values import ET, Robot

COLOURS = ("tab:red", "tab:green", "tab:blue")


def _figure(size: tuple[float, float] = (6.0, 5.0)):
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # optional dependency
    from matplotlib.figure import Figure  # optional dependency

    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig


def _joints(robot: Robot) -> list[ET]:
    return [e for e in robot.full_chain() if e.is_joint]


def skeleton(robot: Robot, q: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """(points (N + 2, d), joint axes (N, d)): the frame origins along the chain and
    each joint's unit axis, d = 3 (2 for planar models)."""
    F = api.fkine_all(robot, np.asarray(q, dtype=float))
    d = F.shape[-1] - 1
    points = F[:, :d, d]
    axes = np.array([F[1 + j, :d, "xyz".index(e.axis)] for j, e in enumerate(_joints(robot))])
    return points, axes.reshape(len(axes), d)


def plot(robot: Robot, q: Sequence[float], ax=None, *, scale: float | None = None):
    """Draw `robot` at `q`: its skeleton, joint axes and tool frame; returns the axes
    (a new figure's, unless `ax` is given)."""
    points, axes = skeleton(robot, q)
    F = api.fkine_all(robot, np.asarray(q, dtype=float))
    d = points.shape[1]
    reach = float(np.abs(points - points[0]).max()) or 1.0
    size = scale if scale is not None else 0.12 * reach
    if ax is None:
        fig = _figure()
        ax = fig.add_subplot(projection="3d") if d == 3 else fig.add_subplot()
    ax.plot(*points.T, "-", color="0.3", linewidth=3, solid_capstyle="round")
    ax.plot(*points[1:-1].T, "o", color="tab:orange", markersize=6, label="joints")
    for p, a, e in zip(points[1:-1], axes, _joints(robot), strict=True):
        if d == 2 and e.is_rotation:
            continue  # a planar revolute axis is perpendicular to the page: the dot
        seg = np.array([p - size * a, p + size * a])
        ax.plot(*seg.T, "-", color="tab:orange", linewidth=1.5)
    tool = F[-1]
    for k in range(d):
        seg = np.array([points[-1], points[-1] + size * tool[:d, k]])
        ax.plot(*seg.T, "-", color=COLOURS[k], linewidth=2)
    lo, hi = points.min(axis=0) - size, points.max(axis=0) + size
    centre, half = (lo + hi) / 2, float((hi - lo).max()) / 2
    for k, name in enumerate("xyz"[:d]):
        getattr(ax, f"set_{name}lim")(centre[k] - half, centre[k] + half)
        getattr(ax, f"set_{name}label")(f"{name} ({robot.units})")
    if d == 2:
        ax.set_aspect("equal")
    ax.set_title(f"{robot.name}  q = [" + ", ".join(f"{v:.3g}" for v in q) + "]", fontsize=9)
    return ax


def qplot(t: Sequence[float], q: np.ndarray, ax=None, names: Sequence[str] | None = None):
    """Joint trajectories q(t) (M, N) against time; returns the axes."""
    q = np.asarray(q, dtype=float).reshape(len(t), -1)
    if ax is None:
        ax = _figure((6.0, 3.5)).add_subplot()
    for j in range(q.shape[1]):
        ax.plot(t, q[:, j], label=names[j] if names else f"q{j + 1}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("q")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=min(4, q.shape[1]))
    return ax


def save(ax, path: str, dpi: int = 100) -> None:
    """Write the figure holding `ax` as a PNG (or any format matplotlib knows by suffix)."""
    ax.figure.savefig(path, dpi=dpi, bbox_inches="tight")


__all__ = ["plot", "qplot", "skeleton", "save"]
