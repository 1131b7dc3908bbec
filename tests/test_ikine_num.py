"""Numerical inverse kinematics (issue 5): the generated Levenberg-Marquardt solver in C,
scalar Python and numpy, for every model in models/.

Solutions are judged with kingen's independent numpy reference FK, never with the
generated FK the solver used. The code under test is the committed generated/<name>/
(built as in test_jacobian). The 10,000-target success rates per model are measured by
`kingen MODEL --check` and bench/ikine_num_bench.py; here fewer targets keep this fast.
"""

from __future__ import annotations

import functools
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from test_jacobian import GENERATED, NAMES, built

import kingen
from kingen.codegen.lower.ikine_num import (
    CONVERGED,
    FLOAT_DEFAULTS,
    INVALID_INPUT,
    ITERATION_LIMIT,
    SINGULAR,
)
from kingen.model import sampling
from kingen.verify import harness, ikine_num, jacobian, reference

from helpers import ROOT

TOL = 1e-12  # the default tolerance on the residual
REPRODUCE = 1e-10  # converged solutions reproduce their target (reference FK)
STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion",
          "-Wdouble-promotion", "-Wstrict-prototypes", "-Wmissing-prototypes", "-Werror"]
MIN_RATE = {"C": 0.97, "Python/numpy": 0.97}  # of 300 random reachable targets


