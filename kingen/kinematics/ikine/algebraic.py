"""Sine and cosine of solved angles computed algebraically from their own formulas."""

from __future__ import annotations

from dataclasses import replace

import sympy as sp
from sympy.core.parameters import distribute
from sympy.simplify.fu import TR10i

from ..guards import acos_clamped, clamp_unit, div_or
from .solution import Solution, Step


def _split_const(e: sp.Expr, sigmas: list[sp.Symbol]) -> tuple[sp.Expr, sp.Expr]:
    """e = core + k with k a number once the branch signs are chosen (0 if none)."""
    terms = sp.Add.make_args(e)
    k = sp.Add(*(t for t in terms if t.free_symbols <= set(sigmas)))
    # not expanded: keep the sums `_collect_trig` collected
    return sp.Add(*(t for t in terms if not t.free_symbols <= set(sigmas))), k


def _latest(e: sp.Expr, rank: dict[sp.Symbol, int]) -> int:
    """Index of the latest solved angle in a sine or cosine's argument (-1 if none)."""
    return max((rank.get(s, -1) for s in e.args[0].free_symbols), default=-1)


def _angle_sum(arg: sp.Expr, rank: dict[sp.Symbol, int]) -> bool:
    """A sum of ± solved angles and constants (whose sine and cosine `_sum_trig` builds)."""
    return all(t.is_number or (t if t.is_Symbol else -t) in rank
               for t in sp.Add.make_args(arg))


def _collect_trig(e: sp.Expr, rank: dict[sp.Symbol, int], depth: int = 0) -> sp.Expr:
    """``e`` with products of sines and cosines merged into those of angle sums
    (``c2 c3 − s2 s3 → cos(q2 + q3)``, sympy's TR10i) and every sum collected over the
    sines and cosines of its latest angle, recursively: the coefficients then depend on
    earlier angles only, so branches that share those angles share the coefficients."""
    if not e.has(sp.sin, sp.cos):
        return e
    if not e.is_Add:
        return e.func(*(_collect_trig(a, rank, depth) for a in e.args))
    e = sp.expand(e)
    merged = _tr10i(e)
    if all(_angle_sum(t.args[0], rank) for t in merged.atoms(sp.sin, sp.cos)):
        e = merged  # not cos(2 q1) and the like, which would cost a libm call
    if not e.is_Add:
        return _collect_trig(e, rank, depth)
    trig = [t for t in e.atoms(sp.sin, sp.cos) if _latest(t, rank) >= 0]
    if not trig:
        return e
    top = max(_latest(t, rank) for t in trig)
    keys = sorted((t for t in trig if _latest(t, rank) == top), key=sp.default_sort_key)
    parts = sp.collect(e, keys, evaluate=False)
    if set(parts) == {sp.S.One}:
        return e
    terms = [_signed(k, _collect_trig(parts[k], rank, depth + 1))
             for k in sorted(parts, key=sp.default_sort_key)]
    # At the top, group only the terms without the latest angle (shared by its
    # branches); a term k·c3·v0 is cheaper with k·v0 shared between c3 and s3 terms.
    # Inside a coefficient, group all: 0.02 (c1 px + s1 py) and 0.43 (c1 px + s1 py).
    latest = [t for t in terms if depth == 0 and any(_latest(x, rank) == top
                                                     for x in t.atoms(sp.sin, sp.cos))]
    rest = [t for t in terms if not any(t is x for x in latest)]
    return sp.Add(*latest, _group_numbers(sp.Add(*rest)))


def _plain_key(t: sp.Expr) -> frozenset | None:
    """The factors of a term other than its number and its sines and cosines (None if
    it has any but rational or float numbers, symbols, and sines and cosines of
    trig-free arguments, to integer powers)."""
    key = []
    for f in sp.Mul.make_args(t):
        if f.is_Rational or f.is_Float:
            continue
        b, x = f.as_base_exp()
        if not x.is_Integer:
            return None
        if isinstance(b, (sp.sin, sp.cos)) and not b.args[0].has(sp.sin, sp.cos):
            continue
        if not b.is_Symbol:
            return None
        key.append((b, x))
    return frozenset(key)


def _tr10i(e: sp.Expr) -> sp.Expr:
    """sympy's TR10i(e), one part of the sum at a time: the terms that share the factors
    besides their number and their sines and cosines (`_plain_key`).

    TR10i merges a pair of terms only when what is left of each after their common
    factor is a product of at most two sines and cosines (or one with a radical), so
    terms of different parts never merge, and a merged term keeps its part; the result
    is TR10i's. It is not its cost: after merging within its groups, TR10i makes a final
    pass over every pair of the whole sum (trig_split on each), quadratic in the terms —
    the 72-term rotation steps of a wrist-first arm with a base and a tool cost 2 s
    of its 12. Falls back to TR10i(e) where a term has another kind of factor."""
    if not e.is_Add:
        return TR10i(e)
    parts: dict[frozenset, list[sp.Expr]] = {}
    for t in e.args:
        key = _plain_key(t)
        if key is None:
            return TR10i(e)
        parts.setdefault(key, []).append(t)
    if len(parts) < 2:
        return TR10i(e)
    return sp.Add(*(TR10i(sp.Add(*terms)) for terms in parts.values()))


