"""Closed-form IK: the reference facts, the oracle's 54 × 8 Puma solutions, unreachable
and invalid targets, singularities, unsupported classes. The random check (10,000
configurations per model, 20 % at degenerate joint values) runs for every model in
test_codegen.py::test_numerical_check_passes through `kingen.check`."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

import kingen
from kingen.cli import main
from kingen.verify import check, harness, ikine, reference

from helpers import ORACLE, ROOT, load_model

PI = math.pi
_built: dict[str, harness.Built] = {}
_tmp = tempfile.TemporaryDirectory(prefix="kingen-ik-")


def built(name: str) -> harness.Built:
    if name not in _built:
        robot = load_model(name)
        _built[name] = harness.build(robot, kingen.generate(robot, ["c", "python"]),
                                     Path(_tmp.name) / name, kingen.closed_form(robot))
    return _built[name]


def solve_all(name: str, target) -> dict[str, np.ndarray]:
    """ikine in C, Python and numpy batch for one target: language → (NSOL, DOF)."""
    b = built(name)
    sol = kingen.solve_ik(b.robot)
    x = np.asarray(target, dtype=float).reshape(1, -1)
    return {"C": ikine.c_ikine(b, sol, x)[0],
            "C config": ikine.c_ikine_config(b, sol, x)[0],
            "Python": np.array(b.py.ikine(list(x[0])), dtype=float),
            "numpy": b.py.ikine_batch(x)[0]}


def wrapped(d):
    return (np.asarray(d) + PI) % (2 * PI) - PI


def pose(name, q):
    return reference.fkine(load_model(name), np.array([q], dtype=float))[0]


@pytest.mark.parametrize("lang", ["C", "C config", "Python", "numpy"])
def test_puma_qn_ruf_is_qn_and_the_listed_solution_is_among_them(lang):
    robot = load_model("puma560")
    qn = robot.config_values("qn")
    S = solve_all("puma560", pose("puma560", qn))[lang]
    names = kingen.kinematics.ikine.solution.config_letters(kingen.solve_ik(robot))
    assert names[4] == "ruf"
    np.testing.assert_allclose(wrapped(S[4] - qn), 0, atol=1e-12)
    other = np.array([2.6486, -3.9270, 0.0940, 2.5326, 0.9743, 0.3734])
    assert min(np.abs(wrapped(row - other)).max() for row in S) < 2e-4
    assert not np.isnan(S).any()  # all 8 reachable


@pytest.mark.parametrize("lang", ["C", "C config", "Python", "numpy"])
def test_puma_unreachable(lang):
    T = np.eye(4)
    T[:3, 3] = (3, 0, 0)
    S = solve_all("puma560", T)[lang]
    assert np.isnan(S).all()


def test_puma_ikine_returns_the_count():
    b = built("puma560")
    ffi, fn = b.ffi, b.lib.puma560_ikine
    q = ffi.new("double[8][6]")
    far = np.eye(4)
    far[:3, 3] = (3, 0, 0)
    assert fn(ffi.new("double[]", far.reshape(-1).tolist()), q) == 0
    T = pose("puma560", [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    assert fn(ffi.new("double[]", T.reshape(-1).tolist()), q) == 8


@pytest.mark.parametrize("bad", ["nan", "inf", "skew", "scaled"])
def test_invalid_targets_give_no_solution(bad):
    T = pose("puma560", [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    if bad == "nan":
        T[0, 3] = math.nan
    elif bad == "inf":
        T[1, 1] = math.inf
    elif bad == "skew":
        T[0, 1] += 1e-3
    else:
        T[:3, :3] *= 1.01
    for lang, S in solve_all("puma560", T).items():
        assert np.isnan(S).all(), lang


@pytest.mark.parametrize("lang", ["C", "C config", "Python", "numpy"])
def test_puma_wrist_singularity(lang):
    q = np.array([0, PI / 4, PI, 0.1, 0, 0.2])
    T = pose("puma560", q)
    S = solve_all("puma560", T)[lang]
    valid = S[~np.isnan(S).any(axis=1)]
    assert len(valid) == 8  # finite angles, not NaN
    np.testing.assert_allclose(reference.fkine(load_model("puma560"), valid),
                               np.broadcast_to(T, (8, 4, 4)), atol=1e-12)
    sums = [abs(wrapped(r[3] + r[5] - 0.3)) for r in valid
            if abs(wrapped(r[:3] - q[:3])).max() < 1e-9 and abs(r[4]) < 1e-9]
    assert sums and min(sums) < 1e-9  # the original arm, with q4 + q6 = 0.3


def test_planar_2r_both_solutions():
    for lang, S in solve_all("planar2r", [0.6, 0.7]).items():
        assert min(np.abs(row - (-0.2295, 2.1833)).max() for row in S) < 1.5e-4, lang
        assert not np.isnan(S).any()
        x, y = 0.6, 0.7  # closed form of the reference: q2 = ±acos((x²+y²−2)/2)
        np.testing.assert_allclose(sorted(S[:, 1]), sorted([
            -math.acos((x * x + y * y - 2) / 2), math.acos((x * x + y * y - 2) / 2)]),
            atol=1e-12)


def rpy_xyz(roll, pitch, yaw):
    """The toolbox's rpy2r(..., order="xyz"), the manipulator convention (tool z is the
    approach axis): R = Rx(yaw) Ry(pitch) Rz(roll)."""
    cr, sr, cp, sp_, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (math.cos, math.sin))
    Rz = np.array([[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]])
    Ry = np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
    Rx = np.array([[1, 0, 0], [0, cy, -sy], [0, sy, cy]])
    return Rx @ Ry @ Rz


def test_cobra600_target():
    T = np.eye(4)
    T[:3, :3] = rpy_xyz(*np.radians([30, 40, 160]))
    T[:3, 3] = (0.4, -0.3, 0.2)
    # roll and pitch are ignored: the yaw solved is the rotation about the tool axis
    # closest to the target's, which is what the reference's masked solution converged to.
    for target in (T,):
        b = built("cobra600")
        S = ikine.c_ikine(b, kingen.solve_ik(b.robot), target.reshape(1, -1))[0]
        assert all(abs(r[2] - 0.1870) < 5e-5 for r in S)
        best = min(S, key=lambda r: abs(r[0] + 0.1110))
        np.testing.assert_allclose(best, (-0.1110, -1.1760, 0.1870, -0.8916), atol=2e-4)
        reached = pose("cobra600", best)
        np.testing.assert_allclose(reached[:3, 3], (0.4, -0.3, 0.2), atol=1e-12)
        assert math.isclose(math.degrees(math.atan2(-reached[1, 0], reached[0, 0])), 22.7,
                            abs_tol=0.05)


def test_oracle_puma_solutions_all_configurations():
    """54 poses × 8 configurations of roboticstoolbox-python's ikine_a, same names."""
    data = json.loads((ORACLE / "Puma560.json").read_text())
    name = "puma560_pedestal"
    sol = kingen.solve_ik(load_model(name))
    names = kingen.kinematics.ikine.solution.config_letters(sol)
    assert sorted(names) == sorted(data["ikine_a"]["configs"])
    compared = singular = 0
    for item in data["ikine_a"]["poses"]:
        S = solve_all(name, np.array(item["T"]))["C"]
        for label, want in item["sols"].items():
            want = np.array(want)
            got = S[names.index(label)]
            d = np.abs(wrapped(got - want))
            if abs(math.sin(want[4])) < 1e-6:  # wrist singular: only q4 + q6 is defined
                singular += 1
                assert d[[0, 1, 2, 4]].max() < 1e-7
                assert abs(wrapped(got[3] + got[5] - want[3] - want[5])) < 1e-7
            else:
                assert d.max() < 1e-7, (item["source"], label, got, want)
            compared += 1
    assert compared == 54 * 8 and singular < compared // 4


