"""Tests of `kingen.factor`: ETS → Denavit-Hartenberg factorisation (issue 3).

Every numerical comparison is against numbers computed here, independently of the code
under test: elementary-transform products written below, the closed-form DH matrices of
`kingen.verify.reference`, and the values listed in tests/data/kinematics-reference.md.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import random
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import kingen
from kingen.cli import main
from kingen.kinematics import factor as F
from kingen.model import ETS, DHLink
from kingen.model.errors import ModelError
from kingen.model.parse import load, load_text, parse_ets
from kingen.verify import reference

ROOT = Path(__file__).resolve().parents[1]

PUMA = "Tz(L1) Rz(q1) Ry(q2) Ty(L2) Tz(L3) Ry(q3) Tx(L4) Ty(L5) Tz(L6) Rz(q4) Ry(q5) Rz(q6)"
PUMA_DH = ("DH(q1, L1, 0, -90).DH(q2+90, 0, -L3, 0).DH(q3-90, L2+L5, L4, 90)."
           "DH(q4, L6, 0, -90).DH(q5, 0, 0, 90).DH(q6, 0, 0, 0)")
LEG = "Rz(q1) Rx(q2) Ty(L1) Rx(q3) Tz(L2)"
LEG_DH = "DH(q1+90, 0, 0, 90).DH(q2, 0, L1, 0).DH(q3-90, 0, -L2, 0).Rz(+90).Rx(-90).Rz(-90)"


def sym(name: str, col: int = 0) -> sp.Symbol:
    return sp.Symbol(name, real=True)


def ets(text: str, planar: bool = False) -> ETS:
    return parse_ets(text, planar=planar, resolve=sym)


# ------------------------------------------------------------------ independent numerics

def rot(axis: str, v) -> np.ndarray:
    v = np.asarray(v, float)
    c, s = np.cos(v), np.sin(v)
    m = np.zeros(v.shape + (4, 4))
    m[..., 3, 3] = 1.0
    if axis == "x":
        m[..., 0, 0] = 1.0
        m[..., 1, 1], m[..., 1, 2], m[..., 2, 1], m[..., 2, 2] = c, -s, s, c
    elif axis == "y":
        m[..., 1, 1] = 1.0
        m[..., 0, 0], m[..., 0, 2], m[..., 2, 0], m[..., 2, 2] = c, s, -s, c
    else:
        m[..., 2, 2] = 1.0
        m[..., 0, 0], m[..., 0, 1], m[..., 1, 0], m[..., 1, 1] = c, -s, s, c
    return m


def trans(axis: str, v) -> np.ndarray:
    v = np.asarray(v, float)
    m = np.zeros(v.shape + (4, 4))
    for i in range(4):
        m[..., i, i] = 1.0
    m[..., "xyz".index(axis), 3] = v
    return m


def elem(kind: str, v) -> np.ndarray:
    return rot(kind[1], v) if kind[0] == "R" else trans(kind[1], v)


_FUNCS = {sp.cos: np.cos, sp.sin: np.sin, sp.tan: np.tan, sp.atan2: np.arctan2,
          sp.acos: np.arccos, sp.asin: np.arcsin, sp.atan: np.arctan, sp.Abs: np.abs}
_COMPILED: dict = {}


def num(x, env: dict):
    """A sympy value at the named constants' values `env` (floats or arrays)."""
    x = sp.sympify(x)
    f = _COMPILED.get(x)
    if f is None:  # each value's evaluator built once: the property test repeats them
        f = _COMPILED[x] = _evaluator(x)
    return f(env)


def _evaluator(x):
    """env → x: numpy's functions applied to the tree of x, term by term in order."""
    if not x.free_symbols:
        v = float(x)
        return lambda env: v
    if x.is_Symbol:
        name = x.name
        return lambda env: env[name]
    parts = [_evaluator(a) for a in x.args]
    if x.is_Add:
        return lambda env: sum(p(env) for p in parts)
    if x.is_Mul:
        def mul(env):
            out = 1.0
            for p in parts:
                out = out * p(env)
            return out
        return mul
    if x.is_Pow:
        base, exp = parts
        return lambda env: np.power(base(env), exp(env))
    f = _FUNCS[x.func]
    return lambda env: f(*(p(env) for p in parts))


def ets_fk(e: ETS, Q: np.ndarray, env: dict, t: np.ndarray | None = None) -> np.ndarray:
    """∏ elementary matrices of an ETS at joint values Q (M, N), constants `env`."""
    M = Q.shape[0]
    if t is None:
        t = np.broadcast_to(np.eye(4), (M, 4, 4)).copy()
    for x in e:
        if x.joint is not None:
            v = -Q[:, x.joint] if x.flip else Q[:, x.joint]
        else:  # one 4x4 for a constant of scalar values, broadcast by the product
            v = np.asarray(num(x.value, env), float)
        t = t @ elem(x.kind, v)
    return t


def dh_fk(links, convention: str, Q: np.ndarray, env: dict, t: np.ndarray) -> np.ndarray:
    """t · A_1 ⋯ A_N from the closed-form DH matrices of kingen.verify.reference."""
    link = reference.dh_standard if convention == "standard" else reference.dh_modified
    for j, lk in enumerate(links):  # (the joint value has shape (M,): link broadcasts)
        v = (-Q[:, j] if lk.flip else Q[:, j]) + num(lk.offset, env)
        theta = v if lk.is_revolute else num(lk.theta, env)
        d = num(lk.d, env) if lk.is_revolute else v
        t = t @ link(theta, d, num(lk.a, env), num(lk.alpha, env))
    return t


def fact_fk(f: F.Factorisation, Q: np.ndarray, env: dict) -> np.ndarray:
    t = ets_fk(f.base, Q, env)
    t = dh_fk(f.links, f.convention, Q, env, t)
    return ets_fk(f.tool, Q, env, t)


def robot_fk(robot, Q: np.ndarray) -> np.ndarray:
    """A loaded DH robot's base · A_1 ⋯ A_N · tool (4x4), its own parameter values."""
    env = {s.name: float(v) for s, v in robot.parameters.items()}
    t = dh_fk(robot.links, robot.convention, Q, env, ets_fk(robot.base, Q, env))
    return ets_fk(robot.tool, Q, env, t)


