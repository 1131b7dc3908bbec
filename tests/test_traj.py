"""kingen.traj against the textbook's definitions (boundary conditions, continuity,
segment timing), IK along paths, and the notebook conveniences (robot.q, shipped models,
rich display, quick check)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp

import kingen
from kingen import traj
from kingen.kinematics import display
from kingen.kinematics.display import readable
from kingen.model.parse import shipped_models
from kingen.verify import check, reference

from helpers import ROOT


def _finite_difference(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.gradient(x, t, axis=0)


@pytest.mark.parametrize("qd", [(0.0, 0.0), (0.5, -1.0)])
def test_quintic_boundary_values_and_derivatives(qd):
    t = np.linspace(0, 2.0, 2001)
    tr = traj.quintic(0.3, -1.2, t, *qd)
    assert tr.q[0] == pytest.approx(0.3, abs=1e-15) and tr.q[-1] == pytest.approx(-1.2)
    assert (tr.qd[0], tr.qd[-1]) == pytest.approx(qd, abs=1e-12)
    assert (tr.qdd[0], tr.qdd[-1]) == pytest.approx((0, 0), abs=1e-12)
    # qd and qdd are the derivatives of q
    assert np.abs(_finite_difference(t, tr.q) - tr.qd)[1:-1].max() < 1e-5
    assert np.abs(_finite_difference(t, tr.qd) - tr.qdd)[1:-1].max() < 1e-4


def test_jtraj_steps_and_joints():
    tr = traj.jtraj([0, 1, -1], [1, 1, 2], 11)
    assert tr.q.shape == (11, 3) and tr.t[-1] == 1.0
    assert np.allclose(tr.q[0], [0, 1, -1]) and np.allclose(tr.q[-1], [1, 1, 2])
    assert np.allclose(tr.q[:, 1], 1)  # no motion: constant
    # symmetric: q(1/2) is the midpoint
    assert np.allclose(tr.q[5], [0.5, 1, 0.5])
    with pytest.raises(ValueError):
        traj.jtraj([0, 1], [1], 10)


def test_trapezoidal_profile():
    tr = traj.trapezoidal(0.0, 1.0, 51)  # t = 0 … 50
    tf = 50.0
    V = 1.5 / tf
    assert tr.q[0] == 0 and tr.q[-1] == pytest.approx(1.0, abs=1e-15)
    assert tr.qd.max() == pytest.approx(V)
    assert tr.qd[0] == 0 and tr.qd[-1] == pytest.approx(0, abs=1e-15)
    # three phases: +a, 0, -a, with the blend time tb = (q0 - qf + V tf) / V
    tb = (0 - 1 + V * tf) / V
    a = V / tb
    assert set(np.round(tr.qdd, 12)) == {round(a, 12), 0.0, round(-a, 12)}
    assert np.abs(_finite_difference(tr.t, tr.q) - tr.qd)[1:-1].max() < 2 * a
    with pytest.raises(ValueError, match="too small"):
        traj.trapezoidal(0, 1, 51, V=0.01)
    with pytest.raises(ValueError, match="too large"):
        traj.trapezoidal(0, 1, 51, V=0.05)
    assert np.all(traj.trapezoidal(2, 2, 5).q == 2)


def test_mtraj_applies_the_profile_per_joint():
    tr = traj.mtraj(traj.trapezoidal, [0, 1], [1, -1], 21)
    assert tr.q.shape == (21, 2)
    assert np.allclose(tr.q[:, 0], traj.trapezoidal(0, 1, 21).q)
    assert np.allclose(tr.q[:, 1], traj.trapezoidal(1, -1, 21).q)


def test_mstraj_timing_continuity_and_corners():
    via = np.array([[0, 0], [1, 0], [1, 2], [0, 2]], float)
    dt, tacc = 0.02, 0.2
    tr = traj.mstraj(via, dt, tacc, qdmax=[1.0, 1.0])
    # the toolbox's segment times: taccx + the slowest joint's |Δq|/qdmax in whole dt
    # (taccx = tacc/2 for the first segment): 1.1, 2.2, 1.2 s; they add up to the length
    T = np.array([0.1 + 1.0, 0.2 + 2.0, 0.2 + 1.0])
    assert tr.t[-1] == pytest.approx(T.sum()) and len(tr) == round(T.sum() / dt)
    assert np.allclose(np.diff(tr.t), dt) and tr.t[0] == pytest.approx(dt)
    # via points are passed (virtually) at: start + half a blend, then the segment
    # times, the first and last shortened by half a blend
    spacing = T - [0.1, 0, 0.1]
    assert np.allclose(tr.arrive, 0.1 + np.cumsum(spacing))
    assert np.allclose(tr.q[-1], via[-1]) and np.allclose(tr.qd[-1], 0)
    v1 = (via[1] - via[0]) / spacing[0]
    assert np.allclose(tr.q[0], via[0] + v1 / tacc / 2 * dt ** 2)  # one step from rest
    # velocity is continuous: no step larger than acceleration × dt
    assert np.abs(np.diff(tr.qd, axis=0)).max() <= np.abs(tr.qdd).max() * dt + 1e-12
    # speeds stay within qdmax; the corner is cut by Δv·tacc/8 at the via time
    assert np.abs(tr.qd).max() <= 1.0 + 1e-12
    v1, v2 = (via[1] - via[0]) / spacing[0], (via[2] - via[1]) / spacing[1]
    k = int(round(tr.arrive[0] / dt)) - 1
    assert tr.t[k] == pytest.approx(tr.arrive[0])
    assert np.allclose(tr.q[k], via[1] + (v2 - v1) * tacc / 8, atol=1e-12)
    assert np.abs(_finite_difference(tr.t, tr.q) - tr.qd)[1:-1].max() < 0.11
    # given segment times
    tr2 = traj.mstraj(via, dt, tacc, tsegment=[1, 1, 1])
    assert tr2.t[-1] == pytest.approx(3)
    with pytest.raises(ValueError):
        traj.mstraj(via, dt, tacc, tsegment=[1, 1])
    with pytest.raises(ValueError, match="too short for blends"):
        traj.mstraj(via, dt, tacc, tsegment=[0.2, 0.1, 1])


def _rotz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_ctraj_straight_line_and_slerp():
    T0, T1 = np.eye(4), np.eye(4)
    T1[:3, :3], T1[:3, 3] = _rotz(2.0), [1, 2, 3]
    s = np.linspace(0, 1, 11)
    Ts = traj.ctraj(T0, T1, s)
    for si, T in zip(s, Ts, strict=True):
        assert np.allclose(T[:3, 3], si * np.array([1, 2, 3]))
        assert np.allclose(T[:3, :3], _rotz(2.0 * si))  # slerp about z: angle linear in s
        assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3))
    Ts = traj.ctraj(T0, T1, 20)  # a trapezoidal profile
    assert np.allclose(Ts[0], T0) and np.allclose(Ts[-1], T1)


def test_ikine_path_follows_a_line_through_the_wrist_singularity():
    """The Puma on a straight line that crosses q5 = 0 (the wrist singularity): the
    closed form, nearest solution each step, unwrapped; FK(q) is the path, and no joint
    jumps although ikine_config would flip q4/q6 by π there."""
    robot = kingen.load("puma560")
    q0 = np.array([0.2, 0.6, 2.6, 0.4, -0.3, 0.1])
    q1 = np.array([0.5, 0.8, 2.3, 0.4, 0.3, 0.1])
    Q = traj.jtraj(q0, q1, 200).q
    Ts = reference.fkine(robot, Q)
    ps = traj.ikine_path(robot, Ts, q0, max_step=0.2)
    assert ps.method == "closed form" and ps.ok, ps.failed
    assert np.abs(reference.fkine(robot, ps.q) - Ts).max() < 1e-12
    assert np.abs(np.diff(ps.q, axis=0)).max() < 0.2


@pytest.mark.parametrize("name, method", [("panda", "closed form"),
                                          ("baxter_left", "numerical")])
def test_ikine_path_for_a_redundant_arm(name, method):
    """The Panda's free-joint closed form holds joint 7 at its start value; Baxter has no
    closed form (the numerical IK, seeded from the previous step)."""
    robot = kingen.load(name)
    q0 = np.array([0.1, -0.3, 0.2, -2.0, 0.1, 1.8, 0.5])
    T0 = reference.fkine(robot, q0)[0]
    T1 = T0.copy()
    T1[:3, 3] += [0.05, -0.05, 0.05]
    Ts = traj.ctraj(T0, T1, 30)
    ps = traj.ikine_path(robot, Ts, q0)
    assert ps.method == method and ps.ok, ps.failed
    assert np.abs(reference.fkine(robot, ps.q) - Ts).max() < 1e-10
    assert np.abs(np.diff(ps.q, axis=0)).max() < 0.1
    if method == "closed form":
        assert np.all(ps.q[:, 6] == q0[6])


def test_ikine_path_reports_unreachable_steps():
    robot = kingen.load("puma560")
    T = np.eye(4)
    T[:3, 3] = [3, 0, 0]
    ps = traj.ikine_path(robot, np.array([T]), np.zeros(6))
    assert not ps.ok and ps.failed == [(0, "no solution (unreachable)")]


# ---------------------------------------------------------------- notebook conveniences

def test_robot_q_substitutes():
    robot = kingen.load("puma560")
    T = kingen.fkine_sym(robot)
    q = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    got = np.array(T.subs(dict(zip(robot.q, q, strict=True))), dtype=float)
    assert np.abs(got - reference.fkine(robot, q)[0]).max() < 1e-12


def test_shipped_models_load_by_name():
    names = shipped_models()
    assert {"puma560", "ur5", "panda", "so101"} <= set(names)
    assert kingen.load("puma560").fingerprint() == kingen.load(
        "models/puma560.yaml").fingerprint()
    with pytest.raises(kingen.ModelError, match="cannot read model file"):
        kingen.load("no_such_model")


def test_short_reprs_and_rich_display():
    robot = kingen.load("puma560")
    assert repr(robot) == "Robot('puma560', RRRRRR, standard DH, 6 joints)"
    html = robot._repr_html_()
    assert html.count("<tr>") == 7 and "<td>0.4318</td>" in html
    latex = robot._repr_latex_()
    assert latex.startswith("$$\\begin{array}{ccccccc}") and "\\frac{\\pi}{2}" in latex
    sol = kingen.solve_ik(robot)
    assert repr(sol) == "Solution(puma560: spherical wrist, 8 solutions, 15 steps)"
    text = sol._repr_latex_()
    assert "10^{-300}" not in text and "1.0 px" not in text
    assert "\\frac{3}{20 \\sqrt{p_{x}^{2} + p_{y}^{2}}}" in text  # 0.15 exact, guard gone
    f = kingen.convert(robot, "modified")
    assert repr(f).startswith("Factorisation(modified DH, RRRRRR, 6 links: ")
    assert f._repr_html_().startswith("<pre>modified DH")


def _parse_back(text: str) -> sp.Expr:
    """sympy's own LaTeX parser on displayed LaTeX. Its grammar has no atan2: the one
    operator name kingen prints is read as a two-argument function, then made atan2."""
    from sympy.parsing.latex import parse_latex

    e = parse_latex(text.replace("\\operatorname{atan2}", "A_{2}"), backend="antlr")
    e = e.replace(lambda x: isinstance(x, sp.Function) and str(x.func) == "A_{2}",
                  lambda x: sp.atan2(*x.args))
    return e.xreplace({sp.Symbol("pi"): sp.pi})  # its \\pi is a symbol named pi


def _same_value(parsed: sp.Expr, expr: sp.Expr, rng: np.random.Generator) -> None:
    # the parser names symbols as printed (p_{x}, sigma_{1}): print and parse each one
    names = {s: _parse_back(display.latex(s)) for s in expr.free_symbols}
    compared = 0
    for _ in range(200):  # values in the guarded functions' domains (acos of |u| ≤ 1)
        env = {s: float(rng.choice([-1.0, 1.0])) if s.name.startswith("sigma")
               else float(rng.uniform(-0.6, 0.6)) for s in expr.free_symbols}
        want = complex(sp.N(expr.subs(env)))
        if want != want:
            continue
        got = complex(sp.N(parsed.subs({names[s]: v for s, v in env.items()})))
        assert abs(got - want) <= 1e-6 * max(1.0, abs(want))  # 6-digit decimals
        compared += 1
        if compared == 5:
            return
    raise AssertionError(f"no sample inside the domain of {expr}")


@pytest.mark.parametrize("name", ["puma560", "planar2r", "planar3r", "stanford"])
def test_displayed_latex_parses_back_to_the_same_values(name):
    """Each displayed IK step, and the robot's table cells, read back by sympy's LaTeX
    parser give the same numbers as the readable expressions they were printed from."""
    robot = kingen.load(name)
    sol = kingen.solve_ik(robot)
    rng = np.random.default_rng(7)
    lines = sol.latex(readable=True)
    assert len(lines) == len(sol.steps)
    for line, step in zip(lines, sol.steps, strict=True):
        lhs, rhs = line.split(" = ", 1)
        assert _parse_back(lhs) == _parse_back(display.latex(
            step.symbol if step.joint is None else robot.q[step.joint]))
        _same_value(_parse_back(rhs), readable(step.expr), rng)
    body = robot._repr_latex_().removeprefix("$$").removesuffix("$$")
    rows = body.split("}", 1)[1].removesuffix("\\end{array}").split(" \\\\ ")[1:]
    if robot.convention == "ets":  # k, Rz(arg), joint: the argument parses back
        assert len(rows) == len(robot.chain)
        for row, e in zip(rows, robot.chain, strict=True):
            transform = row.split(" & ")[1]
            assert transform.startswith(f"\\mathrm{{{e.kind}}}(")
            _same_value(_parse_back(transform.split("(", 1)[1][:-1]), e.argument(), rng)
        return
    _, table = robot.table_rows()
    assert len(rows) == len(table) == robot.n
    for row, raw in zip(rows, table, strict=True):
        for cell, value in zip(row.split(" & ")[1:], raw[1:], strict=True):
            if cell not in ("R", "P"):
                _same_value(_parse_back(cell), sp.sympify(value), rng)


def test_readable_keeps_the_value_and_drops_guards():
    px = sp.Symbol("px")
    e = sp.acos(sp.Float(0.15) / (sp.sqrt(sp.Float(1.0) * px ** 2) + sp.Float(1e-300))) \
        + sp.Float(1.5707963267948966) + sp.Float(2.67870768950383) * px
    r = readable(e)
    assert r.atoms(sp.Float) == {sp.Float("2.67871", 6)}
    assert r.has(sp.pi / 2)
    assert abs(float((r - e).subs(px, 0.7))) < 1e-5


def test_quick_check_samples():
    robot = kingen.load("planar2r")
    files = kingen.generate(robot, ["python"])
    report = check.check(robot, files, kingen.closed_form(robot), samples=20)
    assert report.ok
    fk = [r for r in report.rows if r.function == "fkine_batch"]
    assert fk[0].samples == 20 + len(robot.configs)
    ik = [r for r in report.rows if r.function == "ikine_num_batch"]
    assert ik[0].samples == 10 * fk[0].samples


def test_mstraj_reproduces_the_textbooks_walking_cycle():
    """The walker's foot cycle: segment times (0, 3, 0.25, 0.5, 0.25), dt = 0.01 s, no
    blend: 400 points over 4 s, the stance (z = zd) for 3/4 of the cycle."""
    xf, xb, y, zu, zd = 50, -50, 50, 20, 50
    path = np.array([[xf, y, zd], [xb, y, zd], [xb, y, zu], [xf, y, zu], [xf, y, zd]]) * 1e-3
    tr = traj.mstraj(path, 0.01, 0, tsegment=[0, 3, 0.25, 0.5, 0.25], q0=path[0])
    assert len(tr) == 400 and tr.t[-1] == pytest.approx(4.0)
    assert np.all(tr.q[tr.t <= 3, 2] == zd * 1e-3) and tr.q[tr.t > 3.1, 2].min() < zd * 1e-3
    assert np.allclose(tr.arrive, [0, 3, 3.25, 3.75, 4])


def test_mstraj_reproduces_the_textbooks_letter_timing():
    """The letter B (Hershey rowmans, 0.84 high, scaled by 0.25, lifted to z = 0.2
    between strokes) at qdmax 0.5, dt 0.02 s, tacc 0.2 s: 487 points, 9.74 s."""
    fonts = pytest.importorskip("HersheyFonts")  # a test extra: always installed by CI
    font = fonts.HersheyFonts()
    font.load_default_font("rowmans")
    strokes: list[list] = []
    for a, b in font.lines_for_text("B"):
        if strokes and strokes[-1][-1] == a:
            strokes[-1].append(b)
        else:
            strokes.append([a, b])
    lo = np.array([p for s in strokes for p in s], float).min(axis=0)
    points: list[list[float]] = []
    for s in strokes:
        xy = (np.array(s, float) - lo) * 0.04 * 0.25
        if points:
            points.append([*points[-1][:2], 0.2])
        points += [[x, y, 0.0] for x, y in xy]
    P = np.array(points)
    tr = traj.mstraj(P[1:], 0.02, 0.2, qdmax=[0.5, 0.5, 0.5], q0=P[0])
    assert len(tr) == 487 and tr.t[-1] == pytest.approx(9.74)


def test_ikine_path_follows_a_circle():
    """A horizontal circle of radius 0.1 m at constant orientation, 200 steps: the Puma's
    closed form, nearest solution each step; FK(q) is the circle, no joint jumps."""
    robot = kingen.load("puma560")
    q0 = np.array([0.3, 0.7, 2.7, 0.2, 0.6, 0.1])
    T0 = reference.fkine(robot, q0)[0]
    a = np.linspace(0, 2 * np.pi, 200)
    Ts = np.broadcast_to(T0, (len(a), 4, 4)).copy()
    Ts[:, 0, 3] += 0.1 * (np.cos(a) - 1)
    Ts[:, 1, 3] += 0.1 * np.sin(a)
    ps = traj.ikine_path(robot, Ts, q0, max_step=0.1)
    assert ps.ok, ps.failed
    assert np.abs(reference.fkine(robot, ps.q) - Ts).max() < 1e-12
    assert np.abs(ps.q[-1] - ps.q[0]).max() < 1e-9  # back where it started: no branch change


def test_short_reprs_of_the_value_classes():
    robot = kingen.load("puma560_ets")
    assert repr(robot.chain.ets[1]) == "ET(Rz(q1))"
    assert repr(kingen.parse_ets("Rz(q1) Tx(0.5)")) == "ETS('Rz(q1) Tx(0.5)')"


RTB = json.loads((ROOT / "tests" / "data" / "rtb" / "traj.json").read_text())


@pytest.mark.parametrize("name", ["quintic_rest", "quintic_vel", "trapezoidal",
                                  "trapezoidal_V"])
def test_scalar_profiles_match_roboticstoolbox(name):
    """quintic and trapezoidal against roboticstoolbox-python 1.5.0's, stored by
    tests/data/rtb/make.py for the same inputs (times given: for a number of steps the
    toolbox's quintic counts time in steps, kingen's normalises it to [0, 1])."""
    ref = RTB[name]
    t = np.array(ref["t"])
    if name == "quintic_rest":
        tr = traj.quintic(0.3, -1.2, 51)
    elif name == "quintic_vel":
        tr = traj.quintic(0.3, -1.2, t, qd0=0.5, qdf=-1.0)
    elif name == "trapezoidal":
        tr = traj.trapezoidal(0.2, 1.7, 61)
    else:
        tr = traj.trapezoidal(0.2, 1.7, t, V=0.8)
    assert np.allclose(tr.t, t, rtol=0, atol=1e-15)
    for k in ("q", "qd"):
        assert np.abs(getattr(tr, k) - np.array(ref[k])).max() < 1e-13, k
    # a trapezoid's acceleration jumps where its phases meet: there the two take
    # different one-sided values; compare it inside the phases
    qdd = np.array(ref["qdd"])
    inside = np.ones(len(t), bool)
    if name.startswith("trapezoidal"):
        inside = np.r_[True, np.diff(qdd) == 0] & np.r_[np.diff(qdd) == 0, True]
        assert inside.sum() >= len(t) - 4
    assert np.abs(tr.qdd - qdd)[inside].max() < 1e-13


def test_jtraj_matches_roboticstoolbox():
    ref = RTB["jtraj"]
    tr = traj.jtraj([0.1, -0.4, 1.2], [1.0, 0.6, -0.3], np.array(ref["t"]),
                    [0.2, 0, -0.1], [0, 0.3, 0])
    for k in ("q", "qd", "qdd"):
        assert np.abs(getattr(tr, k) - np.array(ref[k])).max() < 1e-13, k


def test_mstraj_walker_matches_roboticstoolbox():
    ref = RTB["walker"]
    path = np.array(ref["path"])
    tr = traj.mstraj(path, 0.01, 0, tsegment=[0, 3, 0.25, 0.5, 0.25], q0=path[0])
    # the same samples; the toolbox stamps them 0, dt, …, kingen dt, 2·dt, … the end
    assert len(tr) == len(ref["t"]) == 400
    assert np.allclose(tr.t, np.array(ref["t"]) + 0.01, rtol=0, atol=1e-12)
    assert np.abs(tr.q - np.array(ref["q"])).max() < 1e-15


def test_ctraj_matches_roboticstoolbox():
    ref = RTB["ctraj"]
    Ts = traj.ctraj(np.array(ref["T0"]), np.array(ref["T1"]), 11)
    assert np.abs(Ts - np.array(ref["T"])).max() < 1e-14
