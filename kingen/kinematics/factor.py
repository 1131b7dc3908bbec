"""ETS → Denavit-Hartenberg factorisation (the `kingen factor` command and `factor()`).

Conventions (Corke, *Robotics, Vision and Control*; `tests/data/kinematics-reference.md`):

- standard DH link ``A_j = Rz(θ_j) Tz(d_j) Tx(a_j) Rx(α_j)``; modified (Craig)
  ``A_j = Rx(α_{j-1}) Tx(a_{j-1}) Rz(θ_j) Tz(d_j)``; revolute θ_j = ±q_j + offset_j,
  prismatic d_j = ±q_j + offset_j (the sign is `DHLink.flip`, from ``Rz(-qj)`` in the ETS);
- the result satisfies ``ETS(q) = base · A_1(q_1) ⋯ A_N(q_N) · tool`` for every q and every
  value of the named constants; `factor` checks this numerically before it returns.

The method is a rewriting to a normal form, one "gap" (the constants between two joints)
at a time, left to right; every identity used is named in `RULES` and tested on its own
(tests/test_factor.py), and docs/factorisation.md derives them:

1. every joint is conjugated onto z: ``Rx(q) = Rz(90°)Rx(90°)·Rz(q)·Rx(-90°)Rz(-90°)``,
   ``Ry(q) = Rx(-90°)·Rz(q)·Rx(90°)`` (the same for Tx, Ty);
2. a gap's leading Rz factors commute with the joint before; after them, translations
   are pushed to the front through the rotations, ``R·T(v) = T(R v)·R``: the gap is
   ``Rz(lead)·T(p)·W`` with W a word of rotations, cos and sin exact where angles are;
3. W is written ``Rz(β) Rx(α) Rz(γ)`` (z-x-z Euler angles), *exactly* as sums
   ``±t_1 ± t_2 … + k·90°`` of the gap's own angles whenever such a form exists (always for
   multiples of 90°, and for twists and offsets by any angle that sit on x or z axes); a
   numeric estimate picks the candidate and an exact-rotation test at sample points
   confirms it.  Otherwise the angles are computed numerically (the geometric fallback:
   the common normal of the two joint axes), which needs numeric constant angles;
4. the translation is split along the DH directions, ``Rz(−β)·p = (a, −s sin α,
   d + s cos α)``; ``Rz(γ) Tz(s)`` commutes with the next joint and moves into the next gap,
   so constants merged into a joint rotation become its offset;
5. what cannot move into a link stays in the base (in front of joint 1) or the tool, as
   the ETS wrote it; modified DH regroups ``Tx(a) Rx(α) = Rx(α) Tx(a)``.

Where DH is free (docs/factorisation.md lists every choice): the θ offset is kept within
±90° with α > 0 at exactly ±90°; for parallel axes the common normal goes through the
previous origin (d = 0), an offset along y gives θ offset +90°; the last link absorbs the
tool's offset from its axis, then as much rotation as leaves the fewest tool elements.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction

import numpy as np
import sympy as sp

from ..model import writers
from ..model.errors import ModelError
from ..model.evaluate import constant, evaluate
from ..model.parse import parse_ets
from ..model.values import ET, ETS, DHLink, Robot
from ..model.writers import as_symbol

__all__ = ["Factorisation", "factor", "regroup", "convert", "RULES"]

CONVENTIONS = ("standard", "modified")
PI = sp.pi
_TWO_PI = 2 * math.pi

# Numerical tolerances. Angles closer than this (rad) to each other are "equal" when a
# numeric estimate is matched with an exact candidate; the candidate is then confirmed
# by an exact-rotation test at the same tolerance.
_ANGLE_TOL = 1e-10
_FLOAT_ZERO = 1e-13      # float coefficients this small are rounding noise of a zero
_PARALLEL_TOL = 1e-12    # |sin α| below this: parallel axes
_ILL_TOL = 1e-8          # |sin α| between the two: nearly parallel, ill-conditioned

# ------------------------------------------------------------------ rules, for tests/docs

#: The identities the factoriser uses, by name (docs/factorisation.md derives them; each
#: one, and the function that applies it, is checked on its own in tests/test_factor.py).
#: R_u is a rotation about axis u, T(v) a translation by the vector v, q a joint variable.
RULES: dict[str, str] = {
    "joint-x": "Rx(q) = Rz(90°) Rx(90°) · Rz(q) · Rx(-90°) Rz(-90°)  (Rz(90°) Rx(90°) maps z to x)",
    "joint-y": "Ry(q) = Rx(-90°) · Rz(q) · Rx(90°)  (Rx(-90°) maps z to y)",
    "prismatic-x": "Tx(q) = Rz(90°) Rx(90°) · Tz(q) · Rx(-90°) Rz(-90°)",
    "prismatic-y": "Ty(q) = Rx(-90°) · Tz(q) · Rx(90°)",
    "push": "R · T(v) = T(R v) · R; e.g. Rx(t) T(0, y, z) = T(0, y cos t - z sin t, "
            "y sin t + z cos t) Rx(t)",
    "commute-revolute": "Rz(t) and Tz(a) commute with Rz(q)",
    "commute-prismatic": "Rz(t) and every T(v) commute with Tz(q)",
    "merge": "R_u(a) R_u(b) = R_u(a + b); T_u(a) T_u(b) = T_u(a + b)",
    "zxz": "W = Rz(β) Rx(α) Rz(γ) with α = atan2(|(W13, W23)|, W33), β = atan2(W13, -W23), "
           "γ = atan2(W31, W32)",
    "zxz-flip": "Rz(β) Rx(α) Rz(γ) = Rz(β + 180°) Rx(-α) Rz(γ + 180°)",
    "zxz-parallel": "Rz(β) Rx(0) Rz(γ) = Rz(β + γ);  Rz(β) Rx(180°) Rz(γ) = Rz(β - γ) Rx(180°)",
    "dh-normal": "Rz(β) Tz(d) Tx(a) Rx(α) Rz(γ) Tz(s) = T(Rz(β) (a, -s sin α, d + s cos α)) "
                 "Rz(β) Rx(α) Rz(γ)",
    "dh-parallel": "Tx(x) Ty(y) Tz(z) Rz(φ) = Rz(β) Tx(a) · Rz(φ - β) Tz(z) with "
                   "(x, y) = a (cos β, sin β)",
    "end": "T(p) W = Rz(β) Tz(d) Tx(a) Rx(α) · T(Rx(-α) (Rz(-β) p - (a, 0, d))) Rx(-α) Rz(-β) W",
    "regroup": "Tx(a) Rx(α) = Rx(α) Tx(a), so base ∏[Rz Tz Tx Rx] tool = "
               "base [Rz Tz] ∏[Tx Rx Rz Tz] [Tx Rx] tool",
}


# ------------------------------------------------------------------ scalar helpers

def _nc(c):
    """Normalise a coefficient: Python int for exact integers, float for inexact numbers,
    otherwise the sympy expression (exact irrational number, or symbolic)."""
    if isinstance(c, bool):
        return int(c)
    if isinstance(c, int):
        return c
    if isinstance(c, float):
        r = round(c)
        # snap rounding noise to the integer: floats come from inexact input anyway
        return int(r) if abs(c - r) < _FLOAT_ZERO else c
    if isinstance(c, sp.Integer):
        return int(c)
    if isinstance(c, sp.Float):
        return _nc(float(c))
    if isinstance(c, sp.Basic):
        if c.is_number:
            return _nc(float(c)) if c.has(sp.Float) else c
        got = _NC_CACHE.get(c)
        if got is None:
            got = _NC_CACHE[c] = _constant_in_disguise(c)
        return got
    return c


_NC_CACHE: dict[sp.Basic, object] = {}


def _constant_in_disguise(c: sp.Expr):
    """A symbolic coefficient (from an oblique offset, e.g. cos(atan2(b, a))² + sin(…)²)
    that is a constant: recognised at three random points (the self-check in `factor`
    would catch a false positive); an exact rational where it is one."""
    if len(_NC_CACHE) > 20000:
        _NC_CACHE.clear()
    envs = _sample_env(c.free_symbols, 3, 11)
    with np.errstate(all="ignore"):
        v = [float(evaluate(c, env)) for env in envs]
    if all(math.isfinite(x) for x in v) and max(v) - min(v) < 1e-12 * (1 + abs(v[0])):
        if c.has(sp.Float):  # inexact anyway
            return _nc(v[0])
        r = Fraction(v[0]).limit_denominator(1000)
        if abs(float(r) - v[0]) < 1e-13:
            return int(r) if r.denominator == 1 else sp.Rational(r.numerator, r.denominator)
    return c  # exact: kept as it is


_ENV_CACHE: dict[tuple, list[dict]] = {}


def _sample_env(symbols: Iterable[sp.Symbol], count: int, seed: int = 20240607) -> list[dict]:
    """`count` deterministic random assignments of the symbols (values of either sign)."""
    syms = tuple(sorted(set(symbols), key=lambda s: s.name))
    key = (syms, count, seed)
    got = _ENV_CACHE.get(key)
    if got is None:
        rng = np.random.default_rng(seed)
        vals = rng.uniform(0.3, 1.7, (count, len(syms))) * rng.choice([-1.0, 1.0],
                                                                       (count, len(syms)))
        got = [dict(zip(syms, row.tolist(), strict=True)) for row in vals]
        if len(_ENV_CACHE) > 4096:
            _ENV_CACHE.clear()
        _ENV_CACHE[key] = got
    return got


def _is_zero(c) -> bool:
    """Exact zero test where possible; numeric for inexact or symbolic coefficients."""
    if isinstance(c, int):
        return c == 0
    if isinstance(c, float):
        return abs(c) < _FLOAT_ZERO
    if c == 0:
        return True
    if c.is_number:
        # exact irrational numbers (e.g. cos(7π/72)² + sin(7π/72)² − 1): a float estimate
        # settles the clear cases, 30 digits the rest
        if abs(float(evaluate(c, {}))) > 1e-9:
            return False
        return abs(complex(c.evalf(30))) < 1e-25
    got = _ZERO_CACHE.get(c)
    if got is None:
        if len(_ZERO_CACHE) > 20000:
            _ZERO_CACHE.clear()
        with np.errstate(all="ignore"):
            got = _ZERO_CACHE[c] = all(abs(evaluate(c, env)) < 1e-11
                                       for env in _sample_env(c.free_symbols, 2, 7))
    return got


_ZERO_CACHE: dict[sp.Basic, bool] = {}


def _sym(c) -> sp.Expr:
    if isinstance(c, int):
        return sp.Integer(c)
    if isinstance(c, float):
        return sp.Float(c)
    return c


def _nice(c) -> sp.Expr:
    """Clean an exact coefficient: exact numbers that evaluate to an integer become it."""
    if isinstance(c, sp.Basic) and c.is_number and not c.is_Rational and not c.has(sp.Float):
        f = float(evaluate(c, {}))
        if abs(f - round(f)) < 1e-9:
            v = complex(c.evalf(30))
            r = round(v.real)
            if abs(v - r) < 1e-25:
                return sp.Integer(r)
    return _sym(c)


# ------------------------------------------------------------------ linear forms

class _Lin:
    """Σ coefficient·monomial: one component of a translation, linear in the named
    constants (a monomial is any symbolic factor, 1 for the numeric part)."""

    __slots__ = ("t",)

    def __init__(self, t: dict | None = None):
        self.t = t if t is not None else {}

    @staticmethod
    def of(expr) -> _Lin:
        expr = sp.sympify(expr)
        if expr == 0:
            return _ZERO
        out: dict = {}
        for m, c in expr.as_coefficients_dict().items():
            c = _nc(c)
            if not _is_zero(c):
                out[m] = c
        return _Lin(out)

    def is_zero(self) -> bool:
        return not self.t

    def __add__(self, other: _Lin) -> _Lin:
        if not other.t:
            return self
        if not self.t:
            return other
        out = dict(self.t)
        for m, c in other.t.items():
            v = _nc(out.get(m, 0) + c)
            if _is_zero(v):
                out.pop(m, None)
            else:
                out[m] = v
        return _Lin(out)

    def __neg__(self) -> _Lin:
        return _Lin({m: _nc(-c) for m, c in self.t.items()})

    def __sub__(self, other: _Lin) -> _Lin:
        return self + (-other)

    def scale(self, c) -> _Lin:
        if isinstance(c, int):
            if c == 0:
                return _ZERO
            if c == 1:
                return self
            if c == -1:
                return -self
        out = {}
        for m, v in self.t.items():
            v = _nc(v * c)
            if not _is_zero(v):
                out[m] = v
        return _Lin(out)

    def expr(self) -> sp.Expr:
        return sp.Add(*[_nice(c) * m for m, c in self.t.items()])

    def symbols(self) -> set:
        out: set = set()
        for m, c in self.t.items():
            if isinstance(m, sp.Basic):
                out |= m.free_symbols
            if isinstance(c, sp.Basic):
                out |= c.free_symbols
        return out


_ZERO = _Lin()


def _comb(c1, x: _Lin, c2, y: _Lin) -> _Lin:
    return x.scale(c1) + y.scale(c2)


# ------------------------------------------------------------------ angles

class _Ang:
    """An angle ``r·π + f + s``: r an exact rational, f an inexact float (radians, from
    decimal input), s any other sympy part (symbolic, or an exact number such as 1 rad).

    Keeping the exact multiple of π apart makes sums, wrapping and the "is it a multiple of
    90°" test exact and cheap; sympy is only needed for s and for cos of odd angles."""

    __slots__ = ("r", "f", "s", "_key")

    def __init__(self, r: Fraction = Fraction(0), f: float = 0.0, s: sp.Expr = sp.S.Zero):
        self.r, self.f, self.s = r, f, s
        self._key = (r, f, s)

    @staticmethod
    def of(expr) -> _Ang:
        expr = sp.sympify(expr)
        r, f, rest = Fraction(0), 0.0, []
        for term in sp.Add.make_args(expr):
            if term == 0:
                continue
            if term is PI:
                r += 1
            elif term.is_Mul and len(term.args) == 2 and term.args[1] is PI \
                    and term.args[0].is_Number:
                c = term.args[0]
                if c.is_Rational:
                    r += Fraction(int(c.p), int(c.q))
                else:
                    f += float(c) * math.pi
            elif term.is_Float:
                f += float(term)
            else:
                rest.append(term)
        return _Ang(r, f, sp.Add(*rest)).wrap()

    def __add__(self, o: _Ang) -> _Ang:
        return _Ang(self.r + o.r, self.f + o.f, self.s + o.s if o.s != 0 else self.s)

    def __neg__(self) -> _Ang:
        return _Ang(-self.r, -self.f, -self.s)

    def __sub__(self, o: _Ang) -> _Ang:
        return self + (-o)

    def __eq__(self, o: object) -> bool:
        return isinstance(o, _Ang) and self._key == o._key

    def __hash__(self) -> int:
        return hash(self._key)

    def __repr__(self) -> str:
        return f"_Ang({self.expr()})"

    def is_zero(self) -> bool:
        return self.r == 0 and self.f == 0 and self.s == 0

    @property
    def symbolic(self) -> bool:
        return bool(self.s.free_symbols)

    def symbols(self) -> set:
        return self.s.free_symbols

    def quarter(self) -> int | None:
        """k in 0..3 if the angle is exactly k·90° (mod 360°)."""
        if self.f == 0 and self.s == 0 and (2 * self.r).denominator == 1:
            return int(2 * self.r) % 4
        return None

    def split(self) -> tuple[int, _Ang]:
        """angle = k·90° + rest, the exact multiples of 90° taken out."""
        if (2 * self.r).denominator == 1:
            return int(2 * self.r) % 4, _Ang(Fraction(0), self.f, self.s)
        return 0, self

    def wrap(self) -> _Ang:
        """Reduced to (−180°, 180°] (for a symbolic angle, its numeric parts)."""
        r = self.r
        if not -r.denominator < r.numerator <= r.denominator:  # (integer test: Fraction
            r = r - 2 * math.ceil((r - 1) / 2)                 # arithmetic is slow)
        f = self.f
        if f != 0:
            if self.s == 0:  # inexact anyway: fold the exact part into the float
                f, r = f + float(r) * math.pi, Fraction(0)
            f = math.remainder(f, _TWO_PI)
            if f <= -math.pi:
                f += _TWO_PI
            if abs(f) < 1e-14:
                f = 0.0
        return _Ang(r, f, self.s)

    def cs(self) -> tuple:
        """(cos, sin): ints for multiples of 90°, exact sympy numbers for other exact
        angles, floats for inexact ones, sympy functions for symbolic angles."""
        got = _CS_CACHE.get(self._key)
        if got is not None:
            return got
        k = self.quarter()
        if k is not None:
            out = _QCS[k]
        elif self.s == 0 and self.f == 0:
            x = sp.Rational(self.r.numerator, self.r.denominator) * PI
            # sympy knows closed forms for these denominators; for others (7π/72) its
            # search is slow and fruitless, so cos and sin stay unevaluated (still exact)
            ev = self.r.denominator in (3, 4, 5, 6, 8, 10, 12)
            out = (_nc(sp.cos(x, evaluate=ev)), _nc(sp.sin(x, evaluate=ev)))
        elif not self.s.free_symbols and (self.f != 0 or self.s.has(sp.Float)):
            v = self.value({})
            out = (_nc(math.cos(v)), _nc(math.sin(v)))
        elif self.s.free_symbols:
            # by the addition formula, term by term (see _term_cs)
            c, s = _Ang(self.r, self.f).cs()
            for term in sp.Add.make_args(self.s):
                tc, ts = _term_cs(term)
                c, s = _nc(c * tc - s * ts), _nc(s * tc + c * ts)
            out = (c, s)
        else:
            x = self.expr()
            out = (_nc(sp.cos(x)), _nc(sp.sin(x)))
        if len(_CS_CACHE) > 20000:
            _CS_CACHE.clear()
        _CS_CACHE[self._key] = out
        return out

    def value(self, env: dict) -> float:
        v = float(self.r) * math.pi + self.f
        if self.s != 0:
            v += constant(self.s) if not self.s.free_symbols else float(evaluate(self.s, env))
        return v

    def expr(self) -> sp.Expr:
        out = sp.Rational(self.r.numerator, self.r.denominator) * PI
        if self.f != 0:
            out += sp.Float(self.f)
        return out + self.s