def random_point(e: ETS, M: int, rng: np.random.Generator, scale: float = 1.5):
    names = sorted({s.name for x in e if not x.is_joint for s in sp.sympify(x.value).free_symbols})
    env = {n: rng.uniform(-scale, scale, M) for n in names}
    Q = rng.uniform(-math.pi, math.pi, (M, e.n))
    return Q, env


def max_error(e: ETS, f: F.Factorisation, M: int = 1000, seed: int = 1) -> float:
    Q, env = random_point(e, M, np.random.default_rng(seed))
    return float(np.max(np.abs(ets_fk(e, Q, env) - fact_fk(f, Q, env))))


def planar3(t: np.ndarray) -> np.ndarray:
    return t[:, [0, 1, 3]][:, :, [0, 1, 3]]


# ------------------------------------------------------------------ the published results

def test_puma_exact_string():
    f = F.factor(ets(PUMA))
    assert str(f) == PUMA_DH
    assert len(f.base) == 0 and len(f.tool) == 0
    offsets = [lk.offset for lk in f.links]
    assert offsets == [0, sp.pi / 2, -sp.pi / 2, 0, 0, 0]
    assert max_error(ets(PUMA), f) <= 1e-12


def test_leg_exact_string():
    f = F.factor(ets(LEG))
    assert str(f) == LEG_DH
    assert [lk.offset for lk in f.links] == [sp.pi / 2, 0, -sp.pi / 2]
    assert str(f.tool) == "Rz(pi/2) Rx(-pi/2) Rz(-pi/2)"
    assert max_error(ets(LEG), f) <= 1e-12


def _published(text: str) -> tuple[list[tuple[float, ...]], list[tuple[str, float]]]:
    """The published notation parsed by hand: DH(θ, d, a, α) terms and trailing ETs."""
    import re

    links, tool = [], []
    for term in text.split(")."):
        term = term.rstrip(")")
        if term.startswith("DH("):
            links.append(tuple(x.strip() for x in term[3:].split(",")))
        else:
            m = re.fullmatch(r"(R[xyz])\(([-+]?\d+)", term)
            assert m, term
            tool.append((m.group(1), math.radians(float(m.group(2)))))
    return links, tool


@pytest.mark.parametrize("source, published", [(PUMA, PUMA_DH), (LEG, LEG_DH)])
def test_published_strings_are_right(source, published):
    """The published factorisations themselves (read from the text, not from the code)
    equal their ETS at random q and random constants."""
    links, tool = _published(published)
    e = ets(source)
    rng = np.random.default_rng(5)
    Q, env = random_point(e, 500, rng)
    t = np.broadcast_to(np.eye(4), (500, 4, 4)).copy()
    for j, (theta, d, a, alpha) in enumerate(links):
        off = theta.replace(f"q{j + 1}", "") or "0"
        th = Q[:, j] + math.radians(float(sp.sympify(off)))
        dv, av = (num(sp.sympify(x, locals={k: sym(k) for k in env}), env) for x in (d, a))
        t = t @ reference.dh_standard(th, np.broadcast_to(dv, (500,)),
                                      np.broadcast_to(av, (500,)),
                                      np.full(500, math.radians(float(alpha))))
    for kind, v in tool:
        t = t @ rot(kind[1], np.full(500, v))
    assert np.max(np.abs(t - ets_fk(e, Q, env))) <= 1e-12


def test_reference_numbers():
    """Values from kinematics-reference.md: Puma fkine(0) and the leg's foot positions."""
    puma = dict(L1=0.0, L2=-0.2337, L3=0.4318, L4=0.0203, L5=0.0837, L6=0.4318)
    f = F.factor(ets(PUMA))
    t = fact_fk(f, np.zeros((1, 6)), puma)[0]
    assert np.allclose(t[:3, :3], np.eye(3), atol=1e-12)
    assert np.allclose(t[:3, 3], [0.0203, -0.15, 0.8636], atol=1e-4)
    g = F.factor(ets(LEG))
    leg = dict(L1=0.1, L2=0.1)
    cases = [((0, 0, 0), (0, 0.1, 0.1)), ((0.2, 0, 0), (-0.0199, 0.0980, 0.1000)),
             ((0, 0.2, 0), (0, 0.0781, 0.1179)), ((0, 0, 0.2), (0, 0.0801, 0.0980))]
    for q, foot in cases:
        for conv in (g, g.regroup("modified"), F.factor(ets(LEG), "modified")):
            t = fact_fk(conv, np.array([q], float), leg)[0]
            assert np.allclose(t[:3, 3], foot, atol=1e-4), (conv, q)


def test_puma_speed():
    """Issue 3: factorising the Puma ETS takes under 0.5 s (cold caches)."""
    F._CORE_CACHE.clear()
    F._CS_CACHE.clear()
    e = ets(PUMA)
    t0 = time.perf_counter()
    F.factor(e)
    dt = time.perf_counter() - t0
    print(f"\nPuma ETS factorised in {dt * 1000:.1f} ms")
    assert dt < 0.5


# ------------------------------------------------------------------ each rule on its own

RNG = np.random.default_rng(2024)


def _close(a, b, tol=1e-12) -> bool:
    return bool(np.max(np.abs(np.asarray(a) - np.asarray(b))) <= tol)


def _word_np(word, env=None) -> np.ndarray:
    """A factor.py word (("R", axis, _Ang) / ("T", axis, _Lin) / ("V", vec)) numerically."""
    env = env or {}
    m = np.eye(4)
    for e in word:
        if e[0] == "R":
            m = m @ rot(e[1], num(e[2].expr(), env))
        elif e[0] == "T":
            m = m @ trans(e[1], num(e[2].expr(), env))
        else:
            for a, lin in zip("xyz", e[1], strict=True):
                m = m @ trans(a, num(lin.expr(), env))
    return m


def _rand_word(rng: random.Random, n: int, quarter_only: bool = False) -> list[tuple]:
    out = []
    for _ in range(n):
        axis = rng.choice("xyz")
        if rng.random() < 0.4:
            v = rng.choice(["L1", "-L2", "2*L3", "0.5", "L1+L2"])
            out.append(("T", axis, F._Lin.of(sp.sympify(v, locals={"L1": sym("L1"),
                                                                     "L2": sym("L2"),
                                                                     "L3": sym("L3")}))))
        else:
            choices = ["pi/2", "-pi/2", "pi"] + ([] if quarter_only else ["0.3", "-1.1",
                                                                          "pi/6", "2.5"])
            out.append(("R", axis, F._Ang.of(sp.sympify(rng.choice(choices)))))
    return out


