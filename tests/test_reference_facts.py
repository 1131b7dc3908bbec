"""Every pose of tests/data/kinematics-reference.md, through every evaluation path.

Expected numbers are the document's (given to 4 decimals, hence the tolerances)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

import kingen

from helpers import ROOT, evaluators, load_model

PI = math.pi
DOC = 6e-5  # the document prints 4 decimals


def pose(robot, q, path):
    return evaluators(robot)[path](np.array([q], dtype=float))[0]


def puma_variant(base: str | None, tool: str | None) -> kingen.Robot:
    text = (ROOT / "models" / "puma560.yaml").read_text()
    text = text.replace("name: puma560", "name: puma560_variant")
    if base:
        text += f'base: "{base}"\n'
    if tool:
        text += f'tool: "{tool}"\n'
    return kingen.load_text(text, "puma560_variant.yaml")


def test_puma_qz(path):
    T = pose(load_model("puma560"), [0] * 6, path)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-15)
    np.testing.assert_allclose(T[:3, 3], [0.4521, -0.1500, 0.4318], atol=DOC)
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])


def test_puma_qn(path):
    robot = load_model("puma560")
    T = pose(robot, robot.config_values("qn"), path)
    np.testing.assert_allclose(T[:3, :3], [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], atol=1e-15)
    np.testing.assert_allclose(T[:3, 3], [0.5963, -0.1500, -0.0144], atol=DOC)


@pytest.mark.parametrize("base, tool, R, t", [
    (None, "Tz(0.2)", np.eye(3), [0.4521, -0.15, 0.6318]),
    ("Tz(30*0.0254)", "Tz(0.2)", np.eye(3), [0.4521, -0.15, 1.3938]),
    ("Tz(3) Rx(pi)", "Tz(0.2)", np.diag([1, -1, -1]), [0.4521, 0.15, 2.3682]),
])
def test_puma_base_and_tool(path, base, tool, R, t):
    T = pose(puma_variant(base, tool), [0] * 6, path)
    np.testing.assert_allclose(T[:3, :3], R, atol=1e-15)
    np.testing.assert_allclose(T[:3, 3], t, atol=DOC)


def test_puma_ets_at_zero(path):
    T = pose(load_model("puma560_ets"), [0] * 6, path)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-15)
    np.testing.assert_allclose(T[:3, 3], [0.0203, -0.15, 0.8636], atol=1e-12)


@pytest.mark.parametrize("q", [
    (2.6486, -3.9270, 0.0940, 2.5326, 0.9743, 0.3734),  # another IK solution of qn
    (0, -0.8335, 0.0940, 0, -0.8312, 0),  # the numerical solver's answer for qn
])
def test_puma_alternative_solutions_reach_qn(path, q):
    robot = load_model("puma560")
    np.testing.assert_allclose(pose(robot, q, path), pose(robot, robot.config_values("qn"),
                                                          path), atol=5e-4)


def test_puma_wrist_singular_answer(path):
    robot = load_model("puma560")
    want = pose(robot, (0, PI / 4, PI, 0.1, 0, 0.2), path)
    got = pose(robot, (0, 0.7854, 3.1416, -3.0409, 0, -2.9423), path)
    np.testing.assert_allclose(got, want, atol=2e-4)


def test_planar_1r(path):
    T = pose(load_model("planar1r"), [PI / 6], path)
    np.testing.assert_allclose(T[:2, 2], [0.8660, 0.5000], atol=DOC)
    assert math.isclose(math.atan2(T[1, 0], T[0, 0]), PI / 6, abs_tol=1e-15)
    assert T.shape == (3, 3)


def test_planar_2r(path):
    robot = load_model("planar2r")
    T = pose(robot, robot.config_values("q3040"), path)
    assert math.isclose(math.degrees(math.atan2(T[1, 0], T[0, 0])), 70, abs_tol=1e-12)
    np.testing.assert_allclose(T[:2, 2], [1.208, 1.440], atol=6e-4)
    T = pose(robot, (-0.2295, 2.1833), path)  # one of two solutions for (0.6, 0.7)
    np.testing.assert_allclose(T[:2, 2], [0.6, 0.7], atol=2e-4)


def test_planar_2r_product_of_exponentials(path):
    """T = exp([S1] q1) exp([S2] q2) T(0), S1 through (0, 0), S2 through (a1, 0)."""

    def rot_about(px, q):  # exp of a planar revolute twist through (px, 0)
        c, s = math.cos(q), math.sin(q)
        return np.array([[c, -s, px - c * px], [s, c, -s * px], [0, 0, 1]])

    rng = np.random.default_rng(7)
    robot = load_model("planar2r")
    T0 = np.array([[1, 0, 2], [0, 1, 0], [0, 0, 1]])
    for q in rng.uniform(-PI, PI, (20, 2)):
        want = rot_about(0, q[0]) @ rot_about(1, q[1]) @ T0
        np.testing.assert_allclose(pose(robot, q, path), want, atol=1e-14)


@pytest.mark.parametrize("q, foot", [
    ((0, 0, 0), (0, 0.1, 0.1)),
    ((0.2, 0, 0), (-0.0199, 0.0980, 0.1000)),
    ((0, 0.2, 0), (0, 0.0781, 0.1179)),
    ((0, 0, 0.2), (0, 0.0801, 0.0980)),
])
def test_leg(path, q, foot):
    np.testing.assert_allclose(pose(load_model("leg"), q, path)[:3, 3], foot, atol=DOC)


def test_cobra600_solution(path):
    T = pose(load_model("cobra600"), (-0.1110, -1.1760, 0.1870, -0.8916), path)
    np.testing.assert_allclose(T[:3, 3], (0.4, -0.3, 0.2), atol=2e-4)
    # The tool points down (alpha2 = pi): R = Rx(pi) Rz(yaw), the x-y-z RPY order.
    np.testing.assert_allclose(T[2, :3], (0, 0, -1), atol=1e-15)
    yaw = math.atan2(-T[1, 0], T[0, 0])
    assert math.isclose(math.degrees(yaw), 22.7, abs_tol=0.05)


def test_symbolic_fk_is_exact_for_exact_angles():
    """sin(pi/2) is 1, not 1.0000000000000002: exact angles give exact rotations."""
    robot = load_model("puma560")
    T = kingen.fkine_sym(robot)
    q = sp.symbols("q1:7", real=True)
    qn = dict(zip(q, robot.configs["qn"], strict=True))
    R = sp.simplify(T[:3, :3].subs(qn))
    assert R == sp.Matrix([[0, 0, 1], [0, 1, 0], [-1, 0, 0]])  # exact integers
    assert T[:3, :3].subs(dict.fromkeys(q, 0)) == sp.eye(3)


def test_symbolic_keeps_named_constants():
    T = kingen.fkine_sym(load_model("leg"), symbolic=True)
    names = {s.name for s in T.free_symbols}
    assert names == {"q1", "q2", "q3", "L1", "L2"}
