"""Jacobians and manipulability (issue 5) for every model in models/.

Everything is compared with central finite differences of kingen's independent numpy
reference (`kingen.verify.jacobian.fd_jacobians`), never with kingen's own symbolic path, at
the 1000 random + named configurations of the check, in C, scalar Python and numpy;
and at the poses of tests/data/oracle for the committed models written from it.

The code under test is the committed generated/<name>/ (test_codegen checks that it is
what the models give today); the C is built once per model as a shared library
(gcc -O1) and loaded with cffi's ABI mode, which keeps this file fast.
"""

from __future__ import annotations

import json
import re
import subprocess
import tempfile
from pathlib import Path

import cffi
import numpy as np
import pytest
import sympy as sp

import kingen
from kingen.codegen.lower import jacobian as lower_jacobian
from kingen.codegen.lower.fkine import fkine_function
from kingen.kinematics import jacobian as kjac
from kingen.model import joint_symbol
from kingen.model.sampling import with_named as sample_configurations
from kingen.verify import harness, jacobian, reference
from kingen.verify.harness import Built, cdef_from_header, import_python
from kingen.verify.report import CheckReport

from helpers import MODELS, ORACLE, ROOT, load_model

GENERATED = ROOT / "generated"
NAMES = [m.stem for m in MODELS]
ORACLE_OF = {"puma560_pedestal": "Puma560", "stanford": "Stanford", "irb140": "IRB140",
             "panda": "Panda", "cobra600": "Cobra600", "baxter_left": "Baxter_left",
             "hyper3d": "Hyper3d", "planar2r": "Planar2", "planar3r": "Planar3",
             "hyper": "Hyper"}

_built: dict[str, Built] = {}
_tmp = tempfile.TemporaryDirectory(prefix="kingen-test-jacobian-")


def built(name: str) -> Built:
    """generated/<name> loaded: the C through cffi (ABI mode), the Python module."""
    if name not in _built:
        robot = load_model(name)
        src = GENERATED / name
        work = Path(_tmp.name) / name
        work.mkdir()
        so = work / f"lib{name}.so"
        subprocess.run(["gcc", "-std=c99", "-O1", "-shared", "-fPIC", str(src / f"{name}.c"),
                        "-o", str(so), "-lm"], check=True, capture_output=True, text=True)
        ffi = cffi.FFI()
        ffi.cdef(cdef_from_header((src / f"{name}.h").read_text(encoding="utf-8")))
        lib = ffi.dlopen(str(so))
        py = import_python({f"{name}.py": (src / f"{name}.py").read_text(encoding="utf-8")},
                           name, work)
        _built[name] = Built(robot, ffi, lib, py)
    return _built[name]


@pytest.mark.parametrize("name", NAMES)
def test_against_finite_differences(name):
    """jacob0, jacobe, fkine_jacob0, manipulability(_trans) in C, Python and numpy at
    1000 random configurations within the limits and every named one."""
    b = built(name)
    Q = sample_configurations(b.robot)
    rows = jacobian.check_rows(b, Q)
    table = CheckReport(name, 1e-12, rows).table()
    assert all(r.ok for r in rows), table
    assert all(r.samples >= 1000 for r in rows)
    names = {(r.function, r.language) for r in rows}
    for f in ("jacob0", "jacobe", "manipulability", "manipulability_trans"):
        assert {(f, "C"), (f, "Python"), (f"{f}_batch", "Python/numpy")} <= names
    assert max(r.max_error for r in rows if r.tolerance == jacobian.TOLERANCE) < 1e-8


