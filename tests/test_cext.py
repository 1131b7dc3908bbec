"""The compiled Python module (`kingen MODEL --lang cext`): built through cffi, its numpy
entry points against the pure-Python module's batch functions (the other implementation)
and the numpy reference; bad shapes give a ValueError; nothing lands in generated/."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import kingen
from kingen.codegen import backends
from kingen.model import sampling
from kingen.verify import harness, reference

from helpers import ROOT

MODELS = ["puma560", "planar2r"]
TOL = 4e-15


@pytest.fixture(scope="module", params=MODELS)
def modules(request, tmp_path_factory):
    robot = kingen.load(ROOT / "models" / f"{request.param}.yaml")
    work = tmp_path_factory.mktemp(f"cext-{robot.name}")
    package = kingen.build_cext(robot, work / "build")
    py = harness.import_python(kingen.generate(robot, ["python"]), robot.name, work / "py")
    return robot, harness.import_package(package), py


def _joints(robot, m: int, seed: int = 1) -> np.ndarray:
    """Random joints, the first rows made of 0, ±π/2 and ±π, a NaN and an Inf row."""
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-np.pi, np.pi, (m, robot.n))
    Q[:40] = rng.choice(np.array([0.0, np.pi / 2, -np.pi / 2, np.pi, -np.pi]), (40, robot.n))
    Q[41, 0], Q[43, -1] = np.nan, np.inf
    return Q


def test_package_layout(modules):
    robot, cext, _ = modules
    assert cext.NAME == robot.name and cext.DOF == robot.n
    assert not hasattr(cext, "fkine")  # batch entry points only


@pytest.mark.parametrize("fname", ["fkine_batch", "jacob0_batch"])
@pytest.mark.parametrize("m", [0, 5, 1001])
def test_against_python_and_reference(modules, fname, m):
    robot, cext, py = modules
    Q = _joints(robot, max(m, 50))[:m]
    got, want = getattr(cext, fname)(Q), getattr(py, fname)(Q)
    assert got.shape == want.shape and got.dtype == np.float64
    assert np.array_equal(np.isnan(got), np.isnan(want))
    np.testing.assert_allclose(got, want, rtol=0, atol=TOL)
    ok = np.isfinite(Q).all(axis=1)
    if fname == "fkine_batch" and ok.any():
        np.testing.assert_allclose(got[ok], reference.fkine(robot, Q[ok]), rtol=0, atol=1e-12)
    # lists and integer arrays are accepted as the Python module accepts them
    if m:
        np.testing.assert_array_equal(getattr(cext, fname)(Q[:2].tolist()), got[:2])


def test_ikine_batch(modules):
    robot, cext, py = modules
    m = 2000
    Q = sampling.uniform(robot, m, seed=4)
    T = reference.fkine(robot, Q)
    if robot.planar:  # planar2r: position targets (M, 2)
        T = T[:, :2, 2].copy()
    else:
        T[7, 0, 0] = np.nan
    got, want = cext.ikine_batch(T), py.ikine_batch(T)
    assert got.shape == want.shape == (m, cext.NSOL, robot.n)
    assert np.array_equal(np.isnan(got), np.isnan(want))
    d = np.remainder(got - want + np.pi, 2 * np.pi) - np.pi  # ±pi may wrap either way
    assert np.nanmax(np.abs(d)) <= 1e-13
    # every valid row reaches its target (reference FK)
    rows = got.reshape(-1, robot.n)
    keep = np.isfinite(rows).all(axis=1)
    poses = reference.fkine(robot, rows[keep])
    aim = np.repeat(T.reshape(m, -1), cext.NSOL, axis=0)[keep]
    reach = poses[:, :2, 2] if robot.planar else poses.reshape(len(poses), -1)
    np.testing.assert_allclose(reach, aim, rtol=0, atol=1e-9)
    if not robot.planar:
        assert np.isnan(got[7]).all()
        np.testing.assert_array_equal(cext.ikine_batch(T.reshape(m, 16))[:9], got[:9])


def test_ikine_num_batch_equals_scalar_python(modules):
    """The C solver's iterates and restarts are the scalar Python ikine_num's."""
    robot, cext, py = modules
    m = 6
    T = reference.fkine(robot, sampling.uniform(robot, m, seed=5))
    Q0 = np.zeros((m, robot.n))
    status, Q, residual, iterations = cext.ikine_num_batch(T, Q0)
    assert status.shape == residual.shape == iterations.shape == (m,)
    assert Q.shape == (m, robot.n)
    for k in range(m):
        s, q, r, it = py.ikine_num(T[k].tolist(), Q0[k].tolist())
        assert (s, it) == (status[k], iterations[k])
        np.testing.assert_allclose(Q[k], q, rtol=0, atol=1e-12)
        assert abs(r - residual[k]) <= 1e-15
    ok = status == 0
    assert ok.sum() >= m - 1
    np.testing.assert_allclose(reference.fkine(robot, Q[ok]), T[ok], rtol=0, atol=1e-10)
    # an invalid target, and an option out of range
    bad = T.copy()
    bad[0, 0, 0] = np.nan
    s = cext.ikine_num_batch(bad)[0]
    assert s[0] == cext.IK_INVALID_INPUT and (s[1:] == status[1:]).all()
    s, Qb, rb, _ = cext.ikine_num_batch(T, tol=1.0)
    assert (s == cext.IK_INVALID_INPUT).all() and np.isnan(Qb).all() and np.isnan(rb).all()


def test_bad_shapes(modules):
    robot, cext, _ = modules
    n = robot.n
    for bad in (np.zeros((3, n + 1)), np.zeros(n), np.zeros((2, n, 1)), 1.0):
        for fn in (cext.fkine_batch, cext.jacob0_batch):
            with pytest.raises(ValueError, match=rf"expected an array of shape \(M, {n}\)"):
                fn(bad)
    with pytest.raises(ValueError, match=r"targets: expected an array of shape"):
        cext.ikine_batch(np.zeros((3, 5)))
    r = robot.pose_shape[0]
    with pytest.raises(ValueError, match=r"T: expected an array of shape"):
        cext.ikine_num_batch(np.zeros((3, r, r + 1)))
    T = np.broadcast_to(np.eye(r), (3, r, r))
    with pytest.raises(ValueError, match=r"Q0: expected 3 rows"):
        cext.ikine_num_batch(T, np.zeros((2, n)))
    with pytest.raises(ValueError, match=r"mask: expected 6 weights"):
        cext.ikine_num_batch(T, mask=[1, 1])


def test_all_languages_do_not_build_it():
    """`--lang all` is C and Python: the compiled module is built only on request."""
    assert "cext" not in backends.LANGUAGES
    robot = kingen.load(ROOT / "models" / "planar2r.yaml")
    assert not [f for f in kingen.generate(robot) if "cext" in f or "_batch" in f]


def test_cli_builds_into_out(tmp_path):
    run = subprocess.run([sys.executable, "-m", "kingen.cli", str(ROOT / "models" /
                          "planar2r.yaml"), "--lang", "cext", "--out", str(tmp_path)],
                         capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert f"built {tmp_path / 'planar2r_cext'}" in run.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["planar2r_cext"]
    code = ("import numpy, planar2r_cext as m; "
            "print(m.fkine_batch(numpy.zeros((3, 2))).shape)")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, check=True,
                         capture_output=True, text=True).stdout
    assert out.strip() == "(3, 3, 3)"
    bad = subprocess.run([sys.executable, "-m", "kingen.cli", "planar2r", "--lang", "cext",
                          "--real", "float", "--out", str(tmp_path)], capture_output=True,
                         text=True, cwd=tmp_path)
    assert bad.returncode == 2 and "--real double" in bad.stderr