LENV = {"L1": 0.37, "L2": -1.21, "L3": 0.83}


def rule_joint_x():
    q = RNG.uniform(-4, 4, 50)
    lhs = rot("x", q)
    rhs = rot("z", np.pi / 2) @ rot("x", np.pi / 2) @ rot("z", q) @ rot("x", -np.pi / 2) \
        @ rot("z", -np.pi / 2)
    assert _close(lhs, rhs)
    # the implementation's conjugation word is this one
    w = F._CONJ["x"]
    assert _close(_word_np(w) @ rot("z", q) @ _word_np(F._inverse(w)), lhs)


def rule_joint_y():
    q = RNG.uniform(-4, 4, 50)
    assert _close(rot("y", q), rot("x", -np.pi / 2) @ rot("z", q) @ rot("x", np.pi / 2))
    w = F._CONJ["y"]
    assert _close(_word_np(w) @ rot("z", q) @ _word_np(F._inverse(w)), rot("y", q))


def rule_prismatic_x():
    q = RNG.uniform(-4, 4, 50)
    w = F._CONJ["x"]
    assert _close(_word_np(w) @ trans("z", q) @ _word_np(F._inverse(w)), trans("x", q))


def rule_prismatic_y():
    q = RNG.uniform(-4, 4, 50)
    w = F._CONJ["y"]
    assert _close(_word_np(w) @ trans("z", q) @ _word_np(F._inverse(w)), trans("y", q))


def rule_push():
    for axis in "xyz":
        t = RNG.uniform(-4, 4, 20)
        v = RNG.uniform(-2, 2, (20, 3))
        tv = np.broadcast_to(np.eye(4), (20, 4, 4)).copy()
        tv[:, :3, 3] = v
        rv = np.einsum("nij,nj->ni", rot(axis, t)[:, :3, :3], v)
        trv = np.broadcast_to(np.eye(4), (20, 4, 4)).copy()
        trv[:, :3, 3] = rv
        assert _close(rot(axis, t) @ tv, trv @ rot(axis, t))
    # the implementation: a random word equals T(p)·W
    rng = random.Random(3)
    for _ in range(300):
        word = _rand_word(rng, rng.randint(0, 7))
        p, w = F._push(word)
        assert all(e[0] == "R" for e in w)
        assert _close(_word_np([("V", p)] + w, LENV), _word_np(word, LENV))


def rule_commute_revolute():
    q, t, a = RNG.uniform(-4, 4, 30), RNG.uniform(-4, 4, 30), RNG.uniform(-2, 2, 30)
    k = rot("z", t) @ trans("z", a)
    assert _close(k @ rot("z", q), rot("z", q) @ k)
    _check_commutes(prismatic=False)


def rule_commute_prismatic():
    q, t = RNG.uniform(-4, 4, 30), RNG.uniform(-4, 4, 30)
    k = rot("z", t) @ trans("x", RNG.uniform(-2, 2, 30)) @ trans("y", RNG.uniform(-2, 2, 30))
    assert _close(k @ trans("z", q), trans("z", q) @ k)
    _check_commutes(prismatic=True)


def _check_commutes(prismatic: bool):
    """`_commutes` says yes exactly when the element commutes with the z joint."""
    joint = (trans if prismatic else rot)("z", 0.731)
    one = F._Lin.of(1)
    elements = [("R", a, F._Ang.of(sp.Float(0.4))) for a in "xyz"]
    elements += [("T", a, one) for a in "xyz"]
    elements += [("V", (F._ZERO, F._ZERO, one)), ("V", (one, F._ZERO, F._ZERO))]
    for e in elements:
        m = _word_np([e])
        assert F._commutes(e, prismatic) == _close(m @ joint, joint @ m), e


def rule_merge():
    a, b = RNG.uniform(-4, 4, 30), RNG.uniform(-4, 4, 30)
    for axis in "xyz":
        assert _close(rot(axis, a) @ rot(axis, b), rot(axis, a + b))
        assert _close(trans(axis, a) @ trans(axis, b), trans(axis, a + b))
    rng = random.Random(4)
    for _ in range(300):
        word = _rand_word(rng, rng.randint(0, 8))
        simple = F._simplify(word)
        assert len(simple) <= len(word)
        pairs = zip(simple, simple[1:], strict=False)
        assert all(not (x[0] == y[0] and x[1] == y[1]) for x, y in pairs)
        assert _close(_word_np(simple, LENV), _word_np(word, LENV))


def _zxz_np(b, a, g):
    return rot("z", b) @ rot("x", a) @ rot("z", g)


def rule_zxz():
    rng = random.Random(5)
    for k in range(400):
        word = [e for e in _rand_word(rng, rng.randint(1, 6), quarter_only=k % 2 == 0)
                if e[0] == "R"]
        zx = F._zxz(word, "test")
        w = _word_np(word)
        if zx.parallel:
            phi = num(zx.phi.expr(), {})
            alpha = num(zx.alpha.expr(), {})
            assert alpha in (0.0, math.pi)
            assert _close(rot("z", phi) @ rot("x", alpha), w, 1e-9)
        else:
            b, a, g = (num(x.expr(), {}) for x in (zx.beta, zx.alpha, zx.gamma))
            assert _close(_zxz_np(b, a, g), w, 1e-9)
            # the branch rule: |β| ≤ 90°, and α > 0 at β = ±90°
            assert math.cos(b) > -1e-9 and (abs(math.cos(b)) > 1e-9 or math.sin(a) > 0)
        if k % 2 == 0:  # multiples of 90° stay exact
            for x in (zx.beta, zx.alpha, zx.gamma, zx.phi):
                assert x.quarter() is not None
    # a single general angle is recovered exactly, symbolic or not
    A = sym("A")
    for angle in (sp.pi / 6, sp.Float(0.3), A, -sp.Rational(7, 72) * sp.pi):
        word = [("R", "z", F._Ang.of(sp.pi / 2)), ("R", "x", F._Ang.of(angle)),
                ("R", "z", F._Ang.of(angle))]
        zx = F._zxz(word, "test")
        assert {sp.simplify(zx.alpha.expr() - angle), sp.simplify(zx.alpha.expr() + angle)} \
            & {0}, zx