def _term_cs(term: sp.Expr) -> tuple:
    """(cos, sin) of one symbolic term of an angle, as unevaluated atoms: expanding
    cos(atan2(y, x)) = x/√(x² + y²) makes later products explode, and sympy's own
    evaluation is slow; the atoms are exact, and zero tests are numeric anyway."""
    k, core = term.as_coeff_Mul()
    if k in (1, -1):
        c, s = sp.cos(core, evaluate=False), sp.sin(core, evaluate=False)
        return c, (s if k == 1 else -s)
    return sp.cos(term, evaluate=False), sp.sin(term, evaluate=False)


_QCS = ((1, 0), (0, 1), (-1, 0), (0, -1))
_CS_CACHE: dict[tuple, tuple] = {}
A0 = _Ang()
A90 = _Ang(Fraction(1, 2))
A180 = _Ang(Fraction(1))


# ------------------------------------------------------------------ words of elements
# An element is ("R", axis, _Ang), ("T", axis, _Lin) a translation along one axis, or
# ("V", (_Lin, _Lin, _Lin)) a translation vector (a carry between gaps).

_CONJ = {
    "z": (),
    "x": (("R", "z", A90), ("R", "x", A90)),
    "y": (("R", "x", -A90),),
}


def _inverse(word: Sequence[tuple]) -> list[tuple]:
    return [("R", e[1], -e[2]) for e in reversed(word)]


