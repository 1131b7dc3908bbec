"""Joint configurations drawn at random within a model's joint limits.

One sampler for every layer: the IK derivation tests signs on these points, the checks
and the benchmarks evaluate generated code on them. Seeds make every draw repeatable.
"""

from __future__ import annotations

import math

import numpy as np

from .values import Robot

DEGENERATE = (0.0, math.pi / 2, -math.pi / 2, math.pi)  # angles of singular and aligned poses


def rng_of(seed: int | np.random.Generator) -> np.random.Generator:
    """A generator from a seed (or the generator itself, to continue a sequence)."""
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def uniform(robot: Robot, count: int, seed: int | np.random.Generator = 1) -> np.ndarray:
    """`count` configurations (count, N), uniform within `robot.joint_limits()`."""
    lim = np.array(robot.joint_limits(), dtype=float)
    return rng_of(seed).uniform(lim[:, 0], lim[:, 1], size=(count, robot.n))


def with_degenerate(robot: Robot, count: int, seed: int = 5,
                    fraction: float = 0.2) -> np.ndarray:
    """Uniform configurations with a `fraction` of the revolute joints set to 0, ±π/2 or
    π, to hit singular and aligned configurations."""
    rng = rng_of(seed)
    Q = uniform(robot, count, rng)
    revolute = np.array([c == "R" for c in robot.structure])
    mask = (rng.random(Q.shape) < fraction) & revolute
    Q[mask] = rng.choice(DEGENERATE, size=int(mask.sum()))
    return Q


def with_named(robot: Robot, count: int = 1000, seed: int = 1) -> np.ndarray:
    """`count` uniform configurations, then every named one of the model."""
    Q = uniform(robot, count, seed)
    named = [robot.config_values(c) for c in robot.configs]
    return np.vstack([Q] + ([np.array(named, dtype=float)] if named else []))