def rule_zxz_flip():
    b, a, g = RNG.uniform(-4, 4, 30), RNG.uniform(-4, 4, 30), RNG.uniform(-4, 4, 30)
    assert _close(_zxz_np(b, a, g), _zxz_np(b + np.pi, -a, g + np.pi))


def rule_zxz_parallel():
    b, g = RNG.uniform(-4, 4, 30), RNG.uniform(-4, 4, 30)
    assert _close(_zxz_np(b, 0 * b, g), rot("z", b + g))
    assert _close(_zxz_np(b, np.pi + 0 * b, g), rot("z", b - g) @ rot("x", np.pi + 0 * b))


def rule_dh_normal():
    n = 30
    b, al, g = RNG.uniform(-4, 4, n), RNG.uniform(-4, 4, n), RNG.uniform(-4, 4, n)
    d, a, s = RNG.uniform(-2, 2, n), RNG.uniform(-2, 2, n), RNG.uniform(-2, 2, n)
    lhs = rot("z", b) @ trans("z", d) @ trans("x", a) @ rot("x", al) @ rot("z", g) \
        @ trans("z", s)
    v = np.stack([a, -s * np.sin(al), d + s * np.cos(al)], -1)
    p = np.einsum("nij,nj->ni", rot("z", b)[:, :3, :3], v)
    tp = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    tp[:, :3, 3] = p
    assert _close(lhs, tp @ _zxz_np(b, al, g))
    _check_gaps()


def rule_dh_parallel():
    n = 30
    x, y, z, phi = (RNG.uniform(-2, 2, n) for _ in range(4))
    b, a = np.arctan2(y, x), np.hypot(x, y)
    lhs = trans("x", x) @ trans("y", y) @ trans("z", z) @ rot("z", phi)
    assert _close(lhs, rot("z", b) @ trans("x", a) @ rot("z", phi - b) @ trans("z", z))
    _check_gaps()


def _check_gaps():
    """`_gap`: link i's Rz(β) Tz(d) Tx(a) Rx(α) times the carry equals the gap T(p)·W."""
    rng = random.Random(6)
    for k in range(300):
        word = _rand_word(rng, rng.randint(0, 7), quarter_only=k % 3 == 0)
        if k % 5 == 0:  # a carried offset in front, as between real joints
            word = [("R", "z", F._Ang.of(sp.Float(0.7))), ("V", (F._ZERO, F._ZERO,
                                                                 F._Lin.of(sym("L1"))))] + word
        prm, carry = F._gap(F._Gap.of(word), k % 4 == 0, "test", [])
        link = [("R", "z", prm.beta), ("T", "z", prm.d), ("T", "x", prm.a),
                ("R", "x", prm.alpha)]
        assert _close(_word_np(link + carry, LENV), _word_np(word, LENV), 1e-9)
        assert F._commutes(carry[0], False) and F._commutes(carry[1], k % 4 == 0)


def rule_end():
    rng = random.Random(7)
    for k in range(300):
        word = _rand_word(rng, rng.randint(0, 7))
        modified = k % 2 == 1
        prm, tool = F._end(F._Gap.of(word), modified, False)
        link = [("R", "z", prm.beta), ("T", "z", prm.d)]
        if not modified:
            link += [("T", "x", prm.a), ("R", "x", prm.alpha)]
        else:
            assert prm.a.is_zero() and prm.alpha.is_zero()
        assert _close(_word_np(link + tool, LENV), _word_np(word, LENV), 1e-9)


def rule_regroup():
    a, al = RNG.uniform(-2, 2, 30), RNG.uniform(-4, 4, 30)
    assert _close(trans("x", a) @ rot("x", al), rot("x", al) @ trans("x", a))
    # the implementation: random DH chains, both ways
    rng = np.random.default_rng(8)
    for k in range(100):
        n = int(rng.integers(1, 7))
        links = tuple(DHLink(theta=sp.Float(rng.uniform(-3, 3)) if k % 3 == 0 and j % 2 else 0,
                             d=sp.Float(rng.uniform(-1, 1)), a=sp.Float(rng.uniform(-1, 1)),
                             alpha=sp.Float(rng.uniform(-3, 3)),
                             sigma="P" if k % 3 == 0 and j % 2 else "R",
                             offset=sp.Float(rng.uniform(-1, 1)), flip=bool(j % 3 == 1))
                      for j in range(n))
        base, tool = ets("Tx(0.2) Rz(0.3)"), ets("Ty(-0.4) Rx(1.1)")
        Q = rng.uniform(-3, 3, (20, n))
        ref = ets_fk(tool, Q, {}, dh_fk(links, "standard", Q, {}, ets_fk(base, Q, {})))
        ml, mb, mt = F.regroup(links, base, tool, "standard", "modified")
        got = ets_fk(mt, Q, {}, dh_fk(ml, "modified", Q, {}, ets_fk(mb, Q, {})))
        assert _close(got, ref, 1e-12)
        sl, sb, st = F.regroup(ml, mb, mt, "modified", "standard")
        got = ets_fk(st, Q, {}, dh_fk(sl, "standard", Q, {}, ets_fk(sb, Q, {})))
        assert _close(got, ref, 1e-12)


RULE_TESTS = {
    "joint-x": rule_joint_x, "joint-y": rule_joint_y, "prismatic-x": rule_prismatic_x,
    "prismatic-y": rule_prismatic_y, "push": rule_push,
    "commute-revolute": rule_commute_revolute, "commute-prismatic": rule_commute_prismatic,
    "merge": rule_merge, "zxz": rule_zxz, "zxz-flip": rule_zxz_flip,
    "zxz-parallel": rule_zxz_parallel, "dh-normal": rule_dh_normal,
    "dh-parallel": rule_dh_parallel, "end": rule_end, "regroup": rule_regroup,
}


def test_every_rule_has_a_test():
    assert set(RULE_TESTS) == set(F.RULES)


@pytest.mark.parametrize("name", sorted(RULE_TESTS))
def test_rule(name):
    RULE_TESTS[name]()


# ------------------------------------------------------------------ behaviour