def _rotv(axis: str, cs: tuple, v: tuple) -> tuple:
    """R_axis(θ)·v for (cos θ, sin θ) = cs."""
    c, s = cs
    x, y, z = v
    if axis == "x":
        return (x, _comb(c, y, -s, z), _comb(s, y, c, z))
    if axis == "y":
        return (_comb(c, x, s, z), y, _comb(-s, x, c, z))
    return (_comb(c, x, -s, y), _comb(s, x, c, y), z)


def _axis_vec(axis: str, lin: _Lin) -> tuple:
    return tuple(lin if a == axis else _ZERO for a in "xyz")


def _vadd(u: tuple, v: tuple) -> tuple:
    return (u[0] + v[0], u[1] + v[1], u[2] + v[2])


def _push(word: Sequence[tuple]) -> tuple[tuple, list[tuple]]:
    """Rule push: the word equals T(p)·W with W the word's rotations, in order."""
    p = (_ZERO, _ZERO, _ZERO)
    rots: list[tuple] = []
    for e in reversed(word):  # suffix = T(p)·W;  R·T(p)·W = T(R p)·R·W
        if e[0] == "R":
            p = _rotv(e[1], e[2].cs(), p)
            rots.append(e)
        elif e[0] == "T":
            p = _vadd(_axis_vec(e[1], e[2]), p)
        else:
            p = _vadd(e[1], p)
    rots.reverse()
    return p, rots


def _simplify(word: Sequence[tuple]) -> list[tuple]:
    """Rule merge: merge neighbours on the same axis, drop identities."""
    out: list[tuple] = []
    for e in word:
        if e[0] == "V":
            for a, lin in zip("xyz", e[1], strict=True):
                _simplify_push(out, ("T", a, lin))
        else:
            _simplify_push(out, e)
    return out


def _simplify_push(out: list[tuple], e: tuple) -> None:
    if e[2].is_zero():
        return
    if out and out[-1][0] == e[0] and out[-1][1] == e[1]:
        last = out.pop()
        merged = (last[2] + e[2]).wrap() if e[0] == "R" else last[2] + e[2]
        if not merged.is_zero():
            out.append((e[0], e[1], merged))
        return
    out.append(e)


