"""URDF input: the command line (`kingen ARM.urdf`, `kingen import`), exactness (snapping),
bad and hostile URDFs. Chains are compared with Pinocchio in test_urdf.py."""

from __future__ import annotations

import importlib.metadata
import math
import random
import re
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import kingen
from kingen import cli
from kingen.model import urdf
from kingen.model.errors import ModelError
from kingen.verify import reference
from kingen.verify import urdf as vurdf

ROBOTS = Path(str(importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")))
UR5 = ROBOTS / "ur_description/urdf/ur5_robot.urdf"
ROOT = Path(__file__).resolve().parent.parent

TWO = """<?xml version="1.0"?>
<robot name="two">
  <link name="a"/>
  <link name="b"/>
  <link name="c"/>
  <joint name="j1" type="revolute">
    <parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="b"/><child link="c"/>
    <origin xyz="0.3 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0.6 0 0.8"/>
  </joint>
</robot>
"""


def _write(tmp_path: Path, text: str, name: str = "arm.urdf") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    status = cli.main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


# ---------------------------------------------------------------- semantics

def test_joint_types_axes_and_limits(tmp_path):
    robot = kingen.load(_write(tmp_path, TWO))
    assert robot.name == "two" and robot.structure == "RR"
    assert robot.qlim == ((-1.0, 1.0), None)  # a continuous joint has no limits
    # the unaligned axis (0.6, 0, 0.8) is rotated onto z and back
    assert str(robot.chain) == ("Tz(0.5) Rz(q1) Tx(0.3) Rx(pi/2) Ry(0.643501108793284) "
                                "Rz(q2) Ry(-0.643501108793284)")
    assert [str(s) for s in robot.snaps] == ["joint j2: origin rpy roll: "
                                             "1.5707963267948966 -> pi/2"]
    assert robot.urdf.joints == ("j1", "j2") and (robot.urdf.base, robot.urdf.tip) == ("a", "c")


@pytest.mark.parametrize("axis", ["0.6 0 0.8", "1 1 1", "0 -0.28 0.96", "-1 0 0", "0 0 -1",
                                  "0.70710678118654757 0.70710678118654757 0"])
@pytest.mark.parametrize("jtype", ["revolute", "prismatic"])
def test_any_unit_axis_matches_pinocchio(tmp_path, axis, jtype):
    """Unaligned and negative axes, revolute and prismatic, against Pinocchio."""
    text = TWO.replace("0.6 0 0.8", axis).replace('type="continuous"', f'type="{jtype}"')
    text = text.replace(f'<axis xyz="{axis}"/>', f'<axis xyz="{axis}"/><limit lower="-1" '
                        'upper="1" effort="1" velocity="1"/>')
    text = text.replace('rpy="1.5707963267948966 0 0"', 'rpy="0.3 -0.2 1.1"')
    path = _write(tmp_path, text)
    robot = kingen.load(path, snap=False)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    Q = vurdf.samples(robot, 200)
    got = reference.fkine(robot, Q)
    tip = model.getFrameId("c")
    for q, T in zip(Q, got, strict=True):
        pin.framesForwardKinematics(model, data, q)
        assert np.abs(data.oMf[tip].homogeneous - T).max() <= 1e-12


def test_tree_needs_a_tip_and_lists_its_leaves(tmp_path):
    text = TWO.replace('<link name="c"/>', '<link name="c"/>\n  <link name="d"/>').replace(
        "</robot>", '<joint name="j3" type="fixed"><parent link="b"/><child link="d"/>'
        "</joint>\n</robot>")
    path = _write(tmp_path, text)
    with pytest.raises(ModelError, match=r"2 leaf links below 'a' \(c, d\): expected --tip"):
        kingen.load(path)
    assert kingen.load(path, tip="c").n == 2
    assert kingen.load(path, tip="d").n == 1
    with pytest.raises(ModelError, match=r"--tip 'zz' is not a link of the URDF"):
        kingen.load(path, tip="zz")
    with pytest.raises(ModelError, match=r"link 'd' is not below link 'c'"):
        kingen.load(path, base="c", tip="d")


def test_base_and_tip_of_a_tree_give_the_path_between_them():
    robot = kingen.load(ROBOTS / "baxter_description/urdf/baxter.urdf", base="torso",
                        tip="left_gripper", name="baxter_left")
    assert robot.n == 7 and robot.urdf.joints[0] == "left_s0"
    assert robot.urdf.joints[-1] == "left_w2"


def test_decimal_angles_in_yaml_give_the_closed_form(tmp_path):
    """A DH model writing alpha as -1.5707963267948966 (as the KR5's does) is read as
    -pi/2, so its spherical wrist is found: 8 solutions, as with `alpha: -pi/2`."""
    text = (ROOT / "models" / "puma560.yaml").read_text()
    text = text.replace("alpha: pi/2", "alpha: 1.5707963267948966").replace(
        "alpha: -pi/2", "alpha: -1.5707963267948966")
    robot = kingen.load_text(text, "kr5.yaml")
    assert len(robot.snaps) == 4
    assert kingen.solve_ik(robot).nsol == 8
    exact = kingen.load(ROOT / "models" / "puma560.yaml")
    assert robot.fingerprint() == exact.fingerprint()
    literal = kingen.load_text(text, "kr5.yaml", snap=False)
    assert not literal.snaps and literal.fingerprint() != exact.fingerprint()
    assert kingen.load_text(text + "snap: false\n", "kr5.yaml").snaps == ()


# ---------------------------------------------------------------- command line

def test_import_then_generate_is_byte_identical(tmp_path, capsys):
    model = tmp_path / "ur5.yaml"
    status, _, err = _run(capsys, "import", str(UR5), "--base", "base_link", "--tip", "tool0",
                          "-o", str(model))
    assert status == 0, err
    text = model.read_text()
    assert "sha256: cede880fc2a987ef9dd23bbcda3e0ad1e7b1df8b58d638d100cfbff8ebc806cb" in text
    assert "base: \"base_link\"" in text and "tip: \"tool0\"" in text
    assert "Ry(pi/2) Ry(q2)" in text  # 1.57079632679 snapped
    status, _, err = _run(capsys, str(UR5), "--base", "base_link", "--tip", "tool0",
                          "--out", str(tmp_path / "a"))
    assert status == 0, err
    assert re.search(r"note: read 3 decimal values as exact \(.*1\.57079632679 -> pi/2.*\); "
                     r"largest FK difference against the literal URDF: 5\.1e-12 m in position, "
                     r"1\.5e-11 rad in orientation over 1001", err)
    status, _, err = _run(capsys, str(model), "--out", str(tmp_path / "b"))
    assert status == 0, err
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert names == ["ur5.c", "ur5.h", "ur5.py"]
    for n in names:
        assert (tmp_path / "a" / n).read_bytes() == (tmp_path / "b" / n).read_bytes(), n
    header = (tmp_path / "a" / "ur5.h").read_text()
    assert "from ur5_robot.urdf" in header and "--base base_link --tip tool0" in header


def test_no_snap_round_trips(tmp_path, capsys):
    status, out, err = _run(capsys, "import", str(UR5), "--tip", "tool0", "--no-snap")
    assert status == 0, err
    assert "snap: false" in out and "Ry(1.57079632679)" in out
    robot = kingen.load_text(out, str(tmp_path / "ur5.yaml"))
    direct = kingen.load(UR5, tip="tool0", snap=False)
    assert robot.chain == direct.chain and robot.qlim == direct.qlim and not robot.snaps


def test_check_compares_with_the_urdf_itself(tmp_path, capsys):
    path = _write(tmp_path, TWO)
    status, out, err = _run(capsys, str(path), "--check", "--lang", "python",
                            "--out", str(tmp_path / "o"))
    assert status == 0, err
    rows = [ln for ln in out.splitlines() if ln.startswith("fkine vs URDF")]
    assert len(rows) == 2 and all("1001" in r for r in rows)
    assert "literal URDF; snap difference" in rows[1]


def test_urdf_options_on_a_yaml_model_are_refused(capsys):
    status, _, err = _run(capsys, "show", str(ROOT / "models" / "puma560.yaml"), "--tip", "x")
    assert status == 2
    assert "--tip select a chain of a URDF" in err


def test_import_refuses_a_yaml_model(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["import", str(ROOT / "models" / "puma560.yaml")])
    assert e.value.code == 2 and "is not a .urdf file" in capsys.readouterr().err


# ---------------------------------------------------------------- bad input

BAD = {
    "malformed": (lambda t: t.replace("</robot>", ""), r":18:1: error: malformed XML"),
    "unknown type": (lambda t: t.replace('type="continuous"', 'type="spherical"'),
                     r":12:3: error: joint 'j2' has type 'spherical': expected revolute"),
    "missing parent link": (lambda t: t.replace('<parent link="b"/>', '<parent link="zz"/>'),
                            r":12: error: joint 'j2': parent link 'zz' is not defined"),
    "no parent element": (lambda t: t.replace('<parent link="b"/>', ""),
                          r":12:3: error: joint 'j2' has no <parent"),
    "cycle": (lambda t: t.replace('<link name="a"/>', '<link name="a"/><joint name="j0" '
                                  'type="fixed"><parent link="c"/><child link="a"/></joint>'),
              r"error: the joints form a cycle"),
    "two trees": (lambda t: t.replace('<link name="c"/>', '<link name="c"/><link name="d"/>'),
                  r":5: error: the URDF's links form 2 separate trees \(root links a, d\)"),
    "duplicate link": (lambda t: t.replace('<link name="c"/>', '<link name="c"/><link name="b"/>'),
                       r":5:\d+: error: duplicate link name 'b' \(first at line 4\)"),
    "duplicate joint": (lambda t: t.replace('name="j2"', 'name="j1"'),
                        r":12:3: error: duplicate joint name 'j1'"),
    "non-numeric": (lambda t: t.replace('xyz="0.3 0 0"', 'xyz="0.3 zero 0"'),
                    r":14:5: error: joint 'j2': <origin xyz> value 'zero' is not a number"),
    "wrong count": (lambda t: t.replace('xyz="0.3 0 0"', 'xyz="0.3 0"'),
                    r":14:5: error: joint 'j2': <origin xyz=\"0.3 0\"> has 2 values: expected 3"),
    "nan": (lambda t: t.replace('xyz="0.3 0 0"', 'xyz="nan 0 0"'),
            r":14:5: error: joint 'j2': <origin xyz> value 'nan' is not a number"),
    "inf": (lambda t: t.replace('rpy="1.5707963267948966 0 0"', 'rpy="0 1e999 0"'),
            r":14:5: error: joint 'j2': <origin rpy> value '1e999' is not finite"),
    "out of range": (lambda t: t.replace('xyz="0.3 0 0"', 'xyz="1e308 0 0"'),
                     r":14:5: error: joint 'j2': <origin xyz> value '1e308' is not finite or "
                     r"out of range: expected a magnitude of at most 1e\+06"),
    "zero axis": (lambda t: t.replace("0.6 0 0.8", "0 0 0"),
                  r":15:5: error: joint 'j2': <axis xyz=\"0 0 0\"> is zero"),
    "floating": (lambda t: t.replace('type="continuous"', 'type="floating"'),
                 r":12: error: joint 'j2' is a floating joint"),
    "planar": (lambda t: t.replace('type="continuous"', 'type="planar"'),
               r":12: error: joint 'j2' is a planar joint"),
    "mimic": (lambda t: t.replace('<axis xyz="0.6 0 0.8"/>',
                                  '<axis xyz="0.6 0 0.8"/><mimic joint="j1"/>'),
              r":12: error: joint 'j2' mimics joint 'j1'"),
    "entity declaration": (lambda t: t.replace('<?xml version="1.0"?>', '<?xml version="1.0"?>'
                                               '\n<!DOCTYPE r [<!ENTITY a "aaaa">]>'),
                           r":2:\d+: error: document type declarations"),
    "external entity": (lambda t: t.replace('<?xml version="1.0"?>', '<?xml version="1.0"?>'
                                            '\n<!DOCTYPE r SYSTEM "/etc/passwd">'),
                        r":2:\d+: error: document type declarations"),
    "billion laughs": (lambda t: '<?xml version="1.0"?>\n<!DOCTYPE lolz [<!ENTITY lol "lol">'
                       + "".join(f'<!ENTITY lol{k} "{("&lol" + str(k - 1) + ";") * 10}">'
                                 for k in range(1, 10)).replace("&lol0;", "&lol;")
                       + ']>\n<robot name="&lol9;"/>', r":2:\d+: error: document type"),
    "xacro": (lambda t: t.replace('<link name="c"/>',
                                  '<xacro:include filename="x.xacro"/><link name="c"/>'),
              r":5:3: error: <xacro:include> is a xacro macro: expected a plain URDF \(run "
              r"`xacro"),
    "not a robot": (lambda t: "<foo/>", r":1:1: error: the root element is <foo>"),
    "empty": (lambda t: "", r":1:1: error: malformed XML: no element found"),
    "no links": (lambda t: '<robot name="x"></robot>', r":1:1: error: the URDF has no <link>"),
    "too many joints": (lambda t: "<robot name=\"x\">" + "".join(f'<link name="l{k}"/>'
                        for k in range(18)) + "".join(
                        f'<joint name="j{k}" type="revolute"><parent link="l{k}"/><child '
                        f'link="l{k + 1}"/><axis xyz="0 0 1"/></joint>' for k in range(17))
                        + "</robot>", r"error: 17 joints between 'l0' and 'l17': expected at "
                        r"most 16"),
    "bad name": (lambda t: t.replace('name="two"', 'name="errno"'),
                 r"the URDF's robot name 'errno' is the name of a Python standard-library "
                 r"module.*or give one with --name"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_urdf_is_one_located_error_and_nothing_written(tmp_path, capsys, case):
    mutate, pattern = BAD[case]
    path = _write(tmp_path, mutate(TWO))
    out = tmp_path / "out"
    status, stdout, err = _run(capsys, str(path), "--out", str(out))
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"kingen: {path}"), err
    assert re.search(pattern, lines[0]), lines[0]
    assert "Traceback" not in err and not out.exists()
    status, stdout, err = _run(capsys, "import", str(path), "-o", str(tmp_path / "m.yaml"))
    assert status == 2 and not (tmp_path / "m.yaml").exists()


def test_a_file_over_the_size_limit_is_refused_unread(tmp_path, capsys):
    path = _write(tmp_path, TWO + " " * (10 * 1024 * 1024))
    status, _, err = _run(capsys, "show", str(path))
    assert status == 2 and "URDF is larger than 4 MiB" in err


def test_a_xacro_file_is_refused(tmp_path, capsys):
    path = _write(tmp_path, TWO, "arm.urdf.xacro")
    status, _, err = _run(capsys, str(path))
    assert status == 2 and "run `xacro FILE.xacro > FILE.urdf` first" in err


def test_urdf_from_standard_input(monkeypatch, capsys):
    monkeypatch.setattr("sys.stdin", __import__("io").StringIO(TWO))
    status, out, err = _run(capsys, "show", "-")
    assert status == 0 and "structure:    RR" in out


# ---------------------------------------------------------------- mutations

def _mutants(texts: list[str], count: int, seed: int = 7):
    """`count` mutations of real URDFs: numbers, names, types, attributes and bytes."""
    rng = random.Random(seed)
    numbers = ["nan", "inf", "-inf", "1e999", "", "1 2", "0x10", "1e-320", "--1", "1e308",
               "0 0 0", "abc", "1,5", "  ", "0.0000000001"]
    for k in range(count):
        t = texts[k % len(texts)]
        how = rng.randrange(6)
        if how == 0:  # a number attribute replaced
            spans = [m.span(1) for m in re.finditer(r'(?:xyz|rpy|lower|upper)="([^"]*)"', t)]
            a, b = rng.choice(spans)
            t = t[:a] + rng.choice(numbers) + t[b:]
        elif how == 1:  # a link reference renamed
            spans = [m.span(1) for m in re.finditer(r'link="([^"]*)"', t)]
            a, b = rng.choice(spans)
            t = t[:a] + rng.choice(["", "nowhere", "base_link", t[a:b] + "x"]) + t[b:]
        elif how == 2:  # a joint type changed
            spans = [m.span(1) for m in re.finditer(r'type="([^"]*)"', t)]
            a, b = rng.choice(spans)
            t = t[:a] + rng.choice(["fixed", "floating", "planar", "revolute", "continuous",
                                    "prismatic", "ball", ""]) + t[b:]
        elif how == 3:  # an element deleted or duplicated
            spans = [m.span() for m in re.finditer(r"<(?:parent|child|origin|axis|limit|link)"
                                                   r"[^>]*/>", t)]
            a, b = rng.choice(spans)
            t = t[:a] + (t[a:b] * 2 if rng.random() < 0.5 else "") + t[b:]
        elif how == 4:  # bytes changed
            i = rng.randrange(len(t))
            t = t[:i] + rng.choice(["<", ">", "&", '"', "\x00", "é", "</robot>", ""]) + \
                t[i + 1:]
        else:  # truncated
            t = t[:rng.randrange(len(t))]
        yield t


def test_ten_thousand_mutated_urdfs_end_in_a_model_or_one_located_error():
    texts = [p.read_text() for p in (UR5, ROBOTS / "panda_description/urdf/panda.urdf",
                                     ROBOTS / "so_arm_description/urdf/so101.urdf",
                                     ROBOTS / "double_pendulum_description/urdf/"
                                     "double_pendulum.urdf")]
    tips = ["tool0", "panda_hand_tcp", "gripper_frame_link", "link2", None]
    outcomes = {"model": 0, "error": 0}
    start = time.process_time()
    for k, text in enumerate(_mutants(texts, 10_000)):
        try:
            tree = urdf.read_tree(text.encode("utf-8"), "m.urdf")
            robot = urdf.to_robot(tree, tip=tips[k % 4] if k % 5 else None)
            assert robot.n >= 1
            outcomes["model"] += 1
        except ModelError as e:
            assert e.file == "m.urdf" and "\n" not in str(e)
            assert str(e).startswith("m.urdf")
            outcomes["error"] += 1
    assert outcomes["model"] > 1000 and outcomes["error"] > 1000, outcomes
    print(outcomes, f"{time.process_time() - start:.1f} s CPU")


def test_the_urdf_check_snaps_axes_as_the_model_does(tmp_path):
    """An axis written 1e-10 off z: the model reads it as z, and the check's snapped
    URDF FK does the same (the literal one differs by the snap difference)."""
    text = TWO.replace("0.6 0 0.8", "1e-10 0 1").replace(
        'rpy="1.5707963267948966 0 0"', 'rpy="0.3 0 0"').replace(
        '<origin xyz="0.3 0 0"', '<origin xyz="0.3 0 0.4"')
    robot = kingen.load(_write(tmp_path, text))
    assert "Rz(q2)" in str(robot.chain) and robot.snaps
    Q = vurdf.samples(robot, 200)
    chain = robot.urdf.chain
    exact = np.abs(vurdf.fkine(vurdf.snapped(chain), Q) - reference.fkine(robot, Q)).max()
    literal = np.abs(vurdf.fkine(chain, Q) - reference.fkine(robot, Q)).max()
    assert exact < 1e-15 < literal < 1e-9
    assert vurdf.snap_difference(robot, Q) == pytest.approx(literal, rel=0.5)


def test_urdf_rpy_written_with_four_places_snaps_and_the_note_says_by_how_much(tmp_path,
                                                                              capsys):
    """rpy written 1.5708 (as onshape-to-robot writes π/2) reads as π/2; the note gives
    the pose change against the literal URDF: 0 m (nothing follows the joint) and
    |1.5708 − π/2| = 3.67e-6 rad, the one snapped roll; --no-snap keeps 1.5708, and the
    check's snapped URDF FK agrees with the model exactly."""
    path = _write(tmp_path, TWO.replace('rpy="1.5707963267948966 0 0"', 'rpy="1.5708 0 0"'))
    robot = kingen.load(path)
    assert "Rx(pi/2)" in str(robot.chain)
    assert [str(s) for s in robot.snaps] == ["joint j2: origin rpy roll: 1.5708 -> pi/2"]
    Q = vurdf.samples(robot, 200)
    exact = np.abs(vurdf.fkine(vurdf.snapped(robot.urdf.chain), Q) - reference.fkine(robot, Q))
    assert exact.max() < 1e-15
    status, _, err = _run(capsys, "show", str(path))
    assert status == 0, err
    delta = abs(1.5708 - math.pi / 2)
    m = re.search(r"literal URDF: (\S+) m in position, (\S+) rad in orientation", err)
    assert m and float(m.group(1)) < 1e-15 and float(m.group(2)) == pytest.approx(delta,
                                                                                 rel=0.02)
    literal = kingen.load(path, snap=False)
    assert "Rx(1.5708)" in str(literal.chain) and not literal.snaps
    status, _, err = _run(capsys, "show", str(path), "--no-snap")
    assert status == 0 and "note: read" not in err
    # three places are not enough: 1.571 stays a decimal
    three = kingen.load(_write(tmp_path, TWO.replace('rpy="1.5707963267948966 0 0"',
                                                     'rpy="1.571 0 0"'), "three.urdf"))
    assert "Rx(1.571)" in str(three.chain) and not three.snaps


def test_note_for_a_yaml_model_gives_the_change_against_its_literal_self(tmp_path, capsys):
    """A DH model with alpha: 1.5708 and no URDF: the note compares with the same file
    read literally; a 0.4 m link after the axis tilted by δ = 3.67e-6 rad moves by up to
    0.4 δ (printed to 2 digits, reached within 10 % over 1001 configurations)."""
    path = tmp_path / "arm.yaml"
    path.write_text("kingen: 1\nname: arm\ndh:\n  convention: standard\n  links:\n"
                    "    - {d: 0.3, alpha: 1.5708}\n    - {a: 0.4}\n", encoding="utf-8")
    status, _, err = _run(capsys, "show", str(path))
    assert status == 0, err
    m = re.search(r"literal model: (\S+) m in position, (\S+) rad in orientation", err)
    delta = abs(1.5708 - math.pi / 2)
    assert m and float(m.group(2)) == pytest.approx(delta, rel=0.02)
    assert 0.9 * 0.4 * delta <= float(m.group(1)) <= 1.04 * 0.4 * delta