@pytest.mark.parametrize("source, expected", [
    ("Rz(q1) Tx(a1) Rz(q2) Tx(a2)", "DH(q1, 0, a1, 0).DH(q2, 0, a2, 0)"),
    ("Rz(q1) Rz(q2) Rz(-q3)", "DH(q1, 0, 0, 0).DH(q2, 0, 0, 0).DH(-q3, 0, 0, 0)"),
    ("Rz(q1) Tz(L1) Rz(q2)", "DH(q1, 0, 0, 0).DH(q2, L1, 0, 0)"),
    ("Rz(q1) Rz(30deg) Rz(q2)", "DH(q1, 0, 0, 0).DH(q2+30, 0, 0, 0)"),
    ("Rz(q1) Rx(pi) Rz(q2) Tx(L1) Rz(q3)", "DH(q1, 0, 0, 180).DH(q2, 0, L1, 0).DH(q3, 0, 0, 0)"),
    ("Rz(q1) Rx(30deg) Ty(L1) Rz(q2)", "DH(q1, 2*L1, 0, 30).DH(q2, -sqrt(3)*L1, 0, 0)"),
    ("Rz(q1) Tx(L1) Ty(L2) Tz(q2) Rz(q3)", "DH(q1, 0, L1, 0).DH(90, q2, L2, 0).DH(q3-90, 0, 0, 0)"),
    ("Tx(L1) Rz(q1) Rz(-17.5deg)", "Tx(L1).DH(q1-17.5, 0, 0, 0)"),
])
def test_simple_chains(source, expected):
    e = ets(source)
    f = F.factor(e)
    assert str(f) == expected
    assert max_error(e, f, 200) <= 1e-12


def test_planar_chain():
    e = ets("Tx(L1) Rz(q1) Tx(a1) Rz(q2) Ty(a2) Rz(q3) Tx(a3) Rz(30deg)", planar=True)
    for conv in ("standard", "modified"):
        f = F.factor(e, conv)
        assert f.planar and all(lk.alpha == 0 and lk.d == 0 for lk in f.links)
        assert all(x.kind in ("Tx", "Ty", "Rz") for x in f.base.ets + f.tool.ets)
        Q, env = random_point(e, 300, np.random.default_rng(9))
        assert np.max(np.abs(ets_fk(e, Q, env) - fact_fk(f, Q, env))) <= 1e-12
        # and as a model: planar DH loads back
        vals = {k: 0.5 + i / 7 for i, k in enumerate(sorted(env))}
        robot = load_text(f.to_yaml("planar3", vals))
        assert robot.planar and robot.convention == conv
        Q = np.random.default_rng(1).uniform(-3, 3, (50, 3))
        assert _close(reference.fkine(robot, Q), planar3(ets_fk(e, Q, vals)), 1e-12)
    assert str(F.factor(e)) == ("Tx(L1).DH(q1, 0, a1, 0).DH(q2+90, 0, a2, 0)."
                                "DH(q3-90, 0, a3, 0).Rz(+30)")


def test_oblique_parallel_axes():
    e = ets("Rz(q1) Tx(L1) Ty(L2) Rz(q2)")
    f = F.factor(e)
    assert f.links[0].a == sp.sqrt(sym("L1") ** 2 + sym("L2") ** 2)
    assert any("oblique" in n for n in f.notes)
    assert max_error(e, f) <= 1e-12


@pytest.mark.parametrize("source", [
    "Tx(q1) Ty(q2) Tz(q3)", "Rz(q1) Tz(q2) Rx(q3) Ty(q4)", "Ty(-q1) Tx(L1) Tx(q2) Rz(q3)",
    "Tx(L1) Ty(L2) Tx(q1) Rz(0.3) Ty(q2) Tz(L3)",
])
def test_prismatic_any_axis(source):
    e = ets(source)
    for conv in ("standard", "modified"):
        f = F.factor(e, conv)
        assert f.structure == e.structure
        assert max_error(e, f, 300) <= 1e-12


def test_arbitrary_constant_angles():
    # exact input stays exact where the angles combine as sums; otherwise numeric
    e = ets("Rz(q1) Rx(30deg) Rz(15deg) Rz(q2) Rx(-17.5deg) Ty(L1) Rz(q3)")
    f = F.factor(e)
    assert f.links[0].alpha == sp.pi / 6 and f.links[0].offset == 0
    assert not f.notes
    assert max_error(e, f) <= 1e-12
    g = F.factor(ets("Rz(q1) Rx(0.3) Ry(0.2) Tx(L1) Rz(q2) Rx(0.3)"))
    assert any("numerically" in n for n in g.notes)
    assert max_error(g.source, g) <= 1e-12


def test_symbolic_angles():
    A = sym("A")
    e = ets("Rz(q1) Rx(A) Rz(q2) Tz(L1) Rx(-A) Rz(q3)")
    f = F.factor(e)
    assert [lk.alpha for lk in f.links[:2]] == [A, -A]
    assert max_error(e, f) <= 1e-12
    with pytest.raises(ModelError, match=r"sin\(A\)"):
        F.factor(ets("Rz(q1) Ty(L1) Rx(A) Rz(q2)"))
    with pytest.raises(ModelError, match=r"element Rx\(A\).*A, B must be numbers"):
        F.factor(ets("Rz(q1) Rx(A) Ry(B) Rz(q2)"))


def test_errors_name_the_element():
    with pytest.raises(ModelError, match="no joint variable"):
        F.factor(ets("Tx(L1) Rz(0.3)"))
    with pytest.raises(ModelError, match=r"Tx\(q2\).*planar"):
        F.factor(ets("Rz(q1) Tx(q2)", planar=True))
    with pytest.raises(ModelError, match="nearly but not exactly parallel"):
        F.factor(ets("Rz(q1) Ty(L1) Rx(1e-10) Rz(q2)"))
    with pytest.raises(ModelError, match="convention"):
        F.factor(ets("Rz(q1)"), "craig")


def test_wrong_factorisation_is_never_returned(monkeypatch):
    real = F._end

    def broken(*args):
        prm, tool = real(*args)
        return replace(prm, d=prm.d + F._Lin.of(sp.Float(1e-3))), tool

    monkeypatch.setattr(F, "_end", broken)
    F._CORE_CACHE.clear()
    with pytest.raises(ModelError, match="failed its numerical check"):
        kingen.factor(ets("Rz(q1) Tx(L1) Rz(q2) Tz(L2)"))  # the checked factorisation