def _group_numbers(e: sp.Expr) -> sp.Expr:
    """A sum with the terms that share a numeric factor (up to sign) grouped,
    ``0.43 c1 px + 0.43 s1 py + k → 0.43 (c1 px + s1 py) + k``, so that the same linear
    form under other factors (−0.02 (c1 px + s1 py)) is computed once."""
    groups: dict[sp.Expr, list[sp.Expr]] = {}
    for t in sp.Add.make_args(e):
        num, rest = t.as_coeff_Mul()
        if num.is_Float or num.is_Rational and num not in (1, -1):
            groups.setdefault(abs(num), []).append(rest if num > 0 else -rest)
        else:
            groups.setdefault(sp.S.One, []).append(t)
    if all(len(g) < 2 for k, g in groups.items() if k != 1):
        return e
    out = list(groups.get(sp.S.One, []))
    with distribute(False):
        for k, g in groups.items():
            if k == 1:
                continue
            inner = sp.Add(*g)
            if len(g) > 1 and sp.Add.make_args(inner)[0].could_extract_minus_sign():
                out.append(sp.Mul(-k, sp.Add(*(-t for t in g)), evaluate=False))
            else:
                out.append(sp.Mul(k, inner, evaluate=False) if len(g) > 1 else k * g[0])
        return sp.Add(*out)


def _signed(k: sp.Expr, coef: sp.Expr) -> sp.Expr:
    """k·coef with a negated sum written −(…), so that ``−(c1 r11 + s1 r21)`` shares
    ``c1 r11 + s1 r21`` with the other rows (sympy would distribute the sign)."""
    if coef.is_Add and sp.Add.make_args(coef)[0].could_extract_minus_sign():
        return sp.Mul(-1, k, sp.Add(*(-t for t in sp.Add.make_args(coef))), evaluate=False)
    return k * coef


def _sum_trig(e: sp.Expr, trig: dict[sp.Expr, sp.Expr], steps: list[Step],
              sums: dict[sp.Expr, tuple[sp.Symbol, sp.Symbol]]) -> sp.Expr:
    """sin/cos of a sum of solved angles (±q plus a constant) from the sines and
    cosines of its parts, each sum a named step defined once (2 products and a sum)."""

    def cs(arg: sp.Expr) -> tuple[sp.Expr, sp.Expr] | None:
        if arg.is_number:
            return sp.cos(arg), sp.sin(arg)
        if arg.is_Symbol and sp.cos(arg) in trig:
            return trig[sp.cos(arg)], trig[sp.sin(arg)]
        if (-arg).is_Symbol and sp.cos(-arg) in trig:
            return trig[sp.cos(-arg)], -trig[sp.sin(-arg)]
        if not arg.is_Add:
            return None
        if arg in sums:
            return sums[arg]
        terms = sorted(sp.Add.make_args(arg), key=sp.default_sort_key)
        head, last = cs(sp.Add(*terms[:-1])), cs(terms[-1])
        if head is None or last is None:
            return None
        label = "_".join(sp.sstr(t).replace("-", "m").replace("*", "")
                         for t in terms if not t.is_number)
        c, s = sp.Symbol(f"c_{label}", real=True), sp.Symbol(f"s_{label}", real=True)
        (ch, sh), (cl, sl) = head, last
        steps.extend([Step(c, ch * cl - sh * sl), Step(s, sh * cl + ch * sl)])
        sums[arg] = (c, s)
        return c, s

    def rep(x: sp.Expr) -> sp.Expr:
        got = cs(x.args[0]) if x.args[0].is_Add else None
        if got is None:
            return x
        return got[0] if isinstance(x, sp.cos) else got[1]

    return e.replace(lambda x: isinstance(x, (sp.sin, sp.cos)) and x.args[0].is_Add, rep)


def _unit_signs(e: sp.Expr, sigmas: list[sp.Symbol]) -> sp.Expr:
    """e with |σ| = σ² = 1 for the branch signs: cos(atan2(σ a, σ b)) = σ b / (|σ| r)
    would cost a division per call (and print a double literal in float code)."""
    if not any(e.has(s) for s in sigmas):
        return e
    e = e.xreplace({sp.Abs(s): 1 for s in sigmas}).xreplace({s**2: 1 for s in sigmas})
    if all(f.is_Number or f in sigmas for f in sp.Mul.make_args(e)):
        return e  # k·σ already (simplify returns it as it is, after 0.1 s)
    return sp.simplify(e)


