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

import functools
import hashlib
import math
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from . import frames

MAX_JOINTS = 16  # generation time grows steeply with the joint count (16: ~30 s)
KINDS = ("Tx", "Ty", "Tz", "Rx", "Ry", "Rz")
PLANAR_KINDS = ("Tx", "Ty", "Rz")


def joint_symbol(j: int) -> sp.Symbol:
    """The symbol of joint `j` (0-based) is ``q{j+1}``, as in the reference notation."""
    return sp.Symbol(f"q{j + 1}", real=True)


_SYMBOL_KINDS = (sp.Symbol("x").assumptions0, sp.Symbol("x", real=True).assumptions0)


@functools.lru_cache(maxsize=4096)
def _is_zero(value: sp.Expr) -> bool:
    """value.is_zero, cached: sympy's assumptions cost ~0.5 ms on a sum of names and
    ~2 ms on a product with surds. A value of plain or real names that is clearly
    non-zero at one real point of them is not identically zero, so sympy could only
    answer False or None there: that evaluation (~0.1 ms) answers first."""
    names = value.free_symbols
    if names and all(s.assumptions0 in _SYMBOL_KINDS for s in names):
        point = {s: sp.Float(0.7316 + 0.1713 * i, 30)
                 for i, s in enumerate(sorted(names, key=str))}
        try:
            z = complex(value.evalf(30, subs=point))
        except (TypeError, ValueError, ArithmeticError):
            z = complex(0.0)
        if math.isfinite(z.real) and math.isfinite(z.imag) and abs(z) > 1e-6:
            return False
    return bool(value.is_zero)


@functools.lru_cache(maxsize=8192)
def _fmt(value: sp.Expr) -> str:
    """Print a constant the way the reference notation does: angles stay exact (cached:
    sympy's printer costs ~0.1 ms a value, and an ETS is printed per model written)."""
    return sp.sstr(value, full_prec=False)


@dataclass(frozen=True)
class ET:
    """One elementary transform: `kind` in KINDS, a constant `value` or a joint."""

    kind: str
    value: sp.Expr = sp.S.Zero
    joint: int | None = None  # 0-based joint index, None for a constant
    flip: bool = False
    # the constant as the model file wrote it, when that was one decimal number
    # (``-1.5708``): its digits say how precisely it was written (`kingen.model.snap`)
    written: str | None = field(default=None, compare=False, repr=False)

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

    def matrix(self) -> sp.Matrix:
        """The 4x4 homogeneous matrix of this transform, in its argument (sympy)."""
        v = self.argument()
        m = sp.eye(4)
        i = "xyz".index(self.axis)
        if not self.is_rotation:
            m[i, 3] = v
            return m
        j, k = (i + 1) % 3, (i + 2) % 3
        m[j, j], m[j, k], m[k, j], m[k, k] = sp.cos(v), -sp.sin(v), sp.sin(v), sp.cos(v)
        return m

    def __str__(self) -> str:
        if self.joint is not None:
            return f"{self.kind}({'-' if self.flip else ''}q{self.joint + 1})"
        return f"{self.kind}({_fmt(self.value)})"

    def __repr__(self) -> str:
        return f"ET({self})"


@dataclass(frozen=True)
class ETS:
    """An elementary transform sequence; `planar` chains use only Tx, Ty, Rz."""

    ets: tuple[ET, ...]
    planar: bool = False

    @functools.cached_property
    def n(self) -> int:  # cached: asked per sample by the checks
        return sum(1 for e in self.ets if e.is_joint)

    @functools.cached_property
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

    def __repr__(self) -> str:
        return f"ETS({str(self)!r}{', planar' if self.planar else ''})"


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
    # (field, text) of the fields the model file wrote as one decimal number, as written
    written: tuple[tuple[str, str], ...] = field(default=(), compare=False, repr=False)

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
        return tuple(e for e in seq if e.is_joint or not _is_zero(e.value))


@dataclass(frozen=True)
class Snap:
    """One value read as exact: `where` it was, the `literal` written and the `exact`
    value used (e.g. ``1.57079632679`` → ``pi/2``)."""

    where: str
    literal: str
    exact: str

    def __str__(self) -> str:
        return f"{self.where}: {self.literal} -> {self.exact}"