def test_modified_convention_and_regroup():
    e = ets(PUMA)
    m = F.factor(e, "modified")
    assert str(m).startswith("MDH(q1, L1, 0, 0).MDH(q2+90, 0, 0, -90)")
    assert max_error(e, m) <= 1e-12
    s = F.factor(e)
    r = s.regroup("modified")
    assert r.convention == "modified" and max_error(e, r) <= 1e-12
    assert max_error(e, r.regroup("standard")) <= 1e-12


def test_dh_model_is_regrouped():
    robot = load(ROOT / "models" / "puma560.yaml")
    for conv in ("standard", "modified"):
        f = F.convert(robot, conv)
        Q = np.random.default_rng(3).uniform(-3, 3, (200, 6))
        got = fact_fk(f, Q, {})
        assert _close(got, reference.fkine(robot, Q), 1e-12)
        back = load_text(f.to_yaml("puma_" + conv, robot.parameters))
        assert _close(reference.fkine(back, Q), reference.fkine(robot, Q), 1e-12)


def test_factor_takes_a_loaded_model():
    """`kingen.factor(robot)` factorises a loaded model as `kingen factor MODEL.yaml` does
    (it raised TypeError: unhashable Robot); anything else is a TypeError saying what it
    takes."""
    Q = np.random.default_rng(5).uniform(-3, 3, (200, 6))
    for name in ("puma560_ets", "puma560"):
        robot = load(ROOT / "models" / f"{name}.yaml")
        for conv in ("standard", "modified"):
            f = kingen.factor(robot, conv)
            assert f.convention == conv and len(f.links) == 6
            env = {s.name: float(v) for s, v in robot.parameters.items()}
            assert _close(fact_fk(f, Q, env), reference.fkine(robot, Q), 1e-12)
    with pytest.raises(TypeError, match="takes an ETS, an ETS string or a Robot"):
        kingen.factor(3.0)


def test_to_robot_and_rtb():
    f = F.factor(ets(LEG))
    robot = f.to_robot("leg", {"L1": 0.1, "L2": 0.1})
    Q = np.random.default_rng(4).uniform(-3, 3, (50, 3))
    assert _close(reference.fkine(robot, Q), ets_fk(ets(LEG), Q, {"L1": 0.1, "L2": 0.1}), 1e-12)
    code = f.to_rtb("leg", {"L1": 0.1, "L2": 0.1})
    compile(code, "leg_rtb.py", "exec")
    assert "RevoluteDH(d=0, a=L1, alpha=0)" in code
    assert "tool = SE3.Rz(math.pi/2) * SE3.Rx(-math.pi/2) * SE3.Rz(-math.pi/2)" in code
    assert "def make_robot(L1=0.1, L2=0.1):" in code
    # executing it against stand-ins for roboticstoolbox checks the call shapes
    calls = _run_rtb(code)
    assert calls["robot"]["links"] == [
        ("RevoluteDH", {"d": 0, "a": 0, "alpha": math.pi / 2, "offset": math.pi / 2}),
        ("RevoluteDH", {"d": 0, "a": 0.1, "alpha": 0}),
        ("RevoluteDH", {"d": 0, "a": -0.1, "alpha": 0, "offset": -math.pi / 2})]
    m = F.factor(ets("Rz(q1) Tz(q2) Rx(0.5)"), "modified").to_rtb("cyl")
    assert "PrismaticMDH(theta=0, a=0, alpha=0)" in m and "RevoluteMDH" in m
    compile(m, "cyl.py", "exec")


def _run_rtb(code: str) -> dict:
    import sys
    import types

    calls: dict = {}

    def link(kind):
        return lambda **kw: (kind, kw)

    rtb = types.ModuleType("roboticstoolbox")
    for kind in ("RevoluteDH", "PrismaticDH", "RevoluteMDH", "PrismaticMDH"):
        setattr(rtb, kind, link(kind))

    def dhrobot(links, name, base, tool):
        calls["robot"] = {"links": links, "name": name, "base": base, "tool": tool}
        return calls["robot"]

    rtb.DHRobot = dhrobot

    class SE3:
        def __init__(self, *parts):
            self.parts = list(parts)

        def __mul__(self, other):
            return SE3(*(self.parts + other.parts))

    for kind in ("Rx", "Ry", "Rz", "Tx", "Ty", "Tz"):
        setattr(SE3, kind, staticmethod(lambda v, k=kind: SE3((k, v))))
    sm = types.ModuleType("spatialmath")
    sm.SE3 = SE3
    saved = {k: sys.modules.get(k) for k in ("roboticstoolbox", "spatialmath")}
    sys.modules.update({"roboticstoolbox": rtb, "spatialmath": sm})
    try:
        exec(compile(code, "rtb.py", "exec"), {})
    finally:
        for k, v in saved.items():
            if v is None:
                sys.modules.pop(k, None)
            else:
                sys.modules[k] = v
    return calls


def test_yaml_needs_values_and_comments_exact_forms():
    f = F.factor(ets("Rz(q1) Tx(L1) Ty(L2) Rz(q2)"))
    with pytest.raises(ModelError, match="needs values for L1, L2"):
        f.to_yaml("x", {})
    text = f.to_yaml("oblique", {"L1": 0.3, "L2": -0.4})
    assert "# offset = atan2(L2, L1)" in text
    robot = load_text(text)
    Q = np.random.default_rng(2).uniform(-3, 3, (50, 2))
    assert _close(reference.fkine(robot, Q), ets_fk(f.source, Q, {"L1": 0.3, "L2": -0.4}),
                  1e-12)


# ------------------------------------------------------------------ models

def _ets_models() -> list[Path]:
    out = []
    for path in sorted((ROOT / "models").glob("*.yaml")):
        try:
            robot = load(path)
        except ModelError:
            continue
        if robot.convention == "ets":
            out.append(path)
    return out