def _to_ets(word: Sequence[tuple], planar: bool) -> ETS:
    return ETS(tuple(ET(e[0] + e[1], e[2].expr()) for e in _simplify(word)), planar)


def _word_symbols(word: Iterable[tuple]) -> set:
    out: set = set()
    for e in word:
        if e[0] == "R" and e[2].s != 0:
            out |= e[2].symbols()
    return out


# ------------------------------------------------------------------ numeric rotations

def _rnp(axis: str, v: float) -> np.ndarray:
    c, s = math.cos(v), math.sin(v)
    if axis == "x":
        return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _word_matrix(word: Sequence[tuple], env: dict) -> np.ndarray:
    m = np.eye(3)
    for e in word:
        if e[0] == "R":
            m = m @ _rnp(e[1], e[2].value(env))
    return m


def _rotation_angle(word: Sequence[tuple], env: dict) -> float:
    m = _word_matrix(word, env)
    return math.acos(max(-1.0, min(1.0, (np.trace(m) - 1) / 2)))


# ------------------------------------------------------------------ exact z-x-z angles

_COMBOS: dict[int, np.ndarray] = {}
_MAX_GENERALS = 6


def _combos(k: int) -> np.ndarray:
    """All ε in {−1, 0, 1}^k, fewest non-zeros first (the simplest sums are tried first)."""
    got = _COMBOS.get(k)
    if got is None:
        rows = sorted(itertools.product((0, 1, -1), repeat=k),
                      key=lambda r: (sum(1 for x in r if x), [abs(x) * 2 - (x > 0) for x in r]))
        got = _COMBOS[k] = np.array(rows, dtype=float).reshape(len(rows), k)
    return got


class _Angles:
    """The general (not multiple-of-90°) angles t_i of a rotation word and their values at
    the sample points; the exact candidates for an Euler angle are ``Σ ±t_i + k·90°``."""

    def __init__(self, word: Sequence[tuple], envs: list[dict]):
        gens: list[_Ang] = []
        for e in word:
            _, rest = e[2].split()
            if not rest.is_zero() and rest not in gens and -rest not in gens:
                gens.append(rest)
        self.gens = gens
        self.ok = len(gens) <= _MAX_GENERALS
        if self.ok:
            self.vals = np.array([[g.value(env) for g in gens] for env in envs]).reshape(
                len(envs), len(gens))
            self.combos = _combos(len(gens))
            self.v0 = self.combos @ self.vals[0]

    def candidates(self, target: float, limit: int = 6) -> list[tuple[_Ang, np.ndarray]]:
        """Exact angles equal to `target` (mod 360°) at the first sample point."""
        if not self.ok:
            return []
        d = (target - self.v0) / (math.pi / 2)
        m = np.round(d)
        hits = np.nonzero(np.abs(d - m) * (math.pi / 2) < _ANGLE_TOL)[0]
        out = []
        for i in hits[:limit]:
            eps, k = self.combos[i], int(m[i]) % 4
            ang = _Ang(Fraction(k, 2))
            for x, g in zip(eps, self.gens, strict=True):
                if x > 0:
                    ang = ang + g
                elif x < 0:
                    ang = ang - g
            out.append((ang.wrap(), self.vals @ eps + k * math.pi / 2))
        return out


def _wrap_f(x):
    return np.remainder(np.asarray(x) + math.pi, _TWO_PI) - math.pi


@dataclass
class _ZXZ:
    """W = Rz(beta) Rx(alpha) Rz(gamma); for parallel axes (alpha 0 or 180°) only
    phi = beta + gamma (alpha 0) or beta − gamma (alpha 180°) is fixed."""

    parallel: bool
    beta: _Ang = A0
    alpha: _Ang = A0
    gamma: _Ang = A0
    phi: _Ang = A0
    numeric: bool = False


def _zxz(word: Sequence[tuple], where: str) -> _ZXZ:
    """Exact z-x-z Euler angles of a rotation word (rule zxz-flip picks the branch).

    Leading and trailing Rz factors are peeled off first (they add to β and γ exactly),
    so a symbolic carry such as Rz(atan2(L2, L1)) never reaches the recognition step."""
    w = list(word)
    lead = w.pop(0)[2] if w and w[0][1] == "z" else A0
    trail = w.pop()[2] if w and w[-1][1] == "z" else A0
    if not w:
        return _ZXZ(True, phi=(lead + trail).wrap())
    mid = _zxz_mid(w, where)
    if mid.parallel:
        phi = lead + mid.phi + trail if mid.alpha.is_zero() else lead + mid.phi - trail
        return replace(mid, phi=phi.wrap())
    beta, alpha, gamma = (lead + mid.beta).wrap(), mid.alpha, (mid.gamma + trail).wrap()
    # Rule zxz-flip: (β, α, γ) and (β+180°, −α, γ+180°) are the same rotation; keep
    # |β| ≤ 90°, and α > 0 when β = ±90° (the published Puma and leg results follow this).
    if beta.symbolic:  # a symbolic offset: prefer the form without a 180° shift
        flip = beta.split()[0] == 2
    else:
        cb = math.cos(beta.value({}))
        if abs(cb) > 1e-9:
            flip = cb < 0
        elif alpha.symbolic:  # α = ±A: prefer +A
            flip = alpha.s.could_extract_minus_sign()
        else:
            flip = math.sin(alpha.value({})) < 0
    if flip:
        beta, alpha, gamma = (beta + A180).wrap(), (-alpha).wrap(), (gamma + A180).wrap()
    return _ZXZ(False, beta=beta, alpha=alpha, gamma=gamma, numeric=mid.numeric)


def _zxz_mid(word: Sequence[tuple], where: str) -> _ZXZ:
    """z-x-z angles of a word, exact where they are sums of its angles, else numeric."""
    syms = _word_symbols(word)
    envs = _sample_env(syms, 3) if syms else [{}]
    mats = [_word_matrix(word, env) for env in envs]
    sin_a = [math.hypot(m[0, 2], m[1, 2]) for m in mats]
    par = [s < _PARALLEL_TOL for s in sin_a]

    def symbolic_fail(what: str) -> ModelError:
        return ModelError(f"{where}: {what} depends on the value of {_names(syms)} (element "
                          f"{_first_symbolic(word)}); give numeric angles")

    def no_sum_form() -> ModelError:
        return ModelError(f"{where}: the constant rotations (element {_first_symbolic(word)}) "
                          "give DH angles that are not sums of the given angles, so "
                          f"{_names(syms)} must be numbers")

    if any(par) != all(par):
        raise symbolic_fail("whether the joint axes are parallel")
    ang = _Angles(word, envs)
    if all(par):
        flipped = [m[2, 2] < 0 for m in mats]
        if any(flipped) != all(flipped):
            raise symbolic_fail("whether the joint axes point the same way")
        alpha = A180 if flipped[0] else A0
        phis = np.array([math.atan2(m[1, 0], m[0, 0]) for m in mats])
        for a, vals in ang.candidates(phis[0]):
            if np.all(np.abs(_wrap_f(vals - phis)) < _ANGLE_TOL):
                return _ZXZ(True, alpha=alpha, phi=a)
        if syms:
            raise no_sum_form()
        return _ZXZ(True, alpha=alpha, phi=_Ang(f=phis[0]).wrap(), numeric=True)

    if min(sin_a) < _ILL_TOL:
        raise ModelError(f"{where}: the joint axes are nearly but not exactly parallel "
                         f"(sin of the angle between them is {min(sin_a):.1e}); the DH "
                         "parameters would be ill-conditioned")
    m0 = mats[0]
    beta0 = math.atan2(m0[0, 2], -m0[1, 2])
    alpha0 = math.atan2(sin_a[0], m0[2, 2])
    found = None
    for b, vb in ang.candidates(beta0):
        for a, va in ang.candidates(alpha0):
            if _zfixed(mats, vb, va):
                found = (b, a, vb, va)
                break
        if found:
            break
    numeric = found is None
    if found is None:
        if syms:
            raise no_sum_form()
        found = (_Ang(f=beta0).wrap(), _Ang(f=alpha0).wrap(), np.array([beta0]),
                 np.array([alpha0]))
    beta, alpha, vb, va = found
    # γ from the remainder Rx(−α) Rz(−β) W = Rz(γ)
    rem = [_rnp("x", -a) @ _rnp("z", -b) @ m for m, b, a in zip(mats, vb, va, strict=True)]
    gams = np.array([math.atan2(r[1, 0], r[0, 0]) for r in rem])
    gamma = None
    if not numeric:
        for g, vals in ang.candidates(gams[0]):
            if np.all(np.abs(_wrap_f(vals - gams)) < _ANGLE_TOL):
                gamma = g
                break
    if gamma is None:
        if syms:
            raise no_sum_form()
        gamma, numeric = _Ang(f=gams[0]).wrap(), True
    return _ZXZ(False, beta=beta, alpha=alpha, gamma=gamma, numeric=numeric)


