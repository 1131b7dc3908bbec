"""The DH factorisation, checked: ``ETS(q) = base · A_1 ⋯ A_N · tool`` against the numpy
reference at random q and random values of the named constants."""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ..kinematics import factor as _factor
from ..kinematics.factor import Factorisation
from ..model.errors import ModelError
from ..model.values import ETS, Robot
from . import reference

CHECK_TOL = 1e-9  # relative tolerance of the check at random points


def check_factorisation(f: Factorisation, samples: int = 6) -> None:
    """Compare the factorisation with its ETS at `samples` random q and constants (each
    constant ±U(0.2, 1.8)); both sides through `reference.fkine` (the DH side from the
    closed-form DH matrices, not via `DHLink.ets`). Raises `ModelError` if they differ."""
    src = f.source
    syms = set().union(*[sp.sympify(e.value).free_symbols for e in src if not e.is_joint])
    extra = f.symbols() - syms
    if extra:
        names = ", ".join(sorted(s.name for s in extra))
        raise ModelError(f"internal error: the factorisation uses unknown names {names}")
    rng = np.random.default_rng(4242)
    env = {s: rng.uniform(0.2, 1.8, samples) * rng.choice([-1.0, 1.0], samples)
           for s in sorted(syms, key=lambda s: s.name)}
    Q = rng.uniform(-math.pi, math.pi, (samples, src.n))
    with np.errstate(all="ignore"):
        a = reference.fkine(Robot("source", ETS(src.ets, src.planar), ETS((), src.planar),
                                  ETS((), src.planar)), Q, env)
        b = reference.fkine(f.to_robot(), Q, env)
    err = float(np.max(np.abs(a - b)))
    scale = 1.0 + float(np.max(np.abs(a)))
    if not err <= CHECK_TOL * scale:
        raise ModelError(f"internal error: the DH factorisation of {src} failed its numerical "
                         f"check (max error {err:.2e}); please report this ETS")


def factor(ets: ETS | str | Robot, convention: str = "standard") -> Factorisation:
    """`kingen.kinematics.factor.factor`, checked numerically before it is returned."""
    f = _factor.factor(ets, convention)
    check_factorisation(f)
    return f


def convert(robot: Robot, convention: str = "standard") -> Factorisation:
    """`kingen.kinematics.factor.convert` (a robot as DH in `convention`), checked."""
    f = _factor.convert(robot, convention)
    check_factorisation(f)
    return f
