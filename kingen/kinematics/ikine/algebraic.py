"""Sine and cosine of solved angles computed algebraically from their own formulas."""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from ..guards import acos_clamped, clamp_unit, div_or
from .solution import Solution, Step


def _split_const(e: sp.Expr, sigmas: list[sp.Symbol]) -> tuple[sp.Expr, sp.Expr]:
    """e = core + k with k a number once the branch signs are chosen (0 if none)."""
    k = sum((t for t in sp.Add.make_args(e) if t.free_symbols <= set(sigmas)), sp.S.Zero)
    return sp.expand(e - k), k


def _unit_signs(e: sp.Expr, sigmas: list[sp.Symbol]) -> sp.Expr:
    """e with |σ| = σ² = 1 for the branch signs: cos(atan2(σ a, σ b)) = σ b / (|σ| r)
    would cost a division per call (and print a double literal in float code)."""
    if not any(e.has(s) for s in sigmas):
        return e
    return sp.simplify(e.xreplace({sp.Abs(s): 1 for s in sigmas})
                       .xreplace({s**2: 1 for s in sigmas}))


def algebraic_trig(sol: Solution) -> Solution:
    """The same solver with the sine and cosine of every solved angle computed
    algebraically from its own formula instead of calling sin and cos again:
    ``θ = atan2(y, x) + k`` gives ``cos θ, sin θ`` from ``(x, y)/√(x² + y²)`` and
    ``θ = atan2(B, A) + σ acos(u)`` from ``(A, B)/√(A² + B²)`` and ``(u, σ√(1 − u²))``.
    For the first form the joint value itself becomes ``atan2(sin θ, cos θ)`` so that it
    always agrees with the trig values used downstream (also for a zero vector)."""
    steps: list[Step] = []
    trig: dict[sp.Expr, sp.Expr] = {}
    for n, st in enumerate(sol.steps):
        expr = st.expr.xreplace(trig) if trig else st.expr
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
                            st.angle))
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
            new.append(Step(st.symbol, value, st.joint, st.branch, st.form))
        steps += new
        trig[sp.cos(q)] = c_sym
        trig[sp.sin(q)] = s_sym
    return replace(sol, steps=steps)