def _zfixed(mats, vb, va) -> bool:
    """Rx(−α) Rz(−β) W keeps z fixed at every sample point (so it is some Rz(γ))."""
    for m, b, a in zip(mats, vb, va, strict=True):
        r = _rnp("x", -a) @ _rnp("z", -b) @ m
        if abs(r[0, 2]) + abs(r[1, 2]) + abs(r[2, 0]) + abs(r[2, 1]) > 4 * _ANGLE_TOL:
            return False
    return True


def _names(syms: Iterable[sp.Symbol]) -> str:
    return ", ".join(sorted(s.name for s in syms))


def _first_symbolic(word: Sequence[tuple]) -> str:
    for e in word:
        if e[0] == "R" and e[2].symbolic:
            return f"R{e[1]}({e[2].expr()})"
    return "?"


# ------------------------------------------------------------------ gaps → DH parameters

@dataclass
class _Params:
    """One link's constants: beta (θ offset, or θ for prismatic), d (or the prismatic
    offset), a, alpha."""

    beta: _Ang
    d: _Lin
    a: _Lin
    alpha: _Ang


@dataclass
class _Gap:
    """The constants between two joints (or after the last one), rewritten as
    ``Rz(lead) · T(p) · W`` (rules commute-*, push): `lead` the Rz factors in front, which
    commute with the joint before and only shift its θ; p and W measured after them."""

    lead: _Ang
    p: tuple
    w: list[tuple]
    rest: list[tuple]  # the word after the lead, as written

    @staticmethod
    def of(word: Sequence[tuple]) -> _Gap:
        lead, rest = A0, []
        for k, e in enumerate(word):
            if e[0] == "R" and e[1] == "z":
                lead = lead + e[2]
            elif e[0] == "T" and e[1] == "z" or e[0] == "V" and e[1][0].is_zero() \
                    and e[1][1].is_zero():
                rest.append(e)  # along z: commutes with the Rz factors, stays in p
            else:
                rest += word[k:]
                break
        p, w = _push(rest)
        return _Gap(lead.wrap(), p, _simplify(w), rest)

    def word(self) -> list[tuple]:
        """The whole rotation word Rz(lead)·W."""
        return _simplify([("R", "z", self.lead)] + self.w)

    def frames(self) -> list[tuple[_Ang, _Lin, _Lin]]:
        """Candidate frames for the common normal, as (angle c, Rz(−c)·p_xy): the joint's
        own x (when the lead is numeric, so the rotation is cheap and exact), x after the
        lead (where the ETS wrote the translation) and x after W's first Rz."""
        px, py, _ = self.p
        out = []
        if not self.lead.symbolic and not self.lead.is_zero():
            c, s = self.lead.cs()
            out.append((A0, _comb(c, px, -s, py), _comb(s, px, c, py)))
        out.append((self.lead, px, py))
        for c2 in _leading(self.w, "z"):
            c, s = c2.cs()
            out.append(((self.lead + c2).wrap(), _comb(c, px, s, py), _comb(-s, px, c, py)))
        return out


def _gap(g: _Gap, next_prismatic: bool, where: str,
         notes: list[str]) -> tuple[_Params, list[tuple]]:
    """Split the constants between joints i and i+1 (in joint i's frame, ending in joint
    i+1's) into link i's parameters and a carry Rz(γ)·T(t) that commutes with joint i+1
    (t along z when it is revolute)."""
    zx = _zxz(g.word(), where)
    if zx.numeric:
        notes.append(f"{where}: rotation angles computed numerically (no exact sum form)")
    px, py, pz = g.p
    if not zx.parallel:
        # rule dh-normal: Rz(−β)·p = (a, −s·sin α, d + s·cos α), with p measured after
        # Rz(lead) so that Rz(−β) Rz(lead) = Rz(lead − β) stays exact
        cb, sb = (zx.beta - g.lead).wrap().cs()
        ca, sa = zx.alpha.cs()
        qx, qy = _comb(cb, px, sb, py), _comb(-sb, px, cb, py)
        if qy.is_zero():
            s = _ZERO
        else:
            if zx.alpha.symbolic:
                raise ModelError(f"{where}: the common normal of the joint axes depends on "
                                 f"whether sin({zx.alpha.expr()}) is zero; give a numeric "
                                 "angle")
            s = qy.scale(-sa if isinstance(sa, int) else _nc(-1 / sa))
        d = pz - s.scale(ca)
        return _Params(zx.beta, d, qx, zx.alpha), [("R", "z", zx.gamma),
                                                   ("V", (_ZERO, _ZERO, s))]

    # Parallel (or coincident) axes: the common normal is free along the axis; put it
    # through the previous origin (d = 0) and send the along-axis part to joint i+1.  Its
    # direction is that of the offset between the axes: along x or y of a candidate frame
    # when it is (rule dh-parallel with β a multiple of 90°), else oblique.
    push = (_ZERO, _ZERO, _ZERO)
    beta = a = None
    frames = g.frames()
    if px.is_zero() and py.is_zero():
        beta, a = A0, _ZERO
    for c, qx, qy in frames:
        if beta is None and qy.is_zero():
            beta, a = c, qx
        elif beta is None and qx.is_zero():
            beta, a = (c + A90).wrap(), qy
    if beta is None:
        # oblique: measured after the lead, where the ETS wrote the translation
        c, qx, qy = next(f for f in frames if f[0] == g.lead)
        if next_prismatic:
            # a prismatic joint's line may move: keep a = q_x, carry q_y past the joint
            beta, a, push = c, qx, (_ZERO, qy, _ZERO)
        else:
            b, a = _oblique(qx, qy)
            beta = (c + b).wrap()
            notes.append(f"{where}: the common normal is oblique, offset {b.expr()}")
    assert a is not None
    s = pz if zx.alpha.is_zero() else -pz
    gamma = (zx.phi - beta if zx.alpha.is_zero() else beta - zx.phi).wrap()
    # carry t = W⁻¹·(p − Rz(β)(a, 0, d)) = Rz(−γ) Rx(−α)·push + (0, 0, s)
    t = _rotv("z", (-gamma).cs(), _rotv("x", (-zx.alpha).cs(), push))
    t = (t[0], t[1], t[2] + s)
    return _Params(beta, _ZERO, a, zx.alpha), [("R", "z", gamma), ("V", t)]


