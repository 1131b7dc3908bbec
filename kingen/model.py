"""The kinematic model: small value classes for elementary transforms, DH links and robots.

Conventions (as in Corke, *Robotics, Vision and Control*):

- An ETS is read left to right, base to tool; `Tx Ty Tz` translate, `Rx Ry Rz` rotate.
- Standard DH link: ``A = Rz(θ) Tz(d) Tx(a) Rx(α)``; modified (Craig):
  ``A = Rx(α) Tx(a) Rz(θ) Tz(d)`` where `a`, `α` are a_{j-1}, α_{j-1}.
- Joint value ``v = (-q if flip else q) + offset``; revolute: θ = v, prismatic: d = v.
- ``T = base · A_1 ⋯ A_N · tool``. Planar models live in SE(2) (3x3 poses).

Every constant is a sympy expression (exact where the model file was exact); named
constants are `Symbol`s whose values are in `Robot.parameters`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import sympy as sp

KINDS = ("Tx", "Ty", "Tz", "Rx", "Ry", "Rz")
PLANAR_KINDS = ("Tx", "Ty", "Rz")


def joint_symbol(j: int) -> sp.Symbol:
    """The symbol of joint `j` (0-based) is ``q{j+1}``, as in the reference notation."""
    return sp.Symbol(f"q{j + 1}", real=True)


def _fmt(value: sp.Expr) -> str:
    """Print a constant the way the reference notation does: angles stay exact."""
    return sp.sstr(value, full_prec=False)


@dataclass(frozen=True)
class ET:
    """One elementary transform: `kind` in KINDS, a constant `value` or a joint."""

    kind: str
    value: sp.Expr = sp.S.Zero
    joint: int | None = None  # 0-based joint index, None for a constant
    flip: bool = False

    @property
    def is_joint(self) -> bool:
        return self.joint is not None

    @property
    def is_rotation(self) -> bool:
        return self.kind[0] == "R"

    @property
    def axis(self) -> str:
        return self.kind[1]

    def argument(self) -> sp.Expr:
        """The transform's argument: the joint symbol (negated if flipped) or the constant."""
        if self.joint is None:
            return self.value
        q = joint_symbol(self.joint)
        return -q if self.flip else q

    def __str__(self) -> str:
        if self.joint is not None:
            return f"{self.kind}({'-' if self.flip else ''}q{self.joint + 1})"
        return f"{self.kind}({_fmt(self.value)})"


@dataclass(frozen=True)
class ETS:
    """An elementary transform sequence; `planar` chains use only Tx, Ty, Rz."""

    ets: tuple[ET, ...]
    planar: bool = False

    @property
    def n(self) -> int:
        return sum(1 for e in self.ets if e.is_joint)

    @property
    def structure(self) -> str:
        return "".join("R" if e.is_rotation else "P" for e in self.ets if e.is_joint)

    def __add__(self, other: ETS) -> ETS:
        return ETS(self.ets + other.ets, self.planar)

    def __iter__(self):
        return iter(self.ets)

    def __len__(self) -> int:
        return len(self.ets)

    def __str__(self) -> str:
        return " ".join(str(e) for e in self.ets)


@dataclass(frozen=True)
class DHLink:
    """One DH link; `sigma` is 'R' (θ is the joint) or 'P' (d is the joint)."""

    theta: sp.Expr = sp.S.Zero
    d: sp.Expr = sp.S.Zero
    a: sp.Expr = sp.S.Zero
    alpha: sp.Expr = sp.S.Zero
    sigma: str = "R"
    offset: sp.Expr = sp.S.Zero
    flip: bool = False
    qlim: tuple[float, float] | None = None

    @property
    def is_revolute(self) -> bool:
        return self.sigma == "R"

    def ets(self, j: int, convention: str) -> tuple[ET, ...]:
        """This link as elementary transforms; joint offsets become constant factors."""
        jr = ET("Rz", joint=j, flip=self.flip) if self.is_revolute else ET("Rz", self.theta)
        jt = ET("Tz", joint=j, flip=self.flip) if not self.is_revolute else ET("Tz", self.d)
        off = ET("Rz" if self.is_revolute else "Tz", self.offset)
        rz = (off, jr) if self.is_revolute else (jr,)
        tz = (off, jt) if not self.is_revolute else (jt,)
        if convention == "standard":
            seq = (*rz, *tz, ET("Tx", self.a), ET("Rx", self.alpha))
        else:
            seq = (ET("Rx", self.alpha), ET("Tx", self.a), *rz, *tz)
        return tuple(e for e in seq if e.is_joint or not e.value.is_zero)


@dataclass
class Robot:
    """A serial arm: metadata, its kinematic chain, base, tool, limits and named poses."""

    name: str
    chain: ETS  # the links only, base and tool excluded
    base: ETS
    tool: ETS
    convention: str = "ets"  # "ets", "standard" or "modified"
    links: tuple[DHLink, ...] = ()
    parameters: dict[sp.Symbol, sp.Expr] = field(default_factory=dict)
    qlim: tuple[tuple[float, float], ...] = ()
    configs: dict[str, tuple[sp.Expr, ...]] = field(default_factory=dict)
    manufacturer: str = ""
    description: str = ""
    units: str = "m"
    source: str = ""
    path: str = ""
    sha256: str = ""

    @property
    def planar(self) -> bool:
        return self.chain.planar

    @property
    def n(self) -> int:
        return self.chain.n

    @property
    def structure(self) -> str:
        return self.chain.structure

    @property
    def pose_shape(self) -> tuple[int, int]:
        return (3, 3) if self.planar else (4, 4)

    def full_chain(self) -> ETS:
        """base · links · tool as one ETS."""
        return self.base + self.chain + self.tool

    def numeric(self, value: sp.Expr) -> float:
        """A constant's value as a float, named constants substituted."""
        return float(sp.sympify(value).xreplace(self.parameters).evalf(30))

    def config_values(self, name: str) -> list[float]:
        return [self.numeric(v) for v in self.configs[name]]

    def joint_limits(self) -> list[tuple[float, float]]:
        """Limits per joint; defaults are (-π, π] for revolute and [-1, 1] for prismatic."""
        if self.qlim:
            return list(self.qlim)
        return [(-math.pi, math.pi) if c == "R" else (-1.0, 1.0) for c in self.structure]

    # Symbolic derivations live in kingen.symbolic; these are the notebook entry points.
    def fkine_sym(self, symbolic: bool = False) -> sp.Matrix:
        """Closed-form pose T(q); `symbolic=True` keeps named constants as symbols."""
        from .symbolic import fkine_sym

        return fkine_sym(self, symbolic=symbolic)

    def jacob0_sym(self, symbolic: bool = False) -> sp.Matrix:
        """World-frame Jacobian J(q) (6xN, rows vx vy vz wx wy wz; planar 3xN), base and
        tool included."""
        from .jacobian import jacob0_sym

        return jacob0_sym(self, symbolic=symbolic)

    def ikine_sym(self):
        """The closed-form IK as ordered solution steps (`kingen.ikine.Solution`):
        ``.steps``, ``.describe()``, ``.latex()``; raises IKError outside its classes."""
        from .ikine import solve_for

        return solve_for(self)

    def describe(self) -> str:
        from .show import describe

        return describe(self)
