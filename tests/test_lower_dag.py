"""The lowering passes walk expressions as DAGs (issue 13, item 1): each distinct
subexpression once, with the results sympy's own tree walk (`Basic.replace`) gives."""

from __future__ import annotations

import math
import random

import sympy as sp
from sympy.core.parameters import distribute

from kingen.codegen.lower.fkine import angle_sums, dag_replace, fold_constants

q = sp.symbols("q0:6", real=True)


def _reference_fold(e: sp.Expr) -> sp.Expr:
    """fold_constants as it was written before the DAG walk: sympy's tree replace."""
    with distribute(False):
        return sp.sympify(e).replace(
            lambda x: x.is_number and not x.is_Integer and not x.is_Float
            and not isinstance(x, sp.core.numbers.NaN),
            lambda x: sp.Float(x.evalf(30), 30))


def _samples() -> list[sp.Expr]:
    c, s = sp.cos, sp.sin
    shared = c(q[1]) * (sp.sqrt(2) / 2) + s(q[1] + q[2]) * sp.Rational(1, 3)
    with distribute(False):
        return [
            shared * c(q[0]) - shared * s(q[0]) + sp.pi,
            sp.Float(0.4318) * (shared + c(7 * sp.pi / 72)) + sp.Integer(2) * q[3],
            c(q[0] + q[1] + q[2]) * sp.sqrt(3) + s(q[4] - q[5] + sp.pi / 7),
            sp.atan2(shared, q[4] + sp.E) + sp.nan * 0 + sp.Integer(7),
            (shared + 1) ** 2 / (sp.sqrt(5) + q[2]),
        ]


def test_fold_constants_equals_sympy_replace():
    for e in _samples():
        assert fold_constants(e) == _reference_fold(e), e
    # one memo shared over expressions with common parts gives the same as separate walks
    memo: dict = {}
    assert [fold_constants(e, memo) for e in _samples()] == [_reference_fold(e)
                                                             for e in _samples()]


def test_dag_replace_equals_sympy_replace():
    def query(x):
        return isinstance(x, (sp.sin, sp.cos)) and x.args[0].is_Add

    def value(x):
        return sp.Symbol(f"t_{type(x).__name__}_{len(x.args[0].args)}", real=True)

    for e in _samples():
        assert dag_replace(e, query, value, {}) == e.replace(query, value), e


def _doubling(depth: int) -> sp.Expr:
    """x_{k+1} = ((x_k + sqrt(2)/2)·cos(u_k) + (x_k + 1/3)·sin(u_k))/2 with
    u_k = q_{k mod 6} + q_{k+1 mod 6}: 2^depth paths, ~10·depth distinct nodes, bounded."""
    x: sp.Expr = q[0]
    with distribute(False):
        for k in range(depth):
            u = q[k % 6] + q[(k + 1) % 6]
            x = ((x + sp.sqrt(2) / 2) * sp.cos(u) + (x + sp.Rational(1, 3)) * sp.sin(u)) / 2
    return x


def test_walks_visit_each_distinct_node_once():
    depth = 24  # 2^24 paths through the sums: a tree walk visits millions of nodes
    e = _doubling(depth)
    calls = [0]

    def query(x):
        calls[0] += 1
        return False

    with distribute(False):  # as the lowering passes run it (the chain was built so)
        dag_replace(e, query, lambda x: x, {})
    assert calls[0] <= 12 * depth
    folded = fold_constants(e)
    seen: set = set()  # the distinct nodes of the result (`has` would walk the tree)
    dag_replace(folded, lambda x: seen.add(x) or False, lambda x: x, {})
    assert sp.sqrt(2) not in seen and sp.Rational(1, 3) not in seen
    assert sorted(float(x) for x in seen if isinstance(x, sp.Float)) == [1 / 3, 0.5, 2 ** -0.5]
    out, defs = angle_sums([folded])
    assert len(defs) == 2 * 6  # c and s of the six distinct sums q_k + q_{k+1}


def _evaluate(e: sp.Expr, point: dict, memo: dict) -> float:
    """e at `point` in floats, each distinct node once (independent of kingen's walks)."""
    if e in memo:
        return memo[e]
    if e.is_Symbol:
        v = point[e]
    elif e.is_Number:
        v = float(e)
    else:
        a = [_evaluate(x, point, memo) for x in e.args]
        if e.is_Add:
            v = math.fsum(a)
        elif e.is_Mul:
            v = math.prod(a)
        elif e.is_Pow:
            v = a[0] ** a[1]
        else:
            v = {sp.cos: math.cos, sp.sin: math.sin}[e.func](*a)
    memo[e] = v
    return v


def test_angle_sums_on_a_dag_keep_the_value():
    """Numerically: the named products of the parts, evaluated in order, give the
    original expression at random configurations (20 % of joints at 0, ±π/2, π)."""
    e = _doubling(30)
    folded = fold_constants(e)
    (out,), defs = angle_sums([folded])
    rng = random.Random(4)
    for _ in range(20):
        point = {s: (rng.choice([0.0, math.pi / 2, -math.pi / 2, math.pi])
                     if rng.random() < 0.2 else rng.uniform(-math.pi, math.pi)) for s in q}
        values = dict(point)
        for sym, d in defs:  # each definition uses only those before it
            values[sym] = _evaluate(d, values, {})
        got = _evaluate(out, values, {})
        want = _evaluate(e, point, {})
        assert abs(got - want) <= 1e-12 * max(1.0, abs(want)), (got, want)