def test_within_limits():
    b = built("puma560")
    robot = b.robot
    inside = [0.0] * 6
    outside = [0.0, 0.0, 0.0, 0.0, 2.0, 0.0]  # q5 limit is ±100°
    assert b.lib.puma560_within_limits(b.ffi.new("double[]", inside)) == 1
    assert b.lib.puma560_within_limits(b.ffi.new("double[]", outside)) == 0
    assert b.py.within_limits(inside) and not b.py.within_limits(outside)
    assert robot.joint_limits()[4][1] < 2.0


@pytest.mark.parametrize("model, nsol, cls", [
    ("planar2r", 2, "position"), ("planar3r", 2, "planar 3R"), ("planar_rp", 1, "position"),
    ("leg", 4, "position"), ("cobra600", 2, "SCARA"), ("puma560", 8, "spherical wrist"),
    ("puma560_ets", 8, "spherical wrist"), ("irb140", 8, "spherical wrist"),
    ("stanford", 4, "spherical wrist"), ("puma560_pedestal", 8, "spherical wrist"),
])
def test_classes_recognised(model, nsol, cls):
    sol = kingen.solve_ik(load_model(model))
    assert (sol.nsol, sol.cls) == (nsol, cls)
    header = (ROOT / "generated" / model / f"{model}.h").read_text()
    assert f"#define {model.upper()}_NSOL {nsol}" in header
    assert f"int {model}_ikine(" in header and f"int {model}_ikine_config(" in header