BUILTIN_MODELS = {
    "puma_ets": f"""kingen: 1
name: puma_ets
parameters: {{L1: 0, L2: -0.2337, L3: 0.4318, L4: 0.0203, L5: 0.0837, L6: 0.4318}}
ets: "{PUMA}"
configs: {{qz: [0, 0, 0, 0, 0, 0], qn: [0, pi/4, pi, 0, pi/4, 0]}}
""",
    "leg": f"""kingen: 1
name: leg
parameters: {{L1: 0.1, L2: 0.1}}
ets: "{LEG}"
qlim: [[-1, 1], [-2, 2], [-2, 2]]
""",
    "urdf_like": """kingen: 1
name: urdf_like
parameters: {d1: 0.34, a2: 0.4, d4: 0.4, d6: 0.126}
base: {t: [0.1, 0, 0.05], rpy: [0, 0, 45deg]}
tool: "Tz(d6) Rx(0.1)"
ets: "Tz(d1) Rz(q1) Ry(q2) Tz(a2) Ry(-q3) Tz(d4) Rz(q4) Ry(q5) Rz(q6) Rx(0.3) Ry(-0.2)"
""",
    "scara": """kingen: 1
name: scara
parameters: {a1: 0.325, a2: 0.275, d1: 0.387}
ets: "Tz(d1) Rz(q1) Tx(a1) Rz(q2) Tx(a2) Rx(180deg) Tz(q3) Rz(q4)"
""",
    "planar2": """kingen: 1
name: planar2
planar: true
parameters: {a1: 1, a2: 1}
ets: "Rz(q1) Tx(a1) Rz(q2) Tx(a2)"
""",
}


def _robots():
    out = [pytest.param(str(p), id=p.stem) for p in _ets_models()]
    out += [pytest.param(k, id="builtin-" + k) for k in BUILTIN_MODELS]
    return out


@pytest.mark.parametrize("model", _robots())
@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_models(model, convention):
    """Every ETS model: base · DH links · tool equals the ETS at 1000 random q and random
    constant values (max abs error ≤ 1e-12); its DH model file loads back equal."""
    robot = load_text(BUILTIN_MODELS[model], model) if model in BUILTIN_MODELS else load(model)
    chain = robot.full_chain()
    if robot.planar and "P" in robot.structure:
        # planar DH has revolute joints only: refused, naming the joint; the spatial
        # embedding of the same chain factors (and is checked below as a 3-D chain)
        with pytest.raises(ModelError, match=r"element \d+ T[xy]\(-?q\d+\): planar DH"):
            F.factor(chain, convention)
        robot = replace(robot, chain=ETS(robot.chain.ets, False),
                        base=ETS(robot.base.ets, False), tool=ETS(robot.tool.ets, False))
        chain = robot.full_chain()
    f = F.factor(chain, convention)
    err = max_error(chain, f, 1000, seed=11)
    print(f"\n{robot.name} {convention}: {f}  (max error {err:.1e})")
    # (so101's 3.14159 and 1.5708 are read as π and π/2 now: 1.1e-15, was 1.35e-11 with
    # them decimal, in sympy's 15-digit Float arithmetic)
    assert err <= 1e-12
    # with the model's own constants, via the file format and kingen.verify.reference
    text = f.to_yaml(robot.name + "_dh", robot.parameters, qlim=robot.qlim,
                     configs=robot.configs)
    back = load_text(text)
    assert back.convention == convention and back.n == robot.n
    Q = np.random.default_rng(12).uniform(-math.pi, math.pi, (1000, robot.n))
    values = {s.name: float(v) for s, v in robot.parameters.items()}
    want = ets_fk(chain, Q, values)
    got = reference.fkine(back, Q)
    assert np.max(np.abs(got - (planar3(want) if robot.planar else want))) <= 1e-12
    for name in robot.configs:
        q = np.array([robot.config_values(name)])
        assert _close(reference.fkine(back, q), reference.fkine(robot, q), 1e-12)


def test_cli_model_file(tmp_path, capsys):
    path = tmp_path / "leg.yaml"
    path.write_text(BUILTIN_MODELS["leg"])
    assert main(["factor", str(path)]) == 0
    assert capsys.readouterr().out == LEG_DH + "\n"
    out = tmp_path / "leg_dh.yaml"
    assert main(["factor", str(path), "--yaml", "-o", str(out)]) == 0
    assert capsys.readouterr().out == f"wrote {out}\n"
    robot = load(out)
    assert robot.convention == "standard" and robot.qlim == ((-1, 1), (-2, 2), (-2, 2))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["leg.yaml", "leg_dh.yaml"]
    assert main(["factor", str(path), "--modified", "--table"]) == 0
    table = capsys.readouterr().out
    assert table.startswith("modified DH") and "tool: Ty(L2) Rx(-pi/2) Rz(-pi/2)" in table


# ------------------------------------------------------------------ command line

def test_cli_published(capsys):
    assert main(["factor", PUMA]) == 0
    assert capsys.readouterr().out == PUMA_DH + "\n"
    assert main(["factor", LEG]) == 0
    assert capsys.readouterr().out == LEG_DH + "\n"


def test_cli_outputs(capsys):
    assert main(["factor", LEG, "--table"]) == 0
    out = capsys.readouterr().out
    assert "standard DH" in out and "tool: Rz(pi/2) Rx(-pi/2) Rz(-pi/2)" in out
    assert main(["factor", LEG, "--yaml", "-p", "L1=0.1", "--param", "L2=0.1",
                 "--name", "leg2"]) == 0
    robot = load_text(capsys.readouterr().out)
    assert robot.name == "leg2" and robot.n == 3
    assert main(["factor", LEG, "--rtb"]) == 0
    code = capsys.readouterr().out
    compile(code, "x.py", "exec")
    assert "def make_robot(L1, L2):" in code
    assert main(["factor", "Rz(q1) Tx(a1) Rz(q2) Tx(a2)", "--planar"]) == 0
    assert capsys.readouterr().out == "DH(q1, 0, a1, 0).DH(q2, 0, a2, 0)\n"
    assert main(["factor", PUMA, "--modified"]) == 0
    assert capsys.readouterr().out.startswith("MDH(q1, L1, 0, 0)")
    # the planar RP arm as a 3-D chain: x_1 = y (θ offset +90°, α = 90° so that z_1 = x);
    # the end frame's x lies along the slide, so the tool needs one rotation, Rz(-90°)
    assert main(["factor", "Rz(q1) Tx(q2)", "--planar", "--spatial"]) == 0
    assert capsys.readouterr().out == "DH(q1+90, 0, 0, 90).DH(0, q2, 0, -90).Rz(-90)\n"