@pytest.mark.parametrize("name", sorted(ORACLE_OF))
def test_oracle_poses(name):
    """fkine_jacob0 at the oracle's configurations: T as the oracle's, J as central
    differences of the reference there."""
    b = built(name)
    data = json.loads((ORACLE / f"{ORACLE_OF[name]}.json").read_text())
    Q = np.array([c["q"] for c in data["configs"].values()] + data["samples"]["q"])
    Tor = np.array([c["T"] for c in data["configs"].values()] + data["samples"]["T"])
    (T, J), _ = harness.call(b, "fkine_jacob0", [Q], [b.robot.pose_shape,
                                                  (kjac.task_rows(b.robot), b.robot.n)])
    if b.robot.planar:
        Tor = Tor[:, [0, 1, 3]][:, :, [0, 1, 3]]
    np.testing.assert_allclose(T, Tor, rtol=0, atol=1e-12)
    np.testing.assert_allclose(J, jacobian.fd_jacobians(b.robot, Q)[0], rtol=0, atol=1e-7)
    Tpy, Jpy = b.py.fkine_jacob0_batch(Q)
    np.testing.assert_allclose(Tpy, Tor, rtol=0, atol=1e-12)
    np.testing.assert_allclose(Jpy, J, rtol=0, atol=1e-13)


def test_c_contract():
    h = (GENERATED / "puma560" / "puma560.h").read_text()
    for line in ("void puma560_jacob0(const double q[PUMA560_DOF], double J[36]);",
                 "void puma560_jacobe(const double q[PUMA560_DOF], double J[36]);",
                 "void puma560_fkine_jacob0(const double q[PUMA560_DOF], double T[16], "
                 "double J[36]);",
                 "double puma560_manipulability(const double q[PUMA560_DOF]);",
                 "double puma560_manipulability_trans(const double q[PUMA560_DOF]);"):
        assert line in h
    planar = (GENERATED / "planar2r" / "planar2r.h").read_text()
    assert "void planar2r_jacob0(const double q[PLANAR2R_DOF], double J[6]);" in planar
    assert "void planar2r_fkine_jacob0(const double q[PLANAR2R_DOF], double T[9], " \
           "double J[6]);" in planar


def test_shapes_and_row_order():
    """6xN (vx vy vz wx wy wz) spatial, 3xN (vx vy wz) planar; row-major in C."""
    b = built("planar2r")
    q = [0.3, -0.4]
    J = np.array(b.py.jacob0(q))
    assert J.shape == (3, 2)
    # planar 2R, unit links: v = (-y, x) about the base; the third row is wz = 1
    T = reference.fkine(b.robot, q)[0]
    np.testing.assert_allclose(J[:, 0], [-T[1, 2], T[0, 2], 1], atol=1e-15)
    assert b.py.jacob0_batch(np.zeros((4, 2))).shape == (4, 3, 2)
    c = harness.call(b, "jacob0", [np.array([q])], [(6,)])[0][0][0]
    np.testing.assert_array_equal(c, J.reshape(-1))
    p = built("puma560")
    assert np.array(p.py.jacobe([0.1] * 6)).shape == (6, 6)
    T, J = p.py.fkine_jacob0_batch(np.zeros((3, 6)))
    assert T.shape == (3, 4, 4) and J.shape == (3, 6, 6)


def test_prismatic_columns():
    """Prismatic joints: v = the joint axis in the world, ω = 0 (Stanford's third joint,
    the Cobra's vertical quill pointing down, the planar RP's radial link)."""
    st = built("stanford")
    Q = sample_configurations(st.robot, 20)
    for q in Q:
        J = np.array(st.py.jacob0(q.tolist()))
        assert np.all(J[3:, 2] == 0.0)
        np.testing.assert_allclose(np.linalg.norm(J[:3, 2]), 1.0, atol=1e-15)
    cobra = built("cobra600")
    J = np.array(cobra.py.jacob0([0.2, 0.3, 0.1, 0.4]))
    np.testing.assert_allclose(J[:, 2], [0, 0, -1, 0, 0, 0], atol=1e-15)
    rp = built("planar_rp")
    J = np.array(rp.py.jacob0([0.5, 0.7]))
    np.testing.assert_allclose(J[:, 1], [np.cos(0.5), np.sin(0.5), 0], atol=1e-15)