@dataclass(frozen=True)
class UrdfSource:
    """Where a model imported from a URDF came from: the file's name and SHA-256, the
    chain's base and tip links and its joint names (in order). `chain` holds the parsed
    URDF joints (`kingen.model.urdf.UrdfJoint`) when the URDF itself was read, for the
    independent URDF check; `snap` says whether angles were read as exact."""

    file: str
    sha256: str
    base: str
    tip: str
    joints: tuple[str, ...]
    chain: tuple = ()
    snap: bool = True

    @property
    def arguments(self) -> str:
        """The command-line arguments that select this chain."""
        return f"{self.file} --base {self.base} --tip {self.tip}" + (
            "" if self.snap else " --no-snap")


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
    # joint limits, one entry per joint ((lower, upper), or None: unlimited); () when the
    # model gives none. The sampling ranges of unlimited joints are `joint_limits()`.
    qlim: tuple[tuple[float, float] | None, ...] = ()
    configs: dict[str, tuple[sp.Expr, ...]] = field(default_factory=dict)
    manufacturer: str = ""
    description: str = ""
    units: str = "m"
    source: str = ""
    path: str = ""
    sha256: str = ""
    urdf: UrdfSource | None = None  # set for a chain read from (or imported from) a URDF
    snaps: tuple[Snap, ...] = ()  # values read as exact multiples of pi/12 (or 0, ±1)
    # 7-joint arms: the joint (0-based) the free-joint IK locks, as a 1-tuple; 8-joint arms:
    # the two it locks (ascending); None: the default choice
    free_joint: tuple[int, ...] | None = None

    @property
    def planar(self) -> bool:
        return self.chain.planar

    @property
    def n(self) -> int:
        return self.chain.n

    @property
    def q(self) -> tuple[sp.Symbol, ...]:
        """The joint symbols q1 … qN (real), as kingen's expressions use them: e.g.
        ``T.subs(dict(zip(robot.q, values)))``."""
        return tuple(joint_symbol(j) for j in range(self.n))

    @property
    def structure(self) -> str:
        return self.chain.structure

    @property
    def pose_shape(self) -> tuple[int, int]:
        return (3, 3) if self.planar else (4, 4)

    def fingerprint(self) -> str:
        """A digest of everything the maths depends on (chain, base, tool, DH links,
        parameters, limits): equal for equal models, whatever their name or file."""
        content = repr((self.convention, self.planar, str(self.full_chain()), self.links,
                        sorted((str(k), sp.srepr(v)) for k, v in self.parameters.items()),
                        self.joint_limits())
                       + (() if self.free_joint is None else (("free", self._free_key()),)))
        return hashlib.sha256(content.encode()).hexdigest()

    def _free_key(self) -> int | tuple[int, ...]:
        # one free joint as the int it was before pairs existed: fingerprints unchanged
        free = self.free_joint
        if isinstance(free, int):  # set by hand as before (the IK reads it as (free,))
            return free
        return free[0] if len(free) == 1 else tuple(free)

    def full_chain(self) -> ETS:
        """base · links · tool as one ETS."""
        return self.base + self.chain + self.tool

    def numeric(self, value: sp.Expr) -> float:
        """A constant's value as a float, named constants substituted."""
        return float(sp.sympify(value).xreplace(self.parameters).evalf(30))

    def config_values(self, name: str) -> list[float]:
        return [self.numeric(v) for v in self.configs[name]]

    def limits(self) -> list[tuple[float, float] | None]:
        """The model's joint limits per joint; None for an unlimited joint."""
        return list(self.qlim) if self.qlim else [None] * self.n

    def joint_limits(self) -> list[tuple[float, float]]:
        """Sampling ranges per joint: the limits, or for an unlimited joint (-π, π] if
        revolute and [-1, 1] if prismatic."""
        return [lim if lim is not None else (-math.pi, math.pi) if c == "R" else (-1.0, 1.0)
                for lim, c in zip(self.limits(), self.structure, strict=True)]

    def fkine_all(self, q=None) -> np.ndarray | list[sp.Matrix]:
        """The frames along the chain: the base, for each joint the frame just before its
        motion (its axis is the joint's x, y or z axis), and the tool. At `q` (N,) an
        (N + 2, 4, 4) numpy array, for `q` (M, N) an (M, N + 2, 4, 4) one (3x3 poses for
        planar models); with no `q`, sympy matrices in the joint symbols `robot.q`, named
        constants substituted (plain products: `kingen.fkine_all` gives them factored)."""
        chain = self.full_chain()
        if q is None:
            size = [0, 1, 3] if self.planar else [0, 1, 2, 3]
            t, out = sp.eye(4), []
            for k, e in enumerate(chain):
                if k == len(self.base):
                    out.append(t)
                if e.is_joint:
                    out.append(t)
                t = t * e.matrix().xreplace(self.parameters)
            if len(chain) == len(self.base):
                out.append(t)
            out.append(t)
            return [m.extract(size, size) for m in out]
        Q = np.asarray(q, dtype=float)
        if Q.shape[-1:] != (self.n,) or Q.ndim > 2:
            raise ValueError(f"expected q of shape ({self.n},) or (M, {self.n}), got "
                             f"{Q.shape}")
        consts: dict[sp.Expr, float] = {}

        def constant(v: sp.Expr) -> float:
            if v not in consts:
                consts[v] = self.numeric(v)
            return consts[v]
        F = frames.chain_frames(chain.ets, len(self.base), np.atleast_2d(Q), constant,
                                self.planar)
        return F[0] if Q.ndim == 1 else F

    def __repr__(self) -> str:
        kind = "ETS" if self.convention == "ets" else f"{self.convention} DH"
        return (f"Robot({self.name!r}, {self.structure}, {kind}, {self.n} joints"
                f"{', planar' if self.planar else ''})")

    def table_rows(self) -> tuple[list[str], list[list[str]]]:
        """(header, rows) of the model's table: its DH links, or its ETS elements."""
        if self.convention == "ets":
            return (["k", "transform", "joint"],
                    [[str(k + 1), str(e), f"q{e.joint + 1}" if e.is_joint else ""]
                     for k, e in enumerate(self.chain)])
        rows = []
        for j, lk in enumerate(self.links):
            q = f"{'-' if lk.flip else ''}q{j + 1}"
            rows.append([str(j + 1), q if lk.is_revolute else _fmt(lk.theta),
                         _fmt(lk.d) if lk.is_revolute else q, _fmt(lk.a), _fmt(lk.alpha),
                         _fmt(lk.offset), lk.sigma])
        return ["j", "theta", "d", "a", "alpha", "offset", "type"], rows

    def _repr_html_(self) -> str:
        """The model's table as HTML (Jupyter shows it)."""
        esc = {"&": "&amp;", "<": "&lt;", ">": "&gt;"}

        def cell(text: str, tag: str = "td") -> str:
            return f"<{tag}>" + "".join(esc.get(c, c) for c in text) + f"</{tag}>"

        head, rows = self.table_rows()
        kind = "ETS" if self.convention == "ets" else f"{self.convention} DH"
        out = [f"<p><b>{cell(self.name, 'span')}</b>: {cell(self.structure, 'span')}, "
               f"{kind}, {self.n} joints</p>", "<table>",
               "<tr>" + "".join(cell(h, "th") for h in head) + "</tr>"]
        out += ["<tr>" + "".join(cell(c) for c in r) + "</tr>" for r in rows]
        out.append("</table>")
        extra = [f"base: {_pose(self.base)}", f"tool: {_pose(self.tool)}"]
        out.append("<p>" + "; ".join(cell(x, "span") for x in extra) + "</p>")
        return "\n".join(out)

    def _repr_latex_(self) -> str:
        """The model's table as a LaTeX array (symbols typeset by sympy)."""
        head, rows = self.table_rows()
        if self.convention == "ets":
            body = [[r[0], f"\\mathrm{{{e.kind}}}({sp.latex(e.argument())})",
                     sp.latex(joint_symbol(e.joint)) if e.is_joint else ""]
                    for r, e in zip(rows, self.chain, strict=True)]
        else:
            body = [[r[0]] + [sp.latex(sp.sympify(c)) if c not in ("R", "P") else c
                              for c in r[1:]] for r in rows]
        cols = "c" * len(head)
        lines = [" & ".join(f"\\mathrm{{{h}}}" for h in head)]
        lines += [" & ".join(r) for r in body]
        return f"$$\\begin{{array}}{{{cols}}}" + " \\\\ ".join(lines) + "\\end{array}$$"

    def describe(self) -> str:
        """The model as its DH table or ETS string, with structure, base, tool and poses
        (what `kingen show` prints)."""
        kind = "planar (SE(2), 3x3 poses)" if self.planar else "spatial (SE(3), 4x4 poses)"
        lines = [f"{self.name}: {self.description}".rstrip(": ")]
        if self.manufacturer:
            lines.append(f"manufacturer: {self.manufacturer}")
        lines += [f"structure:    {self.structure} ({self.n} joints, {kind})",
                  f"model:        {'ETS' if self.convention == 'ets' else self.convention + ' DH'}"]
        if self.convention == "ets":
            lines.append(f"ets:          {self.chain}")
        else:
            head, rows = self.table_rows()
            widths = [max(len(r[i]) for r in [head] + rows) for i in range(len(head))]
            for r in [head] + rows:
                lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))
            lines.append(f"as ETS:       {self.chain}")
        if self.urdf is not None:
            lines.append(f"urdf:         {self.urdf.file}, link {self.urdf.base} to link "
                         f"{self.urdf.tip}; joints {', '.join(self.urdf.joints)}")
        lines.append(f"base:         {_pose(self.base)}")
        lines.append(f"tool:         {_pose(self.tool)}")
        if self.parameters:
            lines.append("parameters:   " + ", ".join(f"{s} = {_fmt(v)}" for s, v in
                                                      self.parameters.items()))
        if self.qlim:
            lim = ", ".join("none" if q is None else f"[{q[0]:.4g}, {q[1]:.4g}]"
                            for q in self.qlim)
            lines.append(f"qlim:         {lim}")
        else:
            lim = ", ".join(f"[{lo:.4g}, {hi:.4g}]" for lo, hi in self.joint_limits())
            lines.append(f"qlim:         {lim} (defaults)")
        for name, values in self.configs.items():
            lines.append(f"config {name}:".ljust(14) + "(" + ", ".join(_fmt(v) for v in values)
                         + ")")
        return "\n".join(lines)


def _pose(ets: ETS) -> str:
    return str(ets) if len(ets) else "identity"
