"""Position class: joints solve the position of a point (3-joint arms, planar 2-joint arms,
and the first joints of every other class) by an equation search."""

from __future__ import annotations

import sympy as sp

from ...model.values import Robot, joint_symbol
from .chain import _Chain, _inv, _prod
from .forms import _Candidate, _chop, _prismatic_candidates, _revolute_candidates, _Samples
from .forms import best as best_candidate
from .solution import FREE_SYMBOLS, IKError, Step


def _position_equations(chain: _Chain, upto: int, w: sp.Matrix, p: sp.Matrix) -> list[sp.Expr]:
    """Equations of ``C0 J1 … J_upto C_upto · w = p`` for every split of the chain."""
    dim = chain.size - 1
    wh = w.col_join(sp.Matrix([1]))
    ph = p.col_join(sp.Matrix([1]))
    eqs: list[sp.Expr] = []
    inv_prefix = _inv(chain.consts[0])
    for s in range(upto + 1):
        if s > 0:
            inv_prefix = _inv(chain.consts[s]) * _inv(chain.mats[s - 1]) * inv_prefix
        lhs = (inv_prefix * ph)[:dim, 0]
        rest = _prod([m for k in range(s + 1, upto + 1)
                      for m in (chain.mats[k - 1], chain.consts[k])], chain.size) * wh
        rhs = rest[:dim, 0]
        eqs += [lhs[i] - rhs[i] for i in range(dim)]
        if s < upto:
            e = chain.joints[s]
            v = (_prod([chain.consts[s + 1]] + [m for k in range(s + 2, upto + 1)
                                                 for m in (chain.mats[k - 1], chain.consts[k])],
                       chain.size) * wh)[:dim, 0]
            eqs.append(sum(x**2 for x in lhs) - sum(x**2 for x in v))
            if e.is_rotation and not chain.planar:
                a = "xyz".index(e.axis)
                eqs.append(lhs[a] - v[a])
                eqs.append(sum(lhs[i]**2 for i in range(3) if i != a)
                           - sum(v[i]**2 for i in range(3) if i != a))
    eqs = [_chop(sp.expand(e)) for e in eqs]
    if any(e.has(*FREE_SYMBOLS) for e in eqs):
        eqs = [_pythagoras(e) for e in eqs]
    return eqs


def _pythagoras(e: sp.Expr) -> sp.Expr:
    """e with sin²x = 1 − cos²x for every angle x in it, so that a norm loses the angles
    it does not depend on (|R(q1)ᵀ p − t|² has q1 only in cos²q1 + sin²q1). Applied to the
    locked chains of the free-joint class only (constants in cos qfree, sin qfree, where
    the shoulder-to-elbow norm needs it): other chains keep the derivation they had."""
    angles = {a.args[0] for a in e.atoms(sp.sin)}
    if not angles:
        return e
    out = sp.expand(e.subs({sp.sin(x) ** 2: 1 - sp.cos(x) ** 2 for x in angles}))
    return _chop(out)


def _solve_position(robot: Robot, chain: _Chain, upto: int, w: sp.Matrix, p: sp.Matrix,
                    steps: list[Step], branches: list[str], sigmas: list[sp.Symbol],
                    samples: _Samples, first: int = 0) -> None:
    """Solve joints first … first + upto − 1 of the robot; `chain` starts at joint `first`
    (a sub-chain whose indices are offset by `first`)."""
    eqs = _position_equations(chain, upto, w, p)
    unknown = set(range(first, first + upto))
    limits = robot.joint_limits()
    while unknown:
        cands: list[_Candidate] = []
        for j in sorted(unknown):
            q = joint_symbol(j)
            others = [joint_symbol(k) for k in unknown if k != j]
            single = [e for e in eqs if e.has(q) and not any(e.has(o) for o in others)]
            if not single:
                continue
            sigma = sp.Symbol(f"sigma{len(sigmas) + 1}", real=True)
            if chain.joints[j - first].is_rotation:
                cands += _revolute_candidates(single, j, q, sigma, samples)
            else:
                cands += _prismatic_candidates(single, j, q, sigma, limits[j][0])
        if not cands:
            names = ", ".join(f"q{k + 1}" for k in sorted(unknown))
            raise IKError(f"no closed form found for {names}: no equation of the chain has "
                          "one of them alone in a solvable form")
        best = best_candidate(cands)
        branch = None
        if best.branch:
            branch = len(sigmas)
            sigmas.append(sp.Symbol(f"sigma{branch + 1}", real=True))
            branches.append(_branch_name(best.joint))
        steps.append(Step(joint_symbol(best.joint), best.expr, best.joint, branch, best.form,
                          split=best.split))
        unknown.discard(best.joint)


def _branch_name(j: int) -> str:
    return {0: "shoulder", 1: "elbow", 2: "elbow"}.get(j, f"joint {j + 1}")