def algebraic_trig(sol: Solution) -> Solution:
    """The same solver with the sine and cosine of every solved angle computed
    algebraically from its own formula instead of calling sin and cos again:
    ``θ = atan2(y, x) + k`` gives ``cos θ, sin θ`` from ``(x, y)/√(x² + y²)`` and
    ``θ = atan2(B, A) + σ acos(u)`` from ``(A, B)/√(A² + B²)`` and ``(u, σ√(1 − u²))``.
    For the first form the joint value itself becomes ``atan2(sin θ, cos θ)`` so that it
    always agrees with the trig values used downstream (also for a zero vector); for the
    second it does so for one configuration (`Step.single`), where that saves the acos."""
    steps: list[Step] = []
    trig: dict[sp.Expr, sp.Expr] = {}
    sums: dict[sp.Expr, tuple[sp.Symbol, sp.Symbol]] = {}
    rank = {st.symbol: n for n, st in enumerate(sol.steps)}

    def rewrite(expr: sp.Expr) -> sp.Expr:
        if trig and expr.has(sp.sin, sp.cos):
            expr = _sum_trig(_collect_trig(expr, rank), trig, steps, sums)
            with distribute(False):  # keep the factors `_group_numbers` made
                expr = expr.xreplace(trig)
        return expr

    for n, st in enumerate(sol.steps):
        expr = rewrite(st.expr)
        split = (tuple(rewrite(e) for e in st.split[:4]) + st.split[4:]
                 if st.split is not None else None)
        q = st.symbol
        used = any(later.expr.has(sp.cos(q)) or later.expr.has(sp.sin(q))
                   for later in sol.steps[n + 1:])
        revolute = st.angle if st.joint is None else sol.robot.structure[st.joint] == "R"
        if not revolute or not used:
            steps.append(Step(st.symbol, expr, st.joint, st.branch, st.form))
            continue
        core, k = _split_const(expr, sol.sigmas)
        name = st.symbol.name
        c_sym, s_sym = sp.Symbol(f"c{name}", real=True), sp.Symbol(f"s{name}", real=True)
        new: list[Step] = []
        if isinstance(core, sp.atan2):
            y, x = core.args
            r = sp.Symbol(f"r{name}", real=True)
            c0, s0 = sp.Symbol(f"c{name}_0", real=True), sp.Symbol(f"s{name}_0", real=True)
            new += [Step(r, sp.sqrt(x**2 + y**2)), Step(c0, div_or(x, r, 1)),
                    Step(s0, div_or(y, r, 0))]
            ck, sk = _unit_signs(sp.cos(k), sol.sigmas), _unit_signs(sp.sin(k), sol.sigmas)
            new += [Step(c_sym, c0 * ck - s0 * sk), Step(s_sym, s0 * ck + c0 * sk)]
            new.append(Step(st.symbol, sp.atan2(s_sym, c_sym), st.joint, st.branch, st.form,
                            st.angle, split=split if k == 0 else None))
        else:
            terms = sp.Add.make_args(core)
            a2 = [t for t in terms if isinstance(t, sp.atan2)]
            ac = [t for t in terms if t.has(acos_clamped)]
            if len(ac) != 1 or len(a2) > 1 or len(terms) != len(a2) + 1:
                steps.append(Step(st.symbol, expr, st.joint, st.branch, st.form))
                continue
            B, A = a2[0].args if a2 else (sp.S.Zero, sp.S.One)  # φ = 0: all in k
            acos = next(iter(ac[0].atoms(acos_clamped)))
            sigma = sp.expand(ac[0] / acos)
            u, tol = acos.args
            r = sp.sqrt(A**2 + B**2)
            cphi, sphi = ((A / r, B / r) if r.is_number else
                          (div_or(A, r, 1), div_or(B, r, 0)))
            ca = sp.Symbol(f"c{name}_a", real=True)
            new.append(Step(ca, clamp_unit(u, tol)))
            # (1 − u)(1 + u), not 1 − u²: exact near u = ±1 (Sterbenz), so sin(acos(u))
            # agrees with the acos the joint value uses even at a double root
            sa = sigma * sp.sqrt(sp.Mul(1 - ca, 1 + ca, evaluate=False))
            ck, sk = _unit_signs(sp.cos(k), sol.sigmas), _unit_signs(sp.sin(k), sol.sigmas)
            c1, s1 = cphi * ca - sphi * sa, sphi * ca + cphi * sa
            new += [Step(c_sym, c1 * ck - s1 * sk), Step(s_sym, s1 * ck + c1 * sk)]
            # the joint value from the same clamped cosine, so that it agrees with
            # (c, s) to the last bit even where u rounds across ±1
            value = (sp.atan2(B, A) if a2 else sp.S.Zero) + sigma * sp.acos(ca) + k
            # one configuration: atan2 of its own (cos θ, sin θ), one call for atan2 + acos
            # (both branches share the atan2 and the acos: keep them for all of them)
            single = sp.atan2(s_sym, c_sym) if a2 else None
            new.append(Step(st.symbol, value, st.joint, st.branch, st.form, single=single))
        steps += new
        trig[sp.cos(q)] = c_sym
        trig[sp.sin(q)] = s_sym
    return replace(sol, steps=steps)