def test_manipulability_at_the_wrist_singularity():
    """q5 = 0 (axes 4 and 6 aligned): w drops to zero in every language; the
    translational manipulability does not see the wrist."""
    b = built("puma560")
    qs = [0.0, np.pi / 4, np.pi, 0.1, 0.0, 0.2]
    qn = b.robot.config_values("qn")
    for w in (b.py.manipulability,
              lambda q: harness.call(b, "manipulability", [np.array([q])], [])[1][0],
              lambda q: b.py.manipulability_batch(np.array([q]))[0]):
        assert w(qs) < 1e-12
        assert w(qn) > 1e-3
    assert b.py.manipulability_trans(qs) > 1e-3
    # approaching the singularity, w falls continuously with q5 (w ~ |sin q5|)
    ws = [b.py.manipulability([0.0, np.pi / 4, np.pi, 0.1, q5, 0.2]) for q5 in
          (0.4, 0.2, 0.1, 0.05, 0.0)]
    assert all(a > c for a, c in zip(ws, ws[1:], strict=False))
    np.testing.assert_allclose(ws[3] / ws[2], np.sin(0.05) / np.sin(0.1), rtol=1e-9)


def test_manipulability_under_actuated_and_redundant():
    """w is the product of the singular values: J^T J for the 4-joint SCARA (6 rows),
    J J^T for the 7-joint Panda; equal to numpy's SVD of the finite-difference J."""
    for name in ("cobra600", "panda", "planar1r"):
        b = built(name)
        Q = sample_configurations(b.robot, 50)
        j0 = jacobian.fd_jacobians(b.robot, Q)[0]
        want = np.prod(np.linalg.svd(j0, compute_uv=False), axis=1)
        got = np.array([b.py.manipulability(q.tolist()) for q in Q])
        np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-9)
        assert np.all(want > 0)


def test_symbolic_jacobian():
    """jacob0_sym is the same function as the generated code and as finite
    differences; symbolic=True keeps named constants."""
    robot = load_model("puma560")
    Js = kingen.jacob0_sym(robot)
    assert Js.shape == (6, 6)
    q = [joint_symbol(j) for j in range(6)]
    f = sp.lambdify(q, Js.tolist(), "math")
    Q = sample_configurations(robot, 20)
    got = np.array([np.array(f(*row), dtype=float) for row in Q])
    np.testing.assert_allclose(got, jacobian.fd_jacobians(robot, Q)[0], atol=1e-7)
    b = built("puma560")
    np.testing.assert_allclose(got, b.py.jacob0_batch(Q), atol=1e-13)
    # exact: at q = 0 the Puma's world Jacobian has exact zeros and ones
    J0 = Js.subs(dict.fromkeys(q, 0))
    assert J0[5, 0] == 1 and J0[3, 3] == 0 and J0[2, 0] == 0
    leg = kingen.jacob0_sym(load_model("leg"), symbolic=True)
    assert {s.name for s in leg.free_symbols} == {"q1", "q2", "q3", "L1", "L2"}
    assert kjac.jacobe_sym(load_model("planar2r")).shape == (3, 2)


def test_jacobian_shares_the_forward_kinematics():
    """fkine_jacob0 shares its subexpressions: the Jacobian adds fewer operations to the
    FK than it costs alone (counts after CSE; both need the same six sin/cos pairs, which
    dominate the time), and jacob0 skips the last joint where it cannot matter (Puma:
    five sin/cos pairs)."""
    robot = load_model("puma560")
    fns = {f.name: f for f in lower_jacobian.functions(robot)}

    fk = fkine_function(robot).operation_count()
    j0 = fns["jacob0"].operation_count()
    both = fns["fkine_jacob0"].operation_count()
    assert both - fk < 0.7 * j0, (fk, j0, both)
    assert fns["fkine_jacob0"].function_calls() == {"cos": 6, "sin": 6}
    assert fns["jacob0"].function_calls() == {"cos": 5, "sin": 5}
    src = (GENERATED / "puma560" / "puma560.c").read_text()
    assert "puma560_fkine_jacob0: " in src
    assert not re.search(r"\bstatic\b(?![^;{]*\()", src)  # static functions only, no data
