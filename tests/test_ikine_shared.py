"""What the IK lowering shares between branches (issue 13, item 2): angle sums and collected
coefficients (`algebraic_trig`), steps that do not depend on a branch sign although their
inputs do (`branch_invariant`). Checked against the numpy reference: every valid row
reproduces its target, and the sharing removes the library calls the geometry says are
redundant."""

from __future__ import annotations

import numpy as np
import pytest

import kingen
from kingen.codegen.lower.ikine import ikine_functions, split_angles
from kingen.kinematics.ikine import algebraic_trig, branch_invariant, branch_mirror
from kingen.kinematics.ikine.solution import numeric_solver, target_of
from kingen.model import sampling
from kingen.verify import ikine, reference

from helpers import load_model

MODELS = ["puma560", "ur5", "irb140", "stanford"]


@pytest.mark.parametrize("name", MODELS)
def test_rewritten_steps_reproduce_every_target(name):
    """The collected, angle-sum form solves what the derived steps solve: every valid row
    reproduces its target through the numpy reference to 1e-10, with as many valid rows
    (random configurations, 20 % of the joints at 0, ±π/2 or π)."""
    robot = load_model(name)
    sol = kingen.solve_ik(robot)
    Q = sampling.with_degenerate(robot, 300, seed=41)
    poses = reference.fkine(robot, Q)
    derived, rewritten = numeric_solver(sol), numeric_solver(algebraic_trig(sol))
    rows = np.array([rewritten(target_of(sol, T)) for T in poses])
    base = np.array([derived(target_of(sol, T)) for T in poses])
    st = ikine.evaluate(sol, Q, rows)
    assert st.max_residual <= 1e-10
    assert st.solutions == int((~np.isnan(base).any(axis=2)).sum())
    assert st.wrong == 0


def _steps(name: str):
    return algebraic_trig(kingen.solve_ik(load_model(name)))


def test_puma_elbow_is_shared_by_the_shoulders():
    """The Puma's elbow angle depends on the squared distance from the shoulder to the
    wrist centre only, the same for both shoulder solutions; q1 does not."""
    sol = _steps("puma560")
    inv = branch_invariant(sol)
    by = {s.symbol.name: inv.get(s.symbol, set()) for s in sol.steps}
    shoulder, elbow = sol.branches.index("shoulder"), sol.branches.index("elbow")
    assert shoulder in by["cq3_a"] and elbow in by["cq3_a"]  # acos argument: no σ at all
    assert shoulder in by["cq3"] and elbow not in by["cq3"]
    assert shoulder not in by["cq1"] and shoulder not in by["sq1"]
    assert elbow not in by["cq2_0"] and shoulder not in by["cq2_0"]
    # joint values are never shared: each branch rounds its own
    assert all(not inv.get(s.symbol) for s in sol.steps if s.joint is not None)
    # |(x, y)| of q2's atan2 is the reach in the arm plane: one norm for all four arms
    assert {shoulder, elbow} <= by["rq2"]


def test_invariance_is_not_claimed_for_a_changing_step():
    """Flipping a sign that turns a step's direction over (cos q4 and sin q4 under the
    wrist flip) is never reported as invariant."""
    for name in ("puma560", "irb140"):
        sol = _steps(name)
        inv = branch_invariant(sol)
        wrist = sol.branches.index("wrist")
        trig4 = [s.symbol for s in sol.steps if s.symbol.name in ("cq4", "sq4")]
        assert len(trig4) == 2
        assert all(wrist not in inv.get(t, set()) for t in trig4)


def test_puma_ikine_calls_what_the_geometry_needs():
    """All 8 Puma solutions: one acos for the two shoulders, one for the elbow of both
    shoulders; one atan2 for the shoulder direction, two for the four q2 (q2 = φa − φb,
    φa of the elbow vector and φb of the arm-plane vector, each mirrored by its branch
    flip: `split_angles`, `branch_mirror`) and q4, q5, q6 for each of the four arms (the
    wrist flip derives the other four rows without library calls); no sin or cos of a
    solved angle. One configuration: q1 as the atan2 of its own cosine
    and sine (`Step.single`: one call for the atan2 + acos the branches share), q3 by
    acos, q2, q4, q5, q6 by atan2."""
    f_all, f_one, _ = ikine_functions(kingen.solve_ik(load_model("puma560")))
    calls = f_all.function_calls()
    assert calls.get("acos", 0) == 2
    assert calls.get("atan2", 0) == 1 + 2 + 4 * 3
    assert "sin" not in calls and "cos" not in calls
    one = f_one.function_calls()
    assert one.get("acos", 0) == 1 and one.get("atan2", 0) == 5


@pytest.mark.parametrize("name", MODELS)
def test_split_angles_are_the_joints(name):
    """θ = φa ± φb of a rotation pair (`split_angles`) is the joint the pair's atan2 gives,
    modulo 2π, in every configuration of 150 random targets (20 % of the joints at 0,
    ±π/2 or π), with the same valid rows."""
    robot = load_model(name)
    sol = algebraic_trig(kingen.solve_ik(robot))
    split, pairs = split_angles(sol)
    if name in ("puma560", "irb140"):
        assert pairs  # q2 of the spherical-wrist arms is a rotation pair
    Q = sampling.with_degenerate(robot, 150, seed=43)
    poses = reference.fkine(robot, Q)
    solve_a, solve_b = numeric_solver(sol), numeric_solver(split)  # printed once, not per pose
    a = np.array([solve_a(target_of(sol, T)) for T in poses])
    b = np.array([solve_b(target_of(sol, T)) for T in poses])
    # a row is valid where every joint is finite (θ is 0 where r is NaN, in a NaN row)
    ok = ~np.isnan(a).any(axis=2)
    assert np.array_equal(ok, ~np.isnan(b).any(axis=2))
    d = (a[ok] - b[ok] + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(d).max() <= 1e-12


def test_puma_q2_angles_are_mirrored_by_the_branch_flips():
    """The Puma's q2 = φa − φb: φa, of the elbow vector (a2 + K, ±W) in the arm plane,
    turns into π − φa under the elbow flip (its x component changes sign, as written), φb,
    of (−z, ∓X), into −φb under the shoulder flip; neither is mirrored by the other sign,
    nor by the wrist."""
    sol = _steps("puma560")
    split, pairs = split_angles(sol)
    mirror = branch_mirror(split, pairs)
    shoulder, elbow = sol.branches.index("shoulder"), sol.branches.index("elbow")
    by = {phi.name: m for phi, m in mirror.items()}
    assert set(by) == {"phiq2_a", "phiq2_b"}
    assert by["phiq2_a"] == {elbow: "pi_minus"}
    assert by["phiq2_b"] == {shoulder: "neg"}