def _ratio(px: _Lin, py: _Lin):
    """c with py = c·px (same monomials, proportional coefficients), else None."""
    if set(px.t) != set(py.t):
        return None
    c = None
    for m, v in px.t.items():
        w = py.t[m]
        r = sp.Rational(w, v) if isinstance(v, int) and isinstance(w, int) else _nc(w / v)
        if c is None:
            c = r
        elif not _is_zero(_nc(r - c)):
            return None
    return c


def _oblique(px: _Lin, py: _Lin) -> tuple[_Ang, _Lin]:
    """(β, a) with (px, py) = a·(cos β, sin β): for proportional components the direction
    is a constant, β = atan(c) and a = px·√(1 + c²) keeps its sign; otherwise
    β = atan2(py, px) and a = √(px² + py²)."""
    c = _ratio(px, py)
    if c is not None:
        c = _sym(c)
        return _Ang.of(sp.atan(c)), px.scale(_nc(sp.sqrt(1 + c ** 2)))
    ex, ey = px.expr(), py.expr()
    return _Ang.of(sp.atan2(ey, ex)), _Lin.of(sp.sqrt(ex ** 2 + ey ** 2))


def _leading(word: list[tuple], axis: str) -> list[_Ang]:
    w = _simplify(word)
    return [w[0][2]] if w and w[0][0] == "R" and w[0][1] == axis else []


def _complexity(word: Sequence[tuple]) -> int:
    """How awkward a word's values are: terms and non-integer coefficients."""
    n = 0
    for e in word:
        if e[0] == "T":
            n += sum(1 if isinstance(c, int) else 2 for c in e[2].t.values())
        elif e[2].quarter() is None:
            n += 1
    return n


def _end(g: _Gap, modified: bool, planar: bool) -> tuple[_Params, list]:
    """The last joint's link and the tool (rule end): Rz(lead)·T(p)·W = Rz(β) Tz(d)
    [Tx(a) Rx(α)] · tool.  The link takes the tool's offset from the joint axis as d and
    a where one link can carry it; then the θ offset and α give the fewest tool
    elements, the simplest tool values, the smallest tool rotation and the smallest
    |β| + |α|, in that order (ties: the first option).  When no link carries the whole
    offset, the ETS's own suffix, as written, competes too."""
    px, py, pz = g.p
    options: list[tuple[_Ang, _Ang, _Lin, _Lin, _Lin]] = []  # (β, b, a, qx, qy)
    for c, qx, qy in g.frames():
        if modified or (qx.is_zero() and qy.is_zero()):
            # the translation stays in the tool (modified) or there is none: any offset
            options += [(c, b, _ZERO, qx, qy) for b in (A0, A90, -A90, A180)]
        elif qy.is_zero():
            options += [(c, A0, qx, qx, qy), (c, A180, -qx, qx, qy)]
        elif qx.is_zero():
            options += [(c, A90, qy, qx, qy), (c, -A90, -qy, qx, qy)]
        else:
            # an oblique offset: a = sqrt(qx² + qy²) with an atan2 offset would move all of
            # it into the link; leaving one component in the tool is as short and exact
            options += [(c, A0, qx, qx, qy), (c, A90, qy, qx, qy)]
    syms = _word_symbols(g.w) | g.lead.symbols() | px.symbols() | py.symbols()
    env = _sample_env(syms, 1)[0]
    best = None
    for c, b, a, qx, qy in options:
        beta = (c + b).wrap()
        cb, sb = b.cs()
        # residual translation Rz(−b)·q − (a, 0, d), q = p in the frame of c
        r = (_comb(cb, qx, sb, qy) - a, _comb(-sb, qx, cb, qy), _ZERO)
        rot = _simplify([("R", "z", (g.lead - beta).wrap())] + g.w)
        alphas = [A0]
        if not modified and not planar:
            alphas += _leading(rot, "x")
        for alpha in alphas:
            tool = _simplify([("V", _rotv("x", (-alpha).cs(), r)), ("R", "x", -alpha)] + rot)
            params = _Params(beta, pz, a, alpha.wrap())
            cost = (len(tool), _complexity(tool), round(_rotation_angle(tool, env), 9),
                    round(abs(beta.value(env)) + abs(alpha.value(env)), 9))
            if best is None or cost < best[0]:
                best = (cost, params, tool)
    if not any(e[0] == "T" for e in best[2]):
        return best[1], best[2]
    # no link takes the whole offset: then the ETS's own suffix, kept as written (the link
    # takes only the lead, and a leading Rx as α), competes with the rewritten tools
    rest = _simplify(g.rest)
    verbatim = [(A0, rest)]
    if rest and rest[0][0] == "R" and rest[0][1] == "x" and not modified and not planar:
        verbatim.append((rest[0][2], rest[1:]))
    for alpha, tool in verbatim:
        if any(e[0] == "T" and e[1] == "z" for e in tool[:1]):
            continue  # a leading Tz belongs to d: covered by the options above
        params = _Params(g.lead, _ZERO, _ZERO, alpha)
        cost = (len(tool), _complexity(tool), round(_rotation_angle(tool, env), 9),
                round(abs(g.lead.value(env)) + abs(alpha.value(env)), 9))
        if cost < best[0]:
            best = (cost, params, tool)
    return best[1], best[2]


# ------------------------------------------------------------------ the factorisation

@dataclass(frozen=True)
class _Joint:
    index: int
    axis: str
    prismatic: bool
    flip: bool
    text: str


def _element(e: ET) -> tuple:
    if e.is_rotation:
        return ("R", e.axis, _Ang.of(e.value))
    return ("T", e.axis, _Lin.of(e.value))


_JOINT_NAME = re.compile(r"q\d+\Z")


def _segments(ets: ETS) -> tuple[list[list[tuple]], list[_Joint]]:
    joints: list[_Joint] = []
    words: list[list[tuple]] = [[]]
    for pos, e in enumerate(ets.ets):
        if e.is_joint:
            if e.joint != len(joints):
                raise ModelError(f"element {pos + 1} {e}: joints must be numbered q1, q2, … "
                                 "in order")
            if ets.planar and not e.is_rotation:
                raise ModelError(f"element {pos + 1} {e}: planar DH (all α = 0) has revolute "
                                 "joints only (a DH prismatic joint slides along z, out of the "
                                 "plane); factor the chain as a spatial ETS instead "
                                 "(`kingen factor --spatial`)")
            joints.append(_Joint(len(joints), e.axis, not e.is_rotation, e.flip, str(e)))
            words.append([])
        else:
            value = sp.sympify(e.value)
            if any(_JOINT_NAME.match(s.name) for s in value.free_symbols):
                raise ModelError(f"element {pos + 1} {e}: a joint variable must stand alone")
            words[-1].append(_element(e))
    if not joints:
        raise ModelError("the ETS has no joint variable: nothing to factor into DH links")
    return words, joints