@pytest.mark.parametrize("argv, message", [
    (["Rz(q1) Rx(q2"], "never closed"),
    (["Rz(q1) Foo(1)"], "unknown ETS transform"),
    (["Tx(L1)"], "no joint variable"),
    (["Rz(q1) Ty(L1) Rx(A) Rz(q2)"], "sin(A)"),
    (["Rz(q1) Tx(L1)", "--yaml"], "needs values for L1"),
    (["Rz(q1) Tx(L1)", "--yaml", "-p", "L1=0.5", "-p", "L9=1"], "L9"),
    (["Rz(q1) Tx(L1)", "-p", "L1"], "NAME=VALUE"),
    (["Rz(q1) Tz(q2)", "--planar"], "not a planar transform"),
    (["Rz(q1) Tx(q2)", "--planar"], "element 2 Tx(q2): planar DH"),
    (["/nonexistent/robot.yaml"], "cannot read model file"),
    (["Rz(q1)", "-o", "/nonexistent/dir/out.txt"], "cannot write"),
])
def test_cli_bad_input(argv, message, capsys):
    assert main(["factor", *argv]) == 2
    err = capsys.readouterr().err
    assert "error" in err and message in err


@pytest.mark.parametrize("argv", [[], ["--bogus", "Rz(q1)"], ["Rz(q1)", "--yaml", "--rtb"],
                                  ["models/x.yaml", "--planar"]])
def test_cli_usage_errors_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(["factor", *argv])
    assert e.value.code == 2
    assert "kingen factor: error" in capsys.readouterr().err


def test_cli_help(capsys):
    with pytest.raises(SystemExit) as e:
        main(["factor", "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "usage: kingen factor" in out and "--modified" in out and "--rtb" in out


# ------------------------------------------------------------------ property test

LENGTHS = ["L1", "L2", "-L3", "L4", "2*L5", "L6", "L1+L2", "L3/2", "0.25", "1/3"]
QUARTERS = ["90deg", "-90deg", "180deg", "pi/2", "-pi/2", "pi", "270deg"]
ANGLES = ["0.3", "-1.2", "2.5", "-17.5deg", "30deg", "pi/3", "15deg", "-0.7", "1", "0.05"]


def random_ets(rng: random.Random) -> tuple[str, bool]:
    """A random ETS: 1–8 joints on random axes (revolute or prismatic, some flipped), up to
    three constants between joints and as base prefix and tool suffix; constants are
    named lengths or numbers, rotations by multiples of 90° or arbitrary angles."""
    planar = rng.random() < 0.1
    axes = "xy" if planar else "xyz"

    def const() -> str:
        if rng.random() < 0.5:
            return f"T{rng.choice(axes)}({rng.choice(LENGTHS)})"
        angle = rng.choice(QUARTERS if rng.random() < 0.5 else ANGLES)
        return f"R{'z' if planar else rng.choice('xyz')}({angle})"

    parts = [const() for _ in range(rng.randint(0, 3))]
    for j in range(rng.randint(1, 8)):
        if planar:
            kind = "Rz"
        else:
            kind = ("T" if rng.random() < 0.3 else "R") + rng.choice("xyz")
        parts.append(f"{kind}({'-' if rng.random() < 0.2 else ''}q{j + 1})")
        parts += [const() for _ in range(rng.randint(0, 3))]
    return " ".join(parts), planar


def check_random(seeds: range) -> dict:
    """Factor the random ETS of each seed in both conventions, compare with the ETS at 8
    random points, and round-trip both through the model file format."""
    stats = {"count": 0, "passed": 0, "failures": [], "std": 0.0, "mod": 0.0, "yaml": 0.0}
    for seed in seeds:
        rng = random.Random(seed)
        text, planar = random_ets(rng)
        stats["count"] += 1
        try:
            e = ets(text, planar)
            nrng = np.random.default_rng(seed)
            Q, env = random_point(e, 8, nrng)
            want = ets_fk(e, Q, env)
            values = {k: round(float(nrng.uniform(-1.5, 1.5)), 6) for k in env}
            Qy = nrng.uniform(-math.pi, math.pi, (4, e.n))
            want_y = ets_fk(e, Qy, values)
            if planar:
                want_y = planar3(want_y)
            for conv, key in (("standard", "std"), ("modified", "mod")):
                f = F.factor(e, conv)
                err = float(np.max(np.abs(fact_fk(f, Q, env) - want)))
                stats[key] = max(stats[key], err)
                assert err <= 1e-10, f"{conv}: error {err:.2e}: {f}"
                assert f.structure == e.structure
                # the file as kingen.load_text reads it, evaluated here (kingen.verify.reference
                # does the same for the models below, 20x slower for lack of caching)
                robot = load_text(f.to_yaml("prop", values), f"<{seed}>")
                got = robot_fk(robot, Qy)
                err = float(np.max(np.abs((planar3(got) if planar else got) - want_y)))
                stats["yaml"] = max(stats["yaml"], err)
                assert err <= 1e-10, f"{conv} yaml: error {err:.2e}"
            stats["passed"] += 1
        except Exception as exc:  # collected and reported by the test
            stats["failures"].append((seed, text, f"{type(exc).__name__}: {exc}"))
    return stats


PROPERTY_COUNT = int(os.environ.get("KINGEN_FACTOR_PROPERTY_COUNT", "10000"))


def run_property(count: int, workers: int) -> dict:
    chunks = [range(i, min(i + 250, count)) for i in range(0, count, 250)]
    if workers > 1:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as ex:
            parts = list(ex.map(check_random, chunks))
    else:
        parts = [check_random(c) for c in chunks]
    total = {"count": 0, "passed": 0, "failures": [], "std": 0.0, "mod": 0.0, "yaml": 0.0}
    for p in parts:
        for k in ("count", "passed"):
            total[k] += p[k]
        total["failures"] += p["failures"]
        for k in ("std", "mod", "yaml"):
            total[k] = max(total[k], p[k])
    return total


def test_property_random_ets():
    """≥ 10,000 random ETS strings factor in both conventions, match numerically, and
    survive the --yaml round trip."""
    workers = min(2, os.cpu_count() or 1)
    t0 = time.perf_counter()
    total = run_property(PROPERTY_COUNT, workers)
    dt = time.perf_counter() - t0
    print(f"\nproperty test: {total['passed']}/{total['count']} random ETS passed in "
          f"{dt:.1f} s on {workers} worker(s); max error standard {total['std']:.1e}, "
          f"modified {total['mod']:.1e}, yaml {total['yaml']:.1e}")
    assert total["count"] == PROPERTY_COUNT
    assert not total["failures"], total["failures"][:5]