@pytest.mark.parametrize("model, why", [
    ("hyper3d", "10-joint spatial arm .*yaw-pitch 4R/5R arms.*7-joint arms with a free "
                r"joint \(8-joint arms with two\); use the numerical IK"),
    ("planar1r", "planar R"), ("baxter_left", "7-joint"),
])
def test_unsupported_classes_say_why(model, why):
    with pytest.raises(kingen.IKError, match=why):
        kingen.kinematics.ikine.derive(load_model(model))
    header = (ROOT / "generated" / model / f"{model}.h").read_text()
    assert f"int {model}_ikine(" not in header and f"{model}_NSOL" not in header.upper()


def test_no_spherical_wrist_is_explained():
    text = """kingen: 1
name: offset_wrist
dh:
  convention: standard
  links:
    - {alpha: pi/2}
    - {a: 0.4}
    - {a: 0.02, alpha: -pi/2}
    - {d: 0.4, alpha: pi/2}
    - {a: 0.05, alpha: -pi/2}
    - {}
"""
    # a5 = 0.05 is the common normal of axes 5 and 6; axes 2, 3 are parallel, 4 is not
    with pytest.raises(kingen.IKError, match="axes 4, 5, 6 do not meet in one point: closest "
                       r"approach 0.05 m between 5 and 6: no spherical wrist; axes 2, 3, 4 "
                       "are not parallel: 90° between 3 and 4"):
        kingen.kinematics.ikine.derive(kingen.load_text(text, "offset_wrist.yaml"))


def test_ik_show_cli(capsys):
    assert main(["ik", str(ROOT / "models" / "puma560.yaml"), "--show"]) == 0
    out = capsys.readouterr().out
    assert "spherical wrist" in out and "8 solutions" in out and "q1 = " in out
    assert "4 = ruf" in out
    baxter = str(ROOT / "models" / "baxter_left.yaml")
    assert main(["ik", baxter]) == 3  # a valid model without a closed form: not bad input
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"kingen: {baxter}: no closed-form IK: ")
    assert "7-joint" in err and "baxter_left_ikine_num" in err


def test_generation_says_which_ik_it_emitted(capsys, tmp_path):
    for model, want in (("puma560", "closed-form IK: spherical wrist, 8 solutions"),
                        ("baxter_left", "no closed-form IK (7-joint")):
        assert main([str(ROOT / "models" / f"{model}.yaml"), "--lang", "c", "--out",
                     str(tmp_path / model)]) == 0
        notes = [ln for ln in capsys.readouterr().err.splitlines() if "note:" in ln]
        assert len(notes) == 1 and want in notes[0] and f"{model}_ikine_num" in notes[0]