def _commutes(e: tuple, prismatic: bool) -> bool:
    """Rules commute-*: Rz and Tz commute with Rz(q); Rz and every translation with Tz(q)."""
    if e[0] == "R":
        return e[1] == "z"
    if prismatic:
        return True
    if e[0] == "T":
        return e[1] == "z"
    return e[1][0].is_zero() and e[1][1].is_zero()


@dataclass
class _Core:
    """The convention-independent part of a factorisation: the base word, links 1..N−1,
    the last gap, notes."""

    joints: list[_Joint]
    base: list[tuple]
    params: list[_Params]
    last: _Gap
    notes: list[str]


_CORE_CACHE: dict[ETS, _Core] = {}


def _core(ets: ETS) -> _Core:
    got = _CORE_CACHE.get(ets)
    if got is not None:
        return got
    words, joints = _segments(ets)
    notes: list[str] = []
    conj = [_CONJ[j.axis] for j in joints]  # rules joint-*, prismatic-*
    head = words[0] + list(conj[0])
    i = len(head)
    while i and _commutes(head[i - 1], joints[0].prismatic):
        i -= 1
    base, carry = head[:i], head[i:]
    params: list[_Params] = []
    for k in range(len(joints) - 1):
        where = f"between {joints[k].text} and {joints[k + 1].text}"
        word = carry + _inverse(conj[k]) + words[k + 1] + list(conj[k + 1])
        prm, carry = _gap(_Gap.of(word), joints[k + 1].prismatic, where, notes)
        params.append(prm)
    core = _Core(joints, base, params, _Gap.of(carry + _inverse(conj[-1]) + words[-1]), notes)
    if len(_CORE_CACHE) > 256:
        _CORE_CACHE.clear()
    _CORE_CACHE[ets] = core
    return core


def _dhlink(j: _Joint, prm: _Params, a: _Lin, alpha: _Ang) -> DHLink:
    alpha_e = alpha.wrap().expr()
    if j.prismatic:
        return DHLink(theta=prm.beta.wrap().expr(), d=sp.S.Zero, a=a.expr(), alpha=alpha_e,
                      sigma="P", offset=prm.d.expr(), flip=j.flip)
    return DHLink(theta=sp.S.Zero, d=prm.d.expr(), a=a.expr(), alpha=alpha_e, sigma="R",
                  offset=prm.beta.wrap().expr(), flip=j.flip)


def factor(ets: ETS | str | Robot, convention: str = "standard") -> Factorisation:
    """Factorise `ets` into DH links, base and tool, exactly and symbolically.

    ``ets(q) = base · A_1 ⋯ A_N · tool`` with standard links ``Rz(θ) Tz(d) Tx(a) Rx(α)``
    or modified links ``Rx(α_{j-1}) Tx(a_{j-1}) Rz(θ) Tz(d)``; a planar ETS gives planar
    DH (α = d = 0).  A string is parsed as a spatial ETS with its names as real symbols;
    a `Robot` is `convert`-ed (an ETS robot factorised with its base and tool folded in).
    Raises `ModelError` naming the element when no factorisation exists for every value
    of the constants. `kingen.factor` (`kingen.verify.factor.factor`) also checks the
    result numerically against the numpy reference before it returns it.
    """
    if isinstance(ets, Robot):  # a loaded model: as `kingen factor MODEL.yaml` does
        return convert(ets, convention)
    if isinstance(ets, str):
        ets = parse_ets(ets, resolve=lambda name, col: sp.Symbol(name, real=True))
    if not isinstance(ets, ETS):
        raise TypeError(f"factor() takes an ETS, an ETS string or a Robot, not "
                        f"{type(ets).__name__}")
    if convention not in CONVENTIONS:
        raise ModelError(f"unknown DH convention {convention!r}: expected standard or modified")
    core = _core(ets)
    modified = convention == "modified"
    base = list(core.base)
    first_a, first_alpha = _ZERO, A0
    if modified:
        # rule regroup: trailing Rx/Tx of the base become Rx(α_0) Tx(a_0) of link 1
        i = len(base)
        while i and base[i - 1][0] in "RT" and base[i - 1][1] == "x":
            i -= 1
        for e in base[i:]:
            if e[0] == "R":
                first_alpha = first_alpha + e[2]
            else:
                first_a = first_a + e[2]
        base = base[:i]
    last, tool = _end(core.last, modified, ets.planar)
    params = core.params + [last]
    links = []
    for k, (j, prm) in enumerate(zip(core.joints, params, strict=True)):
        if not modified:
            a, alpha = prm.a, prm.alpha
        elif k == 0:
            a, alpha = first_a, first_alpha
        else:
            a, alpha = params[k - 1].a, params[k - 1].alpha
        links.append(_dhlink(j, prm, a, alpha))
    result = Factorisation(links=tuple(links), base=_to_ets(base, ets.planar),
                           tool=_to_ets(tool, ets.planar), convention=convention, source=ets,
                           notes=tuple(core.notes))
    return result


# ------------------------------------------------------------------ formatting

def _str(e) -> str:
    return sp.sstr(sp.sympify(e), full_prec=False).replace(" ", "")


def _ets_text(ets: ETS) -> str:
    return " ".join(f"{e.kind}({_str(e.value)})" for e in ets) if len(ets) else "identity"


def _deg_number(v: sp.Rational) -> str:
    """A rational number of degrees: an integer, else a decimal."""
    return str(v.p) if v.q == 1 else _fmt_float(float(v))


def _fmt_float(f: float) -> str:
    s = f"{f:.12g}"
    return "0" if s in ("-0", "0") else s


def _deg(theta) -> str:
    """An angle in the reference notation: degrees."""
    theta = sp.sympify(theta)
    if theta == 0:
        return "0"
    numeric, symbolic = sp.S.Zero, []
    for term in sp.Add.make_args(theta):
        if term.free_symbols:
            symbolic.append(term)
        else:
            numeric += term
    parts = []
    if numeric != 0:
        c = numeric.as_coefficient(PI)
        parts.append(_deg_number(c * 180) if c is not None and c.is_Rational else
                     _fmt_float(float(numeric) * 180 / math.pi))
    for term in symbolic:
        parts.append(_str(term * 180 / PI))
    out = parts[0]
    for part in parts[1:]:
        out += part if part.startswith("-") else "+" + part
    return out


def _signed(s: str) -> str:
    return s if s.startswith("-") else "+" + s


def _et_str(e: ET) -> str:
    if e.is_rotation:
        return f"{e.kind}({_signed(_deg(e.value))})"
    return f"{e.kind}({_str(e.value)})"


