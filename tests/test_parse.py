"""Model files and ETS strings that are fine: exact values, structure, base/tool forms, DH.

Numbers are compared with exact sympy values or with Python's own float of the same
text; poses with small numpy products written here, independent of kingen's reference.
"""

from __future__ import annotations

import decimal
import math
import random
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import kingen
from kingen.model import ET, ETS
from kingen.model.errors import ModelError
from kingen.model.expr import parse_value
from kingen.model.parse import load, load_text, parse_ets

ROOT = Path(__file__).resolve().parent.parent


def symbols(name: str, col: int) -> sp.Expr:
    return sp.Symbol(name, real=True)


def value(text: str) -> sp.Expr:
    return parse_value(text, symbols)


# ---------------------------------------------------------------- numpy, written here

def rot(axis: str, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def homogeneous(R=None, t=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.eye(3) if R is None else R, t
    return T


def et_matrix(kind: str, v: float) -> np.ndarray:
    if kind[0] == "R":
        return homogeneous(rot(kind[1], v))
    t = [0.0, 0.0, 0.0]
    t["xyz".index(kind[1])] = v
    return homogeneous(t=t)


def ets_matrix(ets: ETS, robot: kingen.Robot, q=()) -> np.ndarray:
    """The plain product of the ETS's elementary 4x4 matrices (planar: in the xy-plane)."""
    T = np.eye(4)
    for e in ets:
        v = (-1 if e.flip else 1) * q[e.joint] if e.is_joint else robot.numeric(e.value)
        T = T @ et_matrix(e.kind, v)
    return T


def dh_matrix(theta, d, a, alpha, convention: str) -> np.ndarray:
    """One DH link, from the textbook formulas (Corke; Craig for modified)."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    if convention == "standard":
        return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                         [0, sa, ca, d], [0, 0, 0, 1]])
    return np.array([[ct, -st, 0, a], [st * ca, ct * ca, -sa, -sa * d],
                     [st * sa, ct * sa, ca, ca * d], [0, 0, 0, 1]])


# ---------------------------------------------------------------- values

@pytest.mark.parametrize("text, exact", [
    ("pi/2", sp.pi / 2), ("-pi/2", -sp.pi / 2), ("2*pi/3", 2 * sp.pi / 3),
    ("-90deg", -sp.pi / 2), ("90°", sp.pi / 2), ("45 deg", sp.pi / 4),
    ("-17.5deg", -sp.Rational(7, 72) * sp.pi), ("0.5deg", sp.pi / 360),
    ("1.5e1deg", sp.pi / 12), ("(1/2)deg", sp.pi / 360), ("pi/4 + pi/4", sp.pi / 2),
    ("180deg - pi", 0), ("3", 3), ("-2", -2), ("2^3", 8), ("2**3", 8), ("2^-1", sp.S.Half),
    ("-2^2", -4), ("(1 + 2) * 3", 9), ("1/3", sp.Rational(1, 3)), ("+5", 5),
])
def test_exact_values(text, exact):
    v = value(text)
    assert v == exact
    assert v.is_number and not v.has(sp.Float)


def test_angles_are_exact_multiples_of_pi():
    for text in ("pi/2", "-90deg", "-17.5deg", "160deg", "-266deg", "0.25deg", "pi"):
        ratio = value(text) / sp.pi
        assert ratio.is_Rational, text
    assert sp.sin(value("-90deg")) == -1
    assert isinstance(sp.sin(value("-90deg")), sp.Integer)
    assert sp.cos(value("pi/2")) == 0
    assert sp.cos(value("180deg")) == -1
    assert sp.sin(value("-17.5deg")) == sp.sin(-7 * sp.pi / 72)  # stays symbolic, exact


def test_integers_stay_integers():
    for text in ("0", "7", "123456789012345678901234567890"):
        v = value(text)
        assert isinstance(v, sp.Integer) and v == int(text)


DECIMALS = ["0.4318", "0.0203", "0.15", "-0.15", "1.5e-3", ".5", "3.", "1E2", "2.5e+10",
            "0.1", "0.7071067811865476", "1.7976931348623157e308", "2.2250738585072014e-308",
            "123.456", "-0.0837"]


@pytest.mark.parametrize("text", DECIMALS)
def test_decimals_are_python_floats(text):
    v = value(text)
    assert isinstance(v, sp.Float)
    assert float(v) == float(text)


def test_random_decimals_are_python_floats():
    rng = random.Random(20240601)
    for _ in range(500):
        x = rng.uniform(-10, 10) * 10 ** rng.randint(-20, 20)
        for text in (repr(x), f"{x:.{rng.randint(1, 17)}g}", f"{x:.6f}"):
            v = value(text)
            assert float(v) == float(text), text


def test_named_constants_resolve():
    v = value("2*L1 + L2/2")
    L1, L2 = sp.symbols("L1 L2", real=True)
    assert v == 2 * L1 + L2 / 2


# ---------------------------------------------------------------- ETS strings

def test_ets_structure():
    e = parse_ets("Rz(q1) Tx(a1) Tz(q2)", resolve=symbols)
    assert e.structure == "RP"
    assert e.n == 2
    assert [x.kind for x in e] == ["Rz", "Tx", "Tz"]
    assert [x.joint for x in e] == [0, None, 1]
    assert e.ets[1].value == sp.Symbol("a1", real=True)
    assert not e.planar


def test_ets_structure_strings():
    cases = {"Rz(q1) Ry(q2) Ry(q3) Rz(q4) Ry(q5) Rz(q6)": "RRRRRR",
             "Rz(q1) Tz(1) Rz(q2) Tz(q3) Rz(q4)": "RRPR",
             "Tx(q1) Ty(q2) Tz(q3)": "PPP", "Rx(q1)": "R"}
    for text, structure in cases.items():
        assert parse_ets(text).structure == structure


def test_flipped_joints():
    e = parse_ets("Rz(-q1) Tx(1) Rz( - q2 ) Tz(q3)")
    assert [(x.joint, x.flip) for x in e if x.is_joint] == [(0, True), (1, True), (2, False)]
    assert str(e) == "Rz(-q1) Tx(1) Rz(-q2) Tz(q3)"
    assert e.ets[0].argument() == -sp.Symbol("q1", real=True)


def test_separators():
    plain = parse_ets("Rz(q1) Tx(1) Rz(q2) Tx(2) Rz(q3) Tx(3)")
    for text in ("Rz(q1).Tx(1)*Rz(q2) · Tx(2) ⊕ Rz(q3)\n\tTx(3)",
                 "Rz(q1)Tx(1)Rz(q2)Tx(2)Rz(q3)Tx(3)", "  Rz( q1 )  Tx( 1 ) Rz(q2) Tx(2) "
                 "Rz(q3) Tx(3)  "):
        assert parse_ets(text) == plain


def test_ets_constants_are_exact():
    e = parse_ets("Ry(-90deg) Rz(q1) Tz(0.15) Rx(pi/2)")
    assert e.ets[0].value == -sp.pi / 2
    assert isinstance(e.ets[2].value, sp.Float) and float(e.ets[2].value) == 0.15
    assert e.ets[3].value == sp.pi / 2


def test_planar_ets():
    e = parse_ets("Tx(1) Rz(q1) Ty(2) Rz(q2)", planar=True)
    assert e.planar and e.structure == "RR"


def test_parse_ets_error_without_file_names_the_column():
    with pytest.raises(ModelError) as info:
        parse_ets("Rz(q1) Qx(1)")
    assert info.value.column == 8
    assert str(info.value).startswith("error: column 8: unknown ETS transform 'Qx'")


# ---------------------------------------------------------------- model files

ETS_MODEL = """\
# a comment
kingen: 1
name: arm3
manufacturer: Nobody
description: "a test arm: three joints"
units: m
source: written by hand
parameters:
  L1: 0.5
  L2: 0.25
  H: 1
ets: Rz(q1) Ry(q2) Tz(L1) Ry(q3) Tz(L2)
base: Tz(H) Rx(180deg)
tool: {t: [0.1, 0, 0.05], rpy: [10deg, -20deg, 30deg]}
qlim: [[-pi, pi], [-90deg, 90deg], [-2.5, 2.5]]
configs:
  qz: [0, 0, 0]
  qr: [pi/2, -90deg, 0.5]
"""


def test_ets_model():
    r = load_text(ETS_MODEL, "arm3.yaml")
    assert (r.name, r.manufacturer, r.units, r.source) == ("arm3", "Nobody", "m",
                                                          "written by hand")
    assert r.description == "a test arm: three joints"
    assert r.structure == "RRR" and r.n == 3 and not r.planar
    assert r.convention == "ets"
    L1, L2, H = sp.symbols("L1 L2 H", real=True)
    assert r.parameters == {L1: 0.5, L2: 0.25, H: 1}
    assert isinstance(r.parameters[H], sp.Integer)
    assert [str(e) for e in r.chain] == ["Rz(q1)", "Ry(q2)", "Tz(L1)", "Ry(q3)", "Tz(L2)"]
    assert [(e.kind, e.value) for e in r.base] == [("Tz", H), ("Rx", sp.pi)]
    assert r.qlim == ((-math.pi, math.pi), (-math.pi / 2, math.pi / 2), (-2.5, 2.5))
    assert r.configs == {"qz": (0, 0, 0), "qr": (sp.pi / 2, -sp.pi / 2, sp.Float(0.5))}
    assert r.config_values("qr") == [math.pi / 2, -math.pi / 2, 0.5]
    assert r.path == "arm3.yaml"


def test_tool_translation_and_rpy_against_numpy():
    r = load_text(ETS_MODEL)
    roll, pitch, yaw = math.radians(10), math.radians(-20), math.radians(30)
    want = homogeneous(rot("z", yaw) @ rot("y", pitch) @ rot("x", roll), (0.1, 0, 0.05))
    np.testing.assert_allclose(ets_matrix(r.tool, r), want, rtol=0, atol=1e-15)
    # zero components are left out; the translation comes first, then Rz Ry Rx
    assert [e.kind for e in r.tool] == ["Tx", "Tz", "Rz", "Ry", "Rx"]


@pytest.mark.parametrize("rpy", [[0.3, 0, 0], [0, 0.3, 0], [0, 0, 0.3], [1.0, -0.5, 2.0],
                                 [-3.0, 1.2, 0.1]])
def test_rpy_convention(rpy):
    text = ETS_MODEL.replace("{t: [0.1, 0, 0.05], rpy: [10deg, -20deg, 30deg]}",
                             "{t: [1, 2, 3], rpy: [" + ", ".join(map(repr, rpy)) + "]}")
    r = load_text(text)
    roll, pitch, yaw = rpy
    want = homogeneous(rot("z", yaw) @ rot("y", pitch) @ rot("x", roll), (1, 2, 3))
    np.testing.assert_allclose(ets_matrix(r.tool, r), want, rtol=0, atol=1e-15)


def test_base_and_tool_as_ets_strings_and_whole_chain():
    r = load_text(ETS_MODEL.replace("tool: {t: [0.1, 0, 0.05], rpy: [10deg, -20deg, 30deg]}",
                                    "tool: 'Tx(0.1) Rz(-pi/2)'"))
    assert [str(e) for e in r.tool] == ["Tx(0.1)", "Rz(-pi/2)"]
    q = [0.3, -0.7, 1.1]
    want = (homogeneous(t=(0, 0, 1)) @ homogeneous(rot("x", math.pi))
            @ homogeneous(rot("z", q[0])) @ homogeneous(rot("y", q[1]))
            @ homogeneous(t=(0, 0, 0.5)) @ homogeneous(rot("y", q[2]))
            @ homogeneous(t=(0, 0, 0.25)) @ homogeneous(t=(0.1, 0, 0))
            @ homogeneous(rot("z", -math.pi / 2)))
    got = ets_matrix(r.full_chain(), r, q)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)


def test_empty_pose_forms():
    r = load_text(ETS_MODEL.replace("tool: {t: [0.1, 0, 0.05], rpy: [10deg, -20deg, 30deg]}",
                                    "tool: {t: [0, 0, 0], rpy: [0, 0, 0]}"))
    assert len(r.tool) == 0
    r = load_text(ETS_MODEL.replace("tool: {t: [0.1, 0, 0.05], rpy: [10deg, -20deg, 30deg]}",
                                    "tool: {rpy: [0, 0, 90deg]}"))
    assert [(e.kind, e.value) for e in r.tool] == [("Rz", sp.pi / 2)]


PLANAR = """\
kingen: 1
name: planar2
planar: true
parameters: {a1: 1, a2: 0.8}
ets: "Rz(q1) Tx(a1) Rz(q2) Tx(a2)"
base: {t: [0.5, -0.25], theta: 90deg}
tool: {t: [0.1, 0]}
configs:
  qz: [0, 0]
  q3040: [30deg, 40deg]
"""


def test_planar_model():
    r = load_text(PLANAR)
    assert r.planar and r.pose_shape == (3, 3) and r.structure == "RR"
    assert all(e.kind in ("Tx", "Ty", "Rz") for e in r.full_chain())
    assert [(e.kind, e.value) for e in r.base] == [("Tx", 0.5), ("Ty", -0.25),
                                                   ("Rz", sp.pi / 2)]
    assert [(e.kind, e.value) for e in r.tool] == [("Tx", 0.1)]
    assert r.configs["q3040"] == (sp.pi / 6, 2 * sp.pi / 9)
    q = [math.pi / 6, 2 * math.pi / 9]
    T = ets_matrix(r.full_chain(), r, q)
    c = math.cos(q[0] + q[1] + math.pi / 2), math.sin(q[0] + q[1] + math.pi / 2)
    x = 0.5 - 1 * math.sin(q[0]) - 0.9 * math.sin(q[0] + q[1])
    y = -0.25 + 1 * math.cos(q[0]) + 0.9 * math.cos(q[0] + q[1])
    np.testing.assert_allclose(T[:2, :2], [[c[0], -c[1]], [c[1], c[0]]], atol=1e-15)
    np.testing.assert_allclose(T[:2, 3], [x, y], atol=1e-15)


def test_planar_flag_is_explicit():
    spatial = load_text(PLANAR.replace("planar: true\n", "").replace(
        "base: {t: [0.5, -0.25], theta: 90deg}\ntool: {t: [0.1, 0]}\n", ""))
    assert not spatial.planar and spatial.pose_shape == (4, 4)
    for spelling in ("true", "yes", "True", "on"):
        assert load_text(PLANAR.replace("planar: true", f"planar: {spelling}")).planar


DH = """\
kingen: 1
name: dharm
dh:
  convention: {convention}
  links:
    - {{theta: q1, d: 0.3, a: 0.1, alpha: -pi/2, offset: pi/2, flip: true, qlim: [-1, 1]}}
    - {{type: P, theta: 30deg, d: q2, a: 0.2, alpha: 90deg, offset: 0.05, qlim: [0, 0.5]}}
    - {{a: L3, alpha: 0, offset: -17.5deg, qlim: [-2, 2]}}
parameters: {{L3: 0.35}}
configs:
  qz: [0, 0.1, 0]
"""


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_dh_model(convention):
    r = load_text(DH.format(convention=convention))
    assert r.convention == convention and r.structure == "RPR" and r.n == 3
    l1, l2, l3 = r.links
    assert (l1.sigma, l1.flip, l1.offset, l1.alpha, l1.d) == ("R", True, sp.pi / 2,
                                                             -sp.pi / 2, sp.Float(0.3))
    assert l1.theta == 0  # the joint: theta is q1
    assert (l2.sigma, l2.flip, l2.theta, l2.alpha) == ("P", False, sp.pi / 6, sp.pi / 2)
    assert float(l2.offset) == 0.05 and l2.d == 0
    assert l3.a == sp.Symbol("L3", real=True) and l3.offset == -sp.Rational(7, 72) * sp.pi
    assert r.qlim == ((-1.0, 1.0), (0.0, 0.5), (-2.0, 2.0))
    # the chain is the textbook product of DH link matrices
    for q in ([0.0, 0.1, 0.0], [0.4, 0.3, -1.2], [-2.0, 0.05, 2.5]):
        want = np.eye(4)
        table = [(-q[0] + math.pi / 2, 0.3, 0.1, -math.pi / 2),
                 (math.pi / 6, q[1] + 0.05, 0.2, math.pi / 2),
                 (q[2] - math.radians(17.5), 0, 0.35, 0)]
        for theta, d, a, alpha in table:
            want = want @ dh_matrix(theta, d, a, alpha, convention)
        np.testing.assert_allclose(ets_matrix(r.chain, r, q), want, rtol=0, atol=1e-14)


def test_puma560_file():
    r = load(ROOT / "models" / "puma560.yaml")
    assert r.name == "puma560" and r.structure == "RRRRRR" and r.convention == "standard"
    assert [lk.alpha for lk in r.links] == [sp.pi / 2, 0, -sp.pi / 2, sp.pi / 2, -sp.pi / 2, 0]
    assert float(r.links[1].a) == 0.4318 and float(r.links[2].d) == 0.15
    assert r.links[0].d == 0
    assert r.qlim[0] == (float(-160 * sp.pi / 180), float(160 * sp.pi / 180))
    assert r.configs["qn"] == (0, sp.pi / 4, sp.pi, 0, sp.pi / 4, 0)
    assert r.path.endswith("puma560.yaml")
    assert r.sha256 == load_text((ROOT / "models" / "puma560.yaml").read_text(),
                                 "x").sha256


def test_every_committed_model_loads():
    for path in sorted((ROOT / "models").glob("*.yaml")):
        r = load(path)
        assert r.n >= 1 and len(r.structure) == r.n, path


def test_configs():
    r = load_text(ETS_MODEL)
    assert list(r.configs) == ["qz", "qr"]
    text = ETS_MODEL.replace("configs:\n", "configs:\n  q_deg: [90deg, -17.5deg, 1e-3]\n")
    r = load_text(text)
    assert r.configs["q_deg"] == (sp.pi / 2, -sp.Rational(7, 72) * sp.pi, sp.Float(1e-3))


def test_yaml_details_that_are_fine():
    """Quoted values, CRLF line ends, a BOM, folded ETS strings and comments all load."""
    base = load_text(ETS_MODEL)
    variants = [
        ETS_MODEL.replace("\n", "\r\n"),
        "\ufeff" + ETS_MODEL,
        ETS_MODEL.replace("kingen: 1", 'kingen: "1"'),
        ETS_MODEL.replace("ets: Rz(q1) Ry(q2) Tz(L1) Ry(q3) Tz(L2)",
                          "ets: >  # the chain\n  Rz(q1) Ry(q2)\n  Tz(L1)  # not a comment?\n"
                          "  Ry(q3) Tz(L2)\n").replace("  # not a comment?", ""),
        ETS_MODEL.replace("ets: Rz(q1) Ry(q2) Tz(L1) Ry(q3) Tz(L2)",
                          "ets: |\n  Rz(q1) Ry(q2) Tz(L1)\n  Ry(q3) Tz(L2)"),
        ETS_MODEL.replace("ets: Rz(q1) Ry(q2) Tz(L1) Ry(q3) Tz(L2)",
                          "ets: 'Rz(q1) Ry(q2)\n  Tz(L1) Ry(q3) Tz(L2)'  # trailing comment"),
    ]
    for text in variants:
        r = load_text(text)
        assert r.chain == base.chain and r.base == base.base and r.tool == base.tool


def test_error_attributes_for_the_library():
    with pytest.raises(ModelError) as info:
        load_text(ETS_MODEL.replace("Ry(q3)", "Ry(q4)"), "arm3.yaml")
    e = info.value
    line = ETS_MODEL.splitlines().index("ets: Rz(q1) Ry(q2) Tz(L1) Ry(q3) Tz(L2)") + 1
    column = len("ets: Rz(q1) Ry(q2) Tz(L1) Ry(") + 1
    assert (e.file, e.line, e.column) == ("arm3.yaml", line, column)
    assert "q4 is out of order: expected q3" in e.message
    assert str(e) == f"arm3.yaml:{e.line}:{e.column}: error: {e.message}"


def test_kingen_load_is_parse_load():
    assert kingen.load is load and kingen.load_text is load_text and kingen.parse_ets is \
        parse_ets
    assert isinstance(parse_ets("Rz(q1)").ets[0], ET)


def test_qlim_on_some_links_only():
    """A DH link without qlim is an unlimited joint (roboticstoolbox models do this); the
    limits are stored once, on the robot, and sampling uses the default range there."""
    r = load_text("""kingen: 1
name: partial
dh:
  convention: standard
  links:
    - {a: 0.5, qlim: [-1, 1]}
    - {type: P, a: 0.2}
""", "partial.yaml")
    assert r.qlim == ((-1.0, 1.0), None)
    assert r.limits() == [(-1.0, 1.0), None]
    assert r.joint_limits() == [(-1.0, 1.0), (-1.0, 1.0)]  # sampling range of joint 2
    assert not hasattr(r.links[0], "qlim")
    assert "qlim:         [-1, 1], none" in r.describe()


# ---------------------------------------------------------------- snapping by written digits

# π to 50 digits, written here: the oracle of "kπ/12 rounded to d places" (decimal module)
PI50 = "3.14159265358979323846264338327950288419716939937510"


def rounded(k: int, places: int) -> str:
    """kπ/12 rounded half-even to `places` decimal places, as a decimal string."""
    with decimal.localcontext() as c:
        c.prec = 60
        x = decimal.Decimal(PI50) * k / 12
        return str(x.quantize(decimal.Decimal(1).scaleb(-places),
                              rounding=decimal.ROUND_HALF_EVEN))


def ets_angle(text: str, snap: bool = True) -> sp.Expr:
    robot = load_text(f"kingen: 1\nname: one\nets: Tz(0.1) Rx({text}) Rz(q1)\n", "one.yaml",
                      snap=snap)
    return next(e.value for e in robot.chain if e.kind == "Rx")


@pytest.mark.parametrize("places", [4, 5, 6, 7, 8])
def test_kpi12_rounded_to_its_written_places_is_exact(places):
    """Every k in −24 … 24 (k ≠ 0): kπ/12 rounded to 4 … 8 places (oracle: the decimal
    module on 50 digits of π) reads as exactly kπ/12 in an ETS, written plainly, with a
    sign, or with an exponent; one unit more or less in the last place, or the same
    digits cut to 3 places, stays the decimal it is."""
    for k in [k for k in range(-24, 25) if k]:
        exact = sp.pi * sp.Rational(k, 12)
        text = rounded(k, places)
        assert ets_angle(text) == exact, text
        assert ets_angle(text + "e0") == exact and ets_angle(text + "E+00") == exact
        mantissa = text.replace(".", "")
        assert ets_angle(f"{mantissa}e-{places}") == exact, mantissa
        unit = 10.0 ** -places
        for off in (-1, 1):
            other = f"{float(text) + off * unit:.{places}f}"
            assert ets_angle(other) == sp.Float(float(other)), other
        three = rounded(k, 3)
        assert ets_angle(three) == sp.Float(float(three)), three


def test_written_digits_rule_examples():
    """The examples of docs/models.md: 4 or more places snap, 3 or fewer do not; a
    trailing zero is a written digit (1.5708000 claims 7 places, π/2 is 1.5707963)."""
    for text, exact in [("1.5708", sp.pi / 2), ("-1.5708", -sp.pi / 2), ("3.14159", sp.pi),
                        ("3.1416", sp.pi), ("0.7854", sp.pi / 4), ("1.0472", sp.pi / 3),
                        ("1.57080", sp.pi / 2), ("+1.5708e0", sp.pi / 2),
                        ("0.15708e1", sp.pi / 2), ("-6.2832", -2 * sp.pi)]:
        assert ets_angle(text) == exact, text
    for text in ["1.571", "1.57", "1.5707", "1.5709", "1.5708000", "1.57080001", "0.0486795",
                 "3.142", "0.785"]:
        assert ets_angle(text) == sp.Float(float(text)), text
    # only a number written alone: an expression of decimals keeps its value
    assert ets_angle("2*0.7854") == sp.Float(2 * 0.7854)
    assert ets_angle("(1.5708)") == sp.Float(1.5708)


def test_written_digits_in_every_place_a_model_writes_an_angle():
    """DH alpha and offset, an ETS transform, base rpy and tool rpy, planar theta: each
    written 1.5708 reads as π/2 and is listed as written; `snap=False` and `snap: false`
    keep the literal (Python's float of the text)."""
    text = """kingen: 1
name: arm
dh:
  convention: standard
  links:
    - {d: 0.3, alpha: 1.5708, offset: -0.7854}
    - {a: 0.4, alpha: -1.571}
base: {t: [0, 0, 0.1], rpy: [3.14159, 0, 1.5708]}
tool: Tz(0.05) Ry(-1.5708)
"""
    robot = load_text(text, "arm.yaml")
    assert robot.links[0].alpha == sp.pi / 2 and robot.links[0].offset == -sp.pi / 4
    assert robot.links[1].alpha == sp.Float(-1.571)
    assert [e.value for e in robot.base if e.is_rotation] == [sp.pi / 2, sp.pi]
    assert [e.value for e in robot.tool if e.is_rotation] == [-sp.pi / 2]
    assert sorted(s.literal for s in robot.snaps) == sorted(
        ["1.5708", "-0.7854", "3.14159", "1.5708", "-1.5708"])
    assert "dh.links[0].alpha: 1.5708 -> pi/2" in [str(s) for s in robot.snaps]
    for literal in (load_text(text, "arm.yaml", snap=False),
                    load_text(text + "snap: false\n", "arm.yaml")):
        assert not literal.snaps and literal.links[0].alpha == sp.Float(1.5708)
        assert [e.value for e in literal.tool if e.is_rotation] == [sp.Float(-1.5708)]
    planar = load_text("kingen: 1\nname: p\nplanar: true\nets: Tx(0.5) Rz(q1)\n"
                       "tool: {t: [0.1, 0], theta: 0.5236}\n", "p.yaml")
    assert [e.value for e in planar.tool if e.is_rotation] == [sp.pi / 6]


def test_the_puma_written_with_four_places_is_the_exact_puma():
    """The Puma 560 with every ±π/2 written ±1.5708: the same model as the exact file
    (its fingerprint), so the same 8-solution closed form; literal, it is not."""
    text = (ROOT / "models" / "puma560.yaml").read_text()
    text = text.replace("alpha: pi/2", "alpha: 1.5708").replace("alpha: -pi/2",
                                                                  "alpha: -1.5708")
    assert "1.5708" in text
    robot = load_text(text, "puma.yaml")
    exact = load(ROOT / "models" / "puma560.yaml")
    assert robot.fingerprint() == exact.fingerprint()
    assert load_text(text, "puma.yaml", snap=False).fingerprint() != exact.fingerprint()