def txyz(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def rot(axis: str, a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    i = "xyz".index(axis)
    j, k = (i + 1) % 3, (i + 2) % 3
    R = np.eye(4)
    R[j, j], R[j, k], R[k, j], R[k, k] = c, -s, s, c
    return R


def reproduce_error(robot, q, T, mask=None) -> float:
    return float(ikine_num.pose_error(robot, reference.fkine(robot, q), T, mask)[0])


def within_limits(robot, q) -> bool:
    lim = np.array(robot.joint_limits())
    if robot.qlim:
        return bool(np.all(q >= lim[:, 0]) and np.all(q <= lim[:, 1]))
    rev = np.array([c == "R" for c in robot.structure])
    return bool(np.all(np.abs(np.asarray(q)[rev]) <= math.pi))


@pytest.mark.parametrize("name", NAMES)
def test_random_reachable_targets(name):
    """300 targets (reference FK of random q within the limits) from random starts, in C
    and numpy; 5 in scalar Python. Converged means: residual ≤ tol, the target reproduced
    within 1e-10 by the reference FK, q within the joint limits."""
    b = built(name)
    robot = b.robot
    _, T, Q0 = ikine_num.random_targets(robot, 300, seed=11)
    solve = ikine_num.c_solver(b)
    res = [solve(t, q0) for t, q0 in zip(T, Q0, strict=True)]
    st, qs, rs, its = b.py.ikine_num_batch(T, Q0)
    batch = list(zip(st.tolist(), qs, rs.tolist(), its.tolist(), strict=True))
    scalar = [b.py.ikine_num(t.tolist(), q0.tolist()) for t, q0 in zip(T[:5], Q0[:5],
                                                                          strict=True)]
    for lang, out, count in (("C", res, 300), ("Python/numpy", batch, 300),
                             ("Python", scalar, 5)):
        stats = ikine_num.summary(out, T[:count], robot)
        assert stats["error"] <= REPRODUCE, (lang, stats)
        assert stats["converged"] >= MIN_RATE.get(lang, 0.8), (lang, stats)
        for s, q, r, *_ in out:
            assert s in (CONVERGED, ITERATION_LIMIT, SINGULAR)
            assert np.all(np.isfinite(q)) and within_limits(robot, np.asarray(q))
            assert (r <= TOL) == (s == CONVERGED)
    # the scalar Python is the C algorithm: same status, iterations and solution
    for c, p in zip(res[:5], scalar, strict=True):
        assert c[0] == p[0] and c[3] == p[3]
        np.testing.assert_allclose(c[1], p[1], rtol=0, atol=1e-12)


def test_puma_qn_from_zero():
    """The reference document: from q0 = 0 the solver finds (0, -0.8335, 0.0940, 0,
    -0.8312, 0) for fkine(qn). That q2 is below the model's limit (-45 deg); without
    limits kingen finds it. With them the attempt from q0 cannot reach it, and the first
    restart starts from the closed-form solution nearest q0 within the limits: the
    document's qn = (0, π/4, π, 0, π/4, 0) itself, q3 taken -2π (within limits), in C and
    in Python."""
    b = built("puma560")
    robot = b.robot
    T = reference.fkine(robot, robot.config_values("qn"))[0]
    for solve in (ikine_num.c_solver(b, use_limits=0),
                  lambda t, q0: b.py.ikine_num(t.tolist(), q0.tolist(), use_limits=False)):
        s, q, r, *_ = solve(T, np.zeros(6))
        assert s == CONVERGED and r <= TOL
        np.testing.assert_allclose(q, (0, -0.8335, 0.0940, 0, -0.8312, 0), atol=5e-5)
        assert reproduce_error(robot, q, T) <= REPRODUCE
    qn = np.array([0, math.pi / 4, math.pi - 2 * math.pi, 0, math.pi / 4, 0])
    for solve in (ikine_num.c_solver(b),
                  lambda t, q0: b.py.ikine_num(t.tolist(), q0.tolist()) + (None,)):
        s, q, r, its, attempts = solve(T, np.zeros(6))
        assert s == CONVERGED and within_limits(robot, np.asarray(q))
        assert reproduce_error(robot, q, T) <= REPRODUCE
        np.testing.assert_allclose(q, qn, atol=1e-9)
        assert attempts in (2, None)


@pytest.mark.parametrize("name, cases", [("puma560_ets", (109, 321, 394, 444, 514)),
                                         ("irb140", (276, 651, 930))])
def test_closed_form_seeds_at_the_workspace_edge(name, cases):
    """Targets of bench/ikine_num_bench.py (seed 2024) that every one of the 51 attempts
    from random starts failed before the restarts were seeded by the closed form (nearly
    stretched, singular arms at the edge of the joint-limited workspace, status
    SINGULAR): now converged in C and Python (same iterations), the target reproduced by
    the reference FK within 1e-10, q within the limits."""
    b = built(name)
    robot = b.robot
    _, T, Q0 = ikine_num.random_targets(robot, 10_000, seed=2024)  # the bench's set
    solve = ikine_num.c_solver(b)
    for k in cases:
        s, q, r, its, attempts = solve(T[k], Q0[k])
        assert s == CONVERGED and r <= TOL and within_limits(robot, q), (k, s, r, attempts)
        assert reproduce_error(robot, q, T[k]) <= REPRODUCE
        py = b.py.ikine_num(T[k].tolist(), Q0[k].tolist())
        assert py[0] == CONVERGED and py[3] == its
        np.testing.assert_allclose(py[1], q, rtol=0, atol=1e-12)


def test_cobra_masked_target():
    """SCARA, T = Txyz(0.4, -0.3, 0.2) RPY(30, 40, 160 deg), mask [1 1 1 0 0 1]: the
    position is reached with the document's q1 q2 q3 (-0.1110, -1.1760, 0.1870); roll and
    pitch are ignored. The yaw depends on the rotation-error definition: with the
    world-frame angle-axis error (this solver's, and roboticstoolbox-python's ikine_LM)
    the masked rz error vanishes at q4 = 0.3313 for R = Rz(160) Ry(40) Rx(30); the
    document's q4 = -0.8916 belongs to the 'xyz' RPY order (the next test)."""
    b = built("cobra600")
    robot = b.robot
    T = txyz(0.4, -0.3, 0.2) @ rot("z", math.radians(160)) @ rot("y", math.radians(40)) \
        @ rot("x", math.radians(30))
    mask = [1, 1, 1, 0, 0, 1]
    for solve in (ikine_num.c_solver(b, mask=mask),
                  lambda t, q0: b.py.ikine_num(t.tolist(), q0.tolist(), mask=mask)):
        s, q, r, *_ = solve(T, np.zeros(4))
        assert s == CONVERGED and r <= TOL
        np.testing.assert_allclose(q[:3], (-0.1110, -1.1760, 0.1870), atol=5e-5)
        assert reproduce_error(robot, q, T, mask) <= REPRODUCE
        Tq = reference.fkine(robot, q)[0]
        np.testing.assert_allclose(Tq[:3, 3], (0.4, -0.3, 0.2), atol=1e-12)
        np.testing.assert_allclose(q[3], 0.3313, atol=5e-5)
    st, Q, R, _ = b.py.ikine_num_batch(T[None], np.zeros((1, 4)), mask=mask)
    assert st[0] == CONVERGED and reproduce_error(robot, Q[0], T, mask) <= REPRODUCE


BAXTER_T = txyz(0.8, 0.2, -0.2) @ rot("y", math.pi)
BAXTER_DOC_Q = (0.0895, -0.0464, -0.4259, 0.6980, -0.4248, 1.0179, 0.2998)


def test_baxter_minimum_norm():
    """Redundant 7R arm, T = Txyz(0.8, 0.2, -0.2) Ry(π) from q0 = 0 with the minimum-norm
    phase: converged, and q has no component left in the null space of J (a stationary
    point of |q| on the self-motion manifold); smaller than without the phase."""
    b = built("baxter_left")
    robot = b.robot
    plain = ikine_num.c_solver(b)(BAXTER_T, np.zeros(7))
    for solve in (ikine_num.c_solver(b, min_norm=1.0),
                  lambda t, q0: b.py.ikine_num(t.tolist(), q0.tolist(), min_norm=1.0)):
        s, q, r, *_ = solve(BAXTER_T, np.zeros(7))
        assert s == CONVERGED and r <= TOL
        assert reproduce_error(robot, q, BAXTER_T) <= REPRODUCE
        J = np.array(b.py.jacob0(list(q)))
        null = np.eye(7) - np.linalg.pinv(J) @ J
        assert np.linalg.norm(null @ q) < 1e-8
        assert np.linalg.norm(q) < np.linalg.norm(plain[1])
        np.testing.assert_allclose(q, (-0.8360, 0.1001, -0.0928, 0.4529, 0.1084, 1.0200,
                                       -0.0982), atol=5e-5)
    st, Q, R, _ = b.py.ikine_num_batch(BAXTER_T[None], np.zeros((1, 7)), min_norm=1.0)
    assert st[0] == CONVERGED
    np.testing.assert_allclose(Q[0], q, atol=1e-9)


def test_baxter_document_solution_does_not_reach_its_target():
    """The finding reported in README: the document's q misses its T with this model
    (and the oracle's, which it matches) by 0.71 in the rotation and 0.41 m."""
    robot = built("baxter_left").robot
    T = reference.fkine(robot, BAXTER_DOC_Q)[0]
    assert np.abs(T[:3, :3] - BAXTER_T[:3, :3]).max() > 0.7
    assert np.linalg.norm(T[:3, 3] - BAXTER_T[:3, 3]) > 0.4


@pytest.mark.parametrize("name, max_iter", [("hyper", 100), ("hyper3d", 400), ("panda", 100)])
def test_minimum_norm_other_redundant_arms(name, max_iter):
    """The minimum-norm phase converges linearly: a few tens of steps for the 7-joint
    arms and the planar chain, some hundreds for the 10-joint spatial chain (its budget is
    max_iter further iterations). It never makes |q| larger and never loses the target.
    Without joint limits (hyper, hyper3d) it ends with no null-space component left; the
    Panda's limits and near-singular minima make that slower (not asserted)."""
    b = built(name)
    robot = b.robot
    _, T, _ = ikine_num.random_targets(robot, 5, seed=3)
    solve = ikine_num.c_solver(b, min_norm=1.0, max_iter=max_iter)
    plain = ikine_num.c_solver(b, max_iter=max_iter)
    for t in T:
        s, q, r, *_ = solve(t, np.zeros(robot.n))
        assert s == CONVERGED and r <= TOL and reproduce_error(robot, q, t) <= REPRODUCE
        assert within_limits(robot, q)
        assert np.linalg.norm(q) <= np.linalg.norm(plain(t, np.zeros(robot.n))[1]) + 1e-12
        if not robot.qlim:
            J = np.array(b.py.jacob0(list(q)))
            null = np.eye(robot.n) - np.linalg.pinv(J) @ J
            assert np.linalg.norm(null @ q) < 1e-8


def test_cartesian_straight_line():
    """A straight-line path (translation linear, rotation about a fixed axis), solved
    point by point, each warm-started from the previous solution: every point converges
    in a few iterations without restarts, and the joint path is continuous."""
    b = built("puma560")
    robot = b.robot
    q = np.array([0.3, 0.8, -0.6, 0.2, 0.5, 0.1])  # within the limits (qn is not: q3 = π)
    T0 = reference.fkine(robot, q)[0]
    T1 = txyz(0.0, 0.2, -0.1) @ T0
    solve = ikine_num.c_solver(b)
    steps = 60
    for k in range(steps + 1):
        s = k / steps
        T = T0 @ rot("x", 0.5 * s)
        T[:3, 3] = (1 - s) * T0[:3, 3] + s * T1[:3, 3]
        st, qn, r, its, attempts = solve(T, q)
        assert st == CONVERGED and attempts == 1 and its <= 6, (k, st, its, attempts)
        assert reproduce_error(robot, qn, T) <= REPRODUCE
        assert np.abs(qn - q).max() < 0.05
        py = b.py.ikine_num(T.tolist(), q.tolist())
        assert py[0] == CONVERGED and py[3] == its
        q = qn


def test_invalid_input():
    """NaN/Inf in T or q0, a T that is not a rigid transform, or bad options: status
    invalid input, q NaN; never an iteration."""
    b = built("puma560")
    T = reference.fkine(b.robot, b.robot.config_values("qn"))[0]
    q0 = np.zeros(6)
    bad_T = []
    for value in (math.nan, math.inf, -math.inf):
        t = T.copy()
        t[1, 3] = value
        bad_T.append(t)
    t = T.copy()
    t[:3, :3] *= 1.01  # not a rotation
    bad_T.append(t)
    t = T.copy()
    t[3, 0] = 0.1  # bottom row
    bad_T.append(t)
    bad_T.append(T @ np.diag([1.0, 1, -1, 1]))  # a reflection
    solve = ikine_num.c_solver(b)
    for t in bad_T:
        s, q, r, its, _ = solve(t, q0)
        assert s == INVALID_INPUT and np.all(np.isnan(q)) and math.isnan(r) and its == 0
        s, q, r, its = b.py.ikine_num(t.tolist(), q0.tolist())
        assert s == INVALID_INPUT and all(math.isnan(v) for v in q)
        st, Q, _, _ = b.py.ikine_num_batch(t[None], q0[None])
        assert st[0] == INVALID_INPUT and np.all(np.isnan(Q))
    for q in ([math.nan] + [0.0] * 5, [0.0] * 5 + [math.inf]):
        assert solve(T, q)[0] == INVALID_INPUT
        assert b.py.ikine_num(T.tolist(), q)[0] == INVALID_INPUT
    for opts in ({"mask": [0] * 6}, {"mask": [1, 1, 1, -1, 1, 1]}, {"tol": 0.0},
                 {"tol": math.nan}, {"max_iter": 0}, {"max_restarts": -1},
                 {"lambda0": 0.0}, {"min_norm": 2.0}):
        assert ikine_num.c_solver(b, **opts)(T, q0)[0] == INVALID_INPUT, opts
        assert b.py.ikine_num(T.tolist(), q0.tolist(), **opts)[0] == INVALID_INPUT, opts


def test_unreachable_target_and_work_bound():
    """Translation (3, 0, 0) is out of reach: never reported converged, finite q, the
    status says why, and the work stays within (max_restarts + 1)(max_iter + 1)."""
    b = built("puma560")
    T = txyz(3, 0, 0)
    s, q, r, its, attempts = ikine_num.c_solver(b)(T, np.zeros(6))
    assert s == SINGULAR and np.all(np.isfinite(q)) and r > 2
    assert its <= 51 * 101 and attempts == 51
    s, q, r, its, attempts = ikine_num.c_solver(b, max_iter=5, max_restarts=2)(T, np.zeros(6))
    assert s in (SINGULAR, ITERATION_LIMIT) and its <= 3 * 6 and attempts <= 3
    # the same target in scalar Python and numpy
    assert b.py.ikine_num(T.tolist(), [0.0] * 6, max_restarts=3)[0] == SINGULAR
    assert b.py.ikine_num_batch(T[None], np.zeros((1, 6)), max_restarts=3)[0][0] == SINGULAR


def test_defaults_null_options_and_seed():
    """opt == NULL means the defaults, which <name>_ikine_num_defaults fills and
    KG_IK_OPTIONS_DEFAULT initialises; the random restarts follow the seed."""
    b = built("puma560")
    ffi, lib = b.ffi, b.lib
    opt = ffi.new("kg_ik_options *")
    lib.puma560_ikine_num_defaults(opt)
    want = ikine_num.DEFAULTS
    assert (opt.tol, opt.max_iter, opt.max_restarts, list(opt.mask), opt.use_limits,
            opt.min_norm, opt.lambda0, opt.seed) == (
        want["tol"], want["max_iter"], want["max_restarts"], list(want["mask"]),
        int(want["use_limits"]), want["min_norm"], want["lambda0"], want["seed"])
    _, T, Q0 = ikine_num.random_targets(b.robot, 20, seed=4)
    tb, q0b, qb = ffi.new("double[16]"), ffi.new("double[6]"), ffi.new("double[6]")
    res = ffi.new("double *")
    for t, q0 in zip(T, Q0, strict=True):
        tb[0:16], q0b[0:6] = t.reshape(-1).tolist(), q0.tolist()
        s1 = lib.puma560_ikine_num(tb, q0b, ffi.NULL, qb, res)
        q1 = list(qb)
        s2 = lib.puma560_ikine_num(tb, q0b, opt, qb, res)
        assert s1 == s2 and q1 == list(qb)
    header = (GENERATED / "puma560" / "puma560.h").read_text()
    assert "#define KG_IK_OPTIONS_DEFAULT {1e-12, 100, 50, {1.0, 1.0, 1.0, 1.0, 1.0, 1.0}, " \
           "1, 0.0, 0.1, 1ul}" in header
    # the restarts after the closed-form seeds are drawn from the seed: a target out of
    # reach has no closed-form solution, so every restart is drawn
    far = txyz(3, 0, 0)
    runs = {seed: ikine_num.c_solver(b, seed=seed)(far, np.zeros(6)) for seed in (1, 2)}
    assert runs[1][3] != runs[2][3] and runs[1][4] == runs[2][4] == 51


def test_two_headers_in_one_program(tmp_path):
    """kg_ik_options is guarded: two robots' headers in one translation unit, both
    sources linked into one program (no clashing symbols), strict flags, and the
    solvers run."""
    assert shutil.which("gcc")
    main = tmp_path / "main.c"
    main.write_text(
        '#include <stdio.h>\n#include "puma560.h"\n#include "panda.h"\n'
        "int main(void)\n{\n"
        "    kg_ik_options opt = KG_IK_OPTIONS_DEFAULT;\n"
        "    double q[7] = {0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.7853981633974483};\n"
        "    double T[16], J[42], sol[7], r1 = 0.0, r2 = 0.0;\n"
        "    int s1, s2;\n"
        "    panda_fkine_jacob0(q, T, J);\n"
        "    s1 = panda_ikine_num(T, 0, &opt, sol, &r1);\n"
        "    puma560_fkine(q, T);\n"
        "    s2 = puma560_ikine_num(T, 0, 0, sol, &r2);\n"
        '    printf("%d %d %d\\n", s1, s2, r1 <= opt.tol && r2 <= opt.tol);\n'
        "    return 0;\n}\n", encoding="utf-8")
    exe = tmp_path / "main"
    subprocess.run(["gcc", *STRICT, "-I", str(GENERATED / "puma560"), "-I",
                    str(GENERATED / "panda"), str(main), str(GENERATED / "puma560" / "puma560.c"),
                    str(GENERATED / "panda" / "panda.c"), "-o", str(exe), "-lm"], check=True,
                   capture_output=True, text=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    assert out.split() == ["0", "0", "1"]


def test_generated_c_has_no_heap_static_or_globals():
    for name in ("puma560", "hyper3d", "planar1r"):
        src = (GENERATED / name / f"{name}.c").read_text()
        body = src[src.index(f"int {name}_ikine_num_info("):]
        for word in ("malloc", "static", "alloca", "calloc"):
            assert word not in body
    assert (ROOT / "generated" / "puma560" / "puma560.py").exists()


def test_cobra_masked_target_in_the_manipulator_rpy_order():
    """The document's full solution, q4 included, is the one for RPY(30, 40, 160 deg) in
    the toolbox's manipulator order ('xyz': R = Rx(160) Ry(40) Rz(30), tool z the approach
    axis), where the masked rz error of the angle-axis error also vanishes."""
    b = built("cobra600")
    robot = b.robot
    T = txyz(0.4, -0.3, 0.2) @ rot("x", math.radians(160)) @ rot("y", math.radians(40)) \
        @ rot("z", math.radians(30))
    mask = [1, 1, 1, 0, 0, 1]
    s, q, r, *_ = ikine_num.c_solver(b, mask=mask)(T, np.zeros(4))
    assert s == CONVERGED and r <= TOL
    np.testing.assert_allclose(q, (-0.1110, -1.1760, 0.1870, -0.8916), atol=2e-4)
    assert reproduce_error(robot, q, T, mask) <= REPRODUCE


# ----------------------------------------------------------------------------- float

FLOAT_TOL = FLOAT_DEFAULTS["tol"]  # the documented float default (1e-5)
FLOAT_REPRODUCE = 5e-5  # converged float solutions reproduce their target (reference FK)
FLOAT_MODELS = ["puma560", "panda", "cobra600", "planar2r", "planar1r", "hyper3d"]


@functools.cache
def built_float(name: str):
    """The single-precision C (`--real float`) of a model, rendered now and built on the
    host with cffi (the float files are not committed)."""
    import tempfile

    robot = kingen.load(ROOT / "models" / f"{name}.yaml")
    files = kingen.generate(robot, ["c"], reals=["float"])
    work = Path(tempfile.mkdtemp(prefix=f"kingen-float-{name}-"))
    ffi, lib = harness.compile_c(files, f"{name}_f", work)
    return harness.Built(robot, ffi=ffi, lib=lib, real="float")


def float_within_limits(robot, q) -> bool:
    """Within the limits up to the float rounding of the limits themselves."""
    lim = np.array(robot.joint_limits())
    slack = 1e-6 * np.maximum(1.0, np.abs(lim))
    if robot.qlim:
        return bool(np.all(q >= lim[:, 0] - slack[:, 0]) and np.all(q <= lim[:, 1] + slack[:, 1]))
    rev = np.array([c == "R" for c in robot.structure])
    return bool(np.all(np.abs(np.asarray(q)[rev]) <= math.pi + 1e-6))


@pytest.mark.parametrize("name", FLOAT_MODELS)
def test_float_random_reachable_targets(name):
    """`<name>_f_ikine_num` on 200 reachable targets (reference FK of random q within the
    limits, rounded to float) from random starts, default options: at least 97% converge,
    every converged solution has residual ≤ tol = 1e-5 and reproduces its target within
    5e-5 with the double numpy reference FK, q within the limits."""
    b = built_float(name)
    robot = b.robot
    _, T, Q0 = ikine_num.random_targets(robot, 200, seed=11)
    solve = ikine_num.c_solver(b)
    res = [solve(t, q0) for t, q0 in zip(T, Q0, strict=True)]
    stats = ikine_num.summary(res, T, robot, tol=FLOAT_TOL)
    assert stats["converged"] >= 0.97, stats
    assert stats["error"] <= FLOAT_REPRODUCE, stats
    for s, q, r, its, attempts in res:
        assert s in (CONVERGED, ITERATION_LIMIT, SINGULAR)
        assert np.all(np.isfinite(q)) and float_within_limits(robot, q)
        assert (r <= FLOAT_TOL) == (s == CONVERGED)
        assert its <= 51 * 101 + 100 and attempts <= 51


def test_float_puma_qn_and_options():
    """The Puma's documented qn from q0 = 0 without limits, in float; NULL options are
    the defaults (KG_IK_OPTIONS_F_DEFAULT); masked target (position only) reproduced in
    position."""
    b = built_float("puma560")
    robot = b.robot
    T = reference.fkine(robot, robot.config_values("qn"))[0]
    s, q, r, *_ = ikine_num.c_solver(b, use_limits=0)(T, np.zeros(6))
    assert s == CONVERGED and r <= FLOAT_TOL
    np.testing.assert_allclose(q, (0, -0.8335, 0.0940, 0, -0.8312, 0), atol=1e-4)
    assert reproduce_error(robot, q, T) <= FLOAT_REPRODUCE
    ffi, lib = b.ffi, b.lib
    opt = ffi.new("kg_ik_options_f *")
    lib.puma560_f_ikine_num_defaults(opt)
    assert opt.max_iter == 100 and opt.max_restarts == 50 and list(opt.mask) == [1.0] * 6
    assert opt.tol == pytest.approx(1e-5, rel=1e-6)
    tb, q0b, qb = ffi.new("float[16]", T.reshape(-1).tolist()), ffi.new("float[6]"), \
        ffi.new("float[6]")
    res = ffi.new("float *")
    s1 = lib.puma560_f_ikine_num(tb, q0b, ffi.NULL, qb, res)
    q1 = list(qb)
    assert s1 == lib.puma560_f_ikine_num(tb, q0b, opt, qb, res) and q1 == list(qb)
    _, Tr, Q0 = ikine_num.random_targets(robot, 20, seed=8)
    mask = [1, 1, 1, 0, 0, 0]
    for t, q0 in zip(Tr, Q0, strict=True):
        s, q, r, *_ = ikine_num.c_solver(b, mask=mask)(t, q0)
        assert s == CONVERGED
        assert np.abs(reference.fkine(robot, q)[0][:3, 3] - t[:3, 3]).max() <= FLOAT_REPRODUCE


def test_float_invalid_and_unreachable():
    """Float: NaN / non-rigid targets and bad options are invalid input (q NaN, no
    iteration); a target 3 m away is never reported converged and ends singular."""
    b = built_float("puma560")
    T = reference.fkine(b.robot, b.robot.config_values("qn"))[0]
    solve = ikine_num.c_solver(b)
    bad = [T.copy(), T.copy(), T @ np.diag([1.0, 1, -1, 1])]
    bad[0][0, 3] = math.nan
    bad[1][:3, :3] *= 1.01
    for t in bad:
        s, q, r, its, _ = solve(t, np.zeros(6))
        assert s == INVALID_INPUT and np.all(np.isnan(q)) and math.isnan(r) and its == 0
    for opts in ({"tol": 0.0}, {"mask": [0] * 6}, {"max_iter": 0}):
        assert ikine_num.c_solver(b, **opts)(T, np.zeros(6))[0] == INVALID_INPUT
    s, q, r, its, attempts = solve(txyz(3, 0, 0), np.zeros(6))
    assert s == SINGULAR and np.all(np.isfinite(q)) and r > 2 and attempts == 51


def test_float_minimum_norm_baxter():
    """The minimum-norm phase in float: converged, target reproduced, |q| smaller than
    without it, and q a stationary point of |q| on the self-motion manifold: no component
    in the null space of the Jacobian, taken by central differences of the numpy
    reference (9e-6 measured; the double solver reaches 1e-8). The last check is
    consistency with the double solver's solution (test_baxter_minimum_norm)."""
    b = built_float("baxter_left")
    robot = b.robot
    plain = ikine_num.c_solver(b)(BAXTER_T, np.zeros(7))
    s, q, r, *_ = ikine_num.c_solver(b, min_norm=1.0)(BAXTER_T, np.zeros(7))
    assert s == CONVERGED and r <= FLOAT_TOL
    assert reproduce_error(robot, q, BAXTER_T) <= FLOAT_REPRODUCE
    assert np.linalg.norm(q) < np.linalg.norm(plain[1])
    J = jacobian.fd_jacobians(robot, q[None])[0][0]
    assert np.linalg.norm((np.eye(7) - np.linalg.pinv(J) @ J) @ q) < 1e-4
    np.testing.assert_allclose(q, (-0.8360, 0.1001, -0.0928, 0.4529, 0.1084, 1.0200,
                                   -0.0982), atol=2e-3)


@pytest.mark.parametrize("name", ["puma560", "panda", "planar2r", "cobra600"])
def test_float_manipulability(name):
    """`<name>_f_manipulability` and `_trans` against the product of the singular values
    of the central-difference Jacobian of the numpy reference FK (double), 200 random
    configurations: within 1e-6 (relative to max(1, w))."""
    b = built_float(name)
    robot = b.robot
    Q = sampling.with_named(robot, 200, 3)
    j0, _ = jacobian.fd_jacobians(robot, Q)
    ntrans = 2 if robot.planar else 3
    for fname, want in (("manipulability", jacobian.yoshikawa(j0)),
                        ("manipulability_trans", jacobian.yoshikawa(j0[:, :ntrans]))):
        got = harness.call(b, fname, [Q], [])[1]
        assert np.max(np.abs(np.array(got) - want) / np.maximum(1.0, want)) <= 1e-6, fname