@dataclass(frozen=True)
class Factorisation:
    """A DH factorisation: ``source(q) = base · A_1(q_1) ⋯ A_N(q_N) · tool``.

    `links` are `DHLink`s (revolute: θ = ±q + offset; prismatic: d = ±q + offset) in
    `convention` ("standard" or "modified"); `base` and `tool` are constant ETSs, empty
    for the identity.  `notes` says where a choice needed care (numeric angles, oblique
    common normals).
    """

    links: tuple[DHLink, ...]
    base: ETS
    tool: ETS
    convention: str
    source: ETS
    notes: tuple[str, ...] = ()

    @property
    def planar(self) -> bool:
        return self.source.planar

    @property
    def n(self) -> int:
        return len(self.links)

    @property
    def structure(self) -> str:
        return "".join(lk.sigma for lk in self.links)

    def chain(self) -> ETS:
        """base · links · tool as one ETS (joint offsets as constant factors)."""
        links = tuple(e for j, lk in enumerate(self.links) for e in lk.ets(j, self.convention))
        return ETS(self.base.ets + links + self.tool.ets, self.planar)

    def symbols(self) -> set[sp.Symbol]:
        """The named constants the factorisation uses."""
        out: set = set()
        for lk in self.links:
            for v in (lk.theta, lk.d, lk.a, lk.alpha, lk.offset):
                out |= sp.sympify(v).free_symbols
        for e in self.base.ets + self.tool.ets:
            out |= sp.sympify(e.value).free_symbols
        return out

    def _link_str(self, j: int, lk: DHLink) -> str:
        q = f"{'-' if lk.flip else ''}q{j + 1}"
        if lk.is_revolute:
            theta = q + (_signed(_deg(lk.offset)) if lk.offset != 0 else "")
            d = _str(lk.d)
        else:
            theta = _deg(lk.theta)
            d = q + (_signed(_str(lk.offset)) if lk.offset != 0 else "")
        name = "DH" if self.convention == "standard" else "MDH"
        return f"{name}({theta}, {d}, {_str(lk.a)}, {_deg(lk.alpha)})"

    def __str__(self) -> str:
        """The reference notation: ``Rz(+90).DH(θ, d, a, α).…`` with angles in degrees;
        ``MDH(θ, d, a_{j-1}, α_{j-1})`` for modified links."""
        parts = [_et_str(e) for e in self.base]
        parts += [self._link_str(j, lk) for j, lk in enumerate(self.links)]
        parts += [_et_str(e) for e in self.tool]
        return ".".join(parts)

    def __repr__(self) -> str:
        return (f"Factorisation({self.convention} DH, {self.structure}, {self.n} links: "
                f"{self})")

    def _repr_html_(self) -> str:
        """The DH table (`table`) as preformatted HTML (Jupyter shows it)."""
        text = self.table().replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
        return f"<pre>{text}</pre>"

    def table(self) -> str:
        """The DH table (angles in radians, exact), with offsets, base and tool."""
        if self.convention == "standard":
            head = "standard DH: A_j = Rz(theta_j) Tz(d_j) Tx(a_j) Rx(alpha_j)"
            cols = ["j", "theta", "d", "a", "alpha", "offset", "type"]
        else:
            head = "modified DH: A_j = Rx(alpha_{j-1}) Tx(a_{j-1}) Rz(theta_j) Tz(d_j)"
            cols = ["j", "alpha_{j-1}", "a_{j-1}", "theta", "d", "offset", "type"]
        rows = []
        for j, lk in enumerate(self.links):
            q = f"{'-' if lk.flip else ''}q{j + 1}"
            theta = q if lk.is_revolute else _str(lk.theta)
            d = _str(lk.d) if lk.is_revolute else q
            a, alpha = _str(lk.a), _str(lk.alpha)
            vals = [theta, d, a, alpha] if self.convention == "standard" else [alpha, a,
                                                                                 theta, d]
            rows.append([str(j + 1), *vals, _str(lk.offset), lk.sigma])
        widths = [max(len(r[i]) for r in [cols] + rows) for i in range(len(cols))]
        lines = [head + "; T = base · A_1 ⋯ A_n · tool"]
        for r in [cols] + rows:
            lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(r, widths,
                                                                      strict=True)).rstrip())
        lines.append(f"base: {_ets_text(self.base)}")
        lines.append(f"tool: {_ets_text(self.tool)}")
        for note in self.notes:
            lines.append(f"note: {note}")
        return "\n".join(lines) + "\n"

    def regroup(self, convention: str) -> Factorisation:
        """The same chain in the other DH convention, by regrouping (rule regroup)."""
        links, base, tool = regroup(self.links, self.base, self.tool, self.convention,
                                    convention)
        return replace(self, links=links, base=base, tool=tool, convention=convention)

    def to_robot(self, name: str = "factored", parameters: dict | None = None,
                 **meta) -> Robot:
        """A kingen `Robot` for this factorisation (as `kingen.load` would build it)."""
        chain = ETS(tuple(e for j, lk in enumerate(self.links) for e in
                          lk.ets(j, self.convention)), self.planar)
        params = {as_symbol(k): sp.sympify(v) for k, v in (parameters or {}).items()}
        return Robot(name=name, chain=chain, base=self.base, tool=self.tool,
                     convention=self.convention, links=self.links, parameters=params, **meta)

    def to_yaml(self, name: str = "factored", parameters: dict | None = None,
                **meta) -> str:
        """A kingen DH model file (format 1) that `kingen.load_text` reads back; every
        named constant needs a value in `parameters` (see `kingen.model.writers.dh_yaml`)."""
        return writers.dh_yaml(self, name, parameters, **meta)

    def to_rtb(self, name: str = "robot", parameters: dict | None = None) -> str:
        """Python source that builds this robot as a roboticstoolbox-python `DHRobot`."""
        return writers.rtb_python(self, name, parameters)

# ------------------------------------------------------------------ regrouping

def regroup(links: Sequence[DHLink], base: ETS, tool: ETS, source: str,
            target: str) -> tuple[tuple[DHLink, ...], ETS, ETS]:
    """Standard ↔ modified DH by regrouping the same product (rule regroup,
    ``Tx(a) Rx(α) = Rx(α) Tx(a)``):

    ``base·∏[Rz Tz Tx Rx]_j·tool = base·[Rz Tz]_1 ∏[Tx Rx Rz Tz]_j [Tx Rx]_N·tool``, so
    modified link j takes a_{j−1}, α_{j−1} (zero for j = 1) and the tool gains
    ``Tx(a_N) Rx(α_N)``; the other way the base gains ``Rx(α_0) Tx(a_0)``."""
    for c in (source, target):
        if c not in CONVENTIONS:
            raise ModelError(f"unknown DH convention {c!r}: expected standard or modified")
    links = tuple(links)
    if source == target or not links:
        return links, base, tool
    zero = sp.S.Zero
    if source == "standard":
        new = tuple(replace(lk, a=links[j - 1].a if j else zero,
                            alpha=links[j - 1].alpha if j else zero)
                    for j, lk in enumerate(links))
        extra = [("T", "x", _Lin.of(links[-1].a)), ("R", "x", _Ang.of(links[-1].alpha))]
        tool = _to_ets(extra + [_element(e) for e in tool], tool.planar)
        return new, base, tool
    n = len(links)
    new = tuple(replace(lk, a=links[j + 1].a if j + 1 < n else zero,
                        alpha=links[j + 1].alpha if j + 1 < n else zero)
                for j, lk in enumerate(links))
    extra = [("R", "x", _Ang.of(links[0].alpha)), ("T", "x", _Lin.of(links[0].a))]
    base = _to_ets([_element(e) for e in base] + extra, base.planar)
    return new, base, tool


def convert(robot: Robot, convention: str = "standard") -> Factorisation:
    """A robot as a DH `Factorisation` in `convention`: an ETS robot is factorised (its base
    and tool folded in), a DH robot is regrouped, keeping its parameters as written."""
    if robot.convention == "ets":
        return factor(robot.full_chain(), convention)
    links, base, tool = regroup(robot.links, robot.base, robot.tool, robot.convention,
                                convention)
    f = Factorisation(links=links, base=base, tool=tool, convention=convention,
                      source=robot.full_chain())
    return f