def test_closed_pipe_exits_quietly():
    """Regression: `kingen ik MODEL --latex | head -1` could end in `internal error:
    BrokenPipeError` (exit 70). The reader here closes before kingen writes."""
    proc = subprocess.Popen([sys.executable, "-m", "kingen.cli", "ik",
                             str(ROOT / "models" / "planar2r.yaml"), "--latex"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141 and err == "", err


def test_ikine_sym_latex():
    steps = kingen.ikine_sym(load_model("planar2r"))
    latex = steps.latex()
    assert latex[0].startswith("q_{2} = ") and "\\arccos" in latex[0]


VARIANTS = {
    "modified DH (Craig's Puma table)": """kingen: 1
name: puma_craig
dh:
  convention: modified
  links:
    - {alpha: 0, a: 0, d: 0}
    - {alpha: -pi/2, a: 0, d: 0}
    - {alpha: 0, a: 0.4318, d: 0.15}
    - {alpha: -pi/2, a: 0.0203, d: 0.4318}
    - {alpha: pi/2, a: 0, d: 0}
    - {alpha: -pi/2, a: 0, d: 0}
""",
    "base, tool, offsets and flips": """kingen: 1
name: puma_odd
dh:
  convention: standard
  links:
    - {theta: q1, d: 0.1, a: 0, alpha: pi/2}
    - {theta: q2, d: 0, a: 0.4318, alpha: 0, offset: 0.3}
    - {theta: q3, d: 0.15, a: 0.0203, alpha: -pi/2, flip: true}
    - {theta: q4, d: 0.4318, a: 0, alpha: pi/2, offset: -17.5deg}
    - {theta: q5, d: 0, a: 0, alpha: -pi/2, flip: true}
    - {theta: q6, d: 0, a: 0, alpha: 0, offset: pi}
base: "Tz(0.5) Rz(30deg) Tx(0.1)"
tool: {t: [0.01, 0.02, 0.1], rpy: [0.2, -0.1, 0.3]}
""",
    "ETS with arbitrary constant rotations at base and tool": """kingen: 1
name: puma_ets_odd
parameters: {L2: -0.2337, L3: 0.4318, L4: 0.0203, L5: 0.0837, L6: 0.4318}
ets: >-
  Rx(0.3) Tz(0.2) Rz(q1) Ry(q2) Ty(L2) Tz(L3) Ry(q3) Tx(L4) Ty(L5) Tz(L6)
  Rz(q4) Ry(q5) Rz(q6) Ty(0.05) Rx(-17.5deg)
""",
}


@pytest.mark.parametrize("text", VARIANTS.values(), ids=VARIANTS.keys())
def test_spherical_wrist_variants_pass_the_random_check(text):
    robot = kingen.load_text(text, "variant.yaml")
    sol = kingen.solve_ik(robot)
    assert (sol.cls, sol.nsol) == ("spherical wrist", 8)
    report = check.check(robot, kingen.generate(robot, ["c", "python"]), kingen.closed_form(robot),
                         count=200)
    ik = [r for r in report.rows if r.function.startswith("ikine")]
    assert ik and report.ok, report.table()


def test_solutions_are_cached_by_content_not_by_name():
    """Regression: robots without a path or sha256 (e.g. `Factorisation.to_robot`) shared
    one cache entry, so two different arms got the same `Solution` back."""
    f = kingen.factor("Rz(q1) Ry(q2) Tx(L1) Ry(q3) Tx(L2)")  # a 3-joint position arm
    a = f.to_robot("arm", {"L1": 0.5, "L2": 0.3})
    b = f.to_robot("arm", {"L1": 0.9, "L2": 0.2})
    assert a.fingerprint() != b.fingerprint()
    for robot in (a, b):
        sol = kingen.solve_ik(robot)
        assert sol.robot is robot
        q = np.array([[0.4, 0.7, -0.5]])
        S = ikine.numeric_solver(sol)(ikine.target_of(sol, reference.fkine(robot, q)[0]))
        valid = S[~np.isnan(S).any(axis=1)]
        tip = reference.fkine(robot, q)[0, :3, 3]  # the class solves the position
        assert len(valid) and np.abs(reference.fkine(robot, valid)[:, :3, 3] - tip).max() < 1e-12


def test_unlimited_joints_are_not_limited():
    """Regression: within_limits rejected a prismatic joint outside [-1, 1] on a model
    without qlim, although it documents the model's joint limits. The planar RP arm
    without limits: q2 = 5 m is within limits, q1 = 0.3 of the limited copy is not."""
    text = (ROOT / "models" / "planar_rp.yaml").read_text()
    free = kingen.load_text("\n".join(line for line in text.splitlines()
                                      if "qlim" not in line and not line.startswith("  - ["))
                            .replace("name: planar_rp", "name: rp_free") + "\n", "rp_free.yaml")
    assert free.qlim == () and free.structure == "RP"
    b = harness.build(free, kingen.generate(free, ["c", "python"]),
                      Path(_tmp.name) / "rp_free", kingen.closed_form(free))
    q = [0.3, 5.0]
    assert b.lib.rp_free_within_limits(b.ffi.new("double[]", q)) == 1
    assert b.py.within_limits(q)
    assert b.lib.rp_free_within_limits(b.ffi.new("double[]", [math.nan, 0.0])) == 0
    assert not b.py.within_limits([math.nan, 0.0])


def test_docstrings_say_what_each_language_returns():
    """Regression: the Python `ikine` docstring said it returns the number of valid rows
    (the C convention); it returns the rows."""
    b = built("puma560")
    T = reference.fkine(b.robot, [[0.1, -0.5, 0.3, 0.2, 0.4, 0.6]])[0]
    rows = b.py.ikine(T.tolist())
    assert len(rows) == 8 and all(len(r) == 6 for r in rows)
    assert "number of valid rows" not in b.py.ikine.__doc__
    assert "Returns NSOL rows" in b.py.ikine.__doc__
    assert "returns 0" not in b.py.ikine_config.__doc__.lower()
    header = (ROOT / "generated" / "puma560" / "puma560.h").read_text()
    assert "Returns the number of valid rows. */\nint puma560_ikine(" in header
