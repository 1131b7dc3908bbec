"""The batch C (`kingen MODEL --batch`: `<name>_batch.h/.c`): strict compilers with and
without the vector flags, gcc really calling libmvec, and every batch function against the
scalar C function (the other implementation) and the numpy reference, including the
remainder of a block, n = 0 and invalid input."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import kingen
from kingen.codegen import emit
from kingen.model import sampling
from kingen.verify import harness, reference
from kingen.verify.batch import check_batch

from helpers import ROOT

STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion",
          "-Wdouble-promotion", "-Wstrict-prototypes", "-Wmissing-prototypes", "-Werror"]
MODELS = ["puma560", "ur5", "planar2r"]
TOL = 4e-15  # the batch results against the scalar function's (libmvec's sin is not libm's)
SIZES = [0, 1, 7, 8, 13, 1003]  # n = 0, within a block, one block, a remainder, many


@pytest.fixture(scope="module", params=MODELS)
def built(request, tmp_path_factory):
    robot = kingen.load(ROOT / "models" / f"{request.param}.yaml")
    files = kingen.generate(robot, ["c"], batch=True)
    work = tmp_path_factory.mktemp(f"batch-{robot.name}")
    ffi, lib = harness.compile_c(files, robot.name, work, batch=True)
    return robot, files, harness.Built(robot, ffi, lib, solution=kingen.closed_form(robot)), work


_objects: dict[tuple[str, str, bool], tuple[subprocess.CompletedProcess, Path]] = {}


def _batch_object(built, compiler: str, vector: bool):
    """`<name>_batch.c` compiled by `compiler` with the strict flags (and the vector flags)
    to an object file, once per model: test_strict_compile and test_gcc_calls_libmvec
    read the same gcc vector build. The compiler's result and the object's path."""
    robot, files, _, work = built
    key = (robot.name, compiler, vector)
    if key not in _objects:
        out = work / f"obj-{compiler}-{'vector' if vector else 'plain'}"
        emit.write_files(files, out)
        flags = STRICT + (harness.vector_flags() if vector else [])
        run = subprocess.run([compiler, *flags, "-c", f"{robot.name}_batch.c", "-o", "b.o"],
                             cwd=out, capture_output=True, text=True)
        _objects[key] = run, out / "b.o"
    return _objects[key]


def _joints(robot, m: int, seed: int = 1) -> np.ndarray:
    """Random joints within ±π, the first rows made of 0, ±π/2 and ±π, one NaN and one
    Inf row when there is room."""
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-np.pi, np.pi, (m, robot.n))
    special = np.array([0.0, np.pi / 2, -np.pi / 2, np.pi, -np.pi])
    k = min(m, 40)
    Q[:k] = rng.choice(special, (k, robot.n))
    if m > 45:
        Q[41, 0], Q[43, -1] = np.nan, np.inf
    return Q


def _out(ffi, arr: np.ndarray):
    return ffi.from_buffer("double[]", arr, require_writable=True) if arr.size else ffi.NULL


def _in(ffi, arr: np.ndarray):
    return ffi.from_buffer("double[]", arr) if arr.size else ffi.NULL


def test_no_batch_leaves_the_c_unchanged(built):
    robot, files, _, _ = built
    plain = kingen.generate(robot, ["c"])
    assert {k: v for k, v in files.items() if "_batch." not in k} == plain
    assert set(files) - set(plain) == {f"{robot.name}_batch.h", f"{robot.name}_batch.c"}


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("vector", [False, True], ids=["plain", "vector"])
def test_strict_compile(built, compiler, vector):
    """Warning-free as plain C99 and with the vector flags, for gcc and clang."""
    assert shutil.which(compiler), f"{compiler} is required (.ci/run installs it)"
    run, obj = _batch_object(built, compiler, vector)
    assert run.returncode == 0 and not run.stderr, run.stderr
    syms = subprocess.run(["nm", "--defined-only", obj.name], cwd=obj.parent, check=True,
                          capture_output=True, text=True).stdout.split("\n")
    assert {line.split()[1] for line in syms if line.strip()} <= {"T", "t", "r"}


def test_header_in_cpp(built, tmp_path):
    robot, files, _, _ = built
    emit.write_files(files, tmp_path)
    (tmp_path / "main.cpp").write_text(f'#include "{robot.name}_batch.h"\n'
                                       "int main() { return 0; }\n")
    run = subprocess.run(["g++", "-std=c++11", "-Wall", "-Wextra", "-Wpedantic", "-Werror",
                          "-c", "main.cpp", "-o", "main.o"], cwd=tmp_path,
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def test_gcc_calls_libmvec(built):
    """Built with the vector flags, gcc's kernels call libmvec's vector sin and cos."""
    run, obj = _batch_object(built, "gcc", True)
    assert run.returncode == 0, run.stderr
    undefined = subprocess.run(["nm", "--undefined-only", obj.name], cwd=obj.parent,
                               check=True, capture_output=True, text=True).stdout
    assert "_ZGV" in undefined and "v_sin" in undefined and "v_cos" in undefined, undefined


@pytest.mark.parametrize("fname", ["fkine", "jacob0"])
@pytest.mark.parametrize("m", SIZES)
def test_matches_scalar_and_reference(built, fname, m):
    robot, _, b, _ = built
    ffi, lib = b.ffi, b.lib
    Q = _joints(robot, m)
    size = (robot.pose_shape[0] * robot.pose_shape[1] if fname == "fkine"
            else (3 if robot.planar else 6) * robot.n)
    out = np.full((m, size), -7.0)
    getattr(lib, f"{robot.name}_{fname}_batch")(m, _in(ffi, Q), _out(ffi, out))
    if m == 0:
        return
    (scalar,), _ = harness.call(b, fname, [Q], [(size,)])
    assert np.array_equal(np.isnan(out), np.isnan(scalar))
    bad = ~np.isfinite(Q).all(axis=1)
    assert np.isnan(out[bad]).all() and not np.isnan(out[~bad]).any()
    np.testing.assert_allclose(out[~bad], scalar[~bad], rtol=0, atol=TOL)
    if fname == "fkine":  # the reference of the finite rows
        ref = reference.fkine(robot, Q[~bad]).reshape(-1, size)
        np.testing.assert_allclose(out[~bad], ref, rtol=0, atol=1e-12)


def _targets(robot, m: int) -> np.ndarray:
    """Reachable targets (reference FK of random joints), then invalid ones: NaN, Inf, a
    non-orthonormal rotation."""
    sol = kingen.closed_form(robot)
    Q = _joints(robot, m, seed=2)
    T = reference.fkine(robot, np.where(np.isfinite(Q), Q, 0.0))
    if sol.target.startswith("T"):
        T = T.reshape(m, robot.pose_shape[0] * robot.pose_shape[1])
        if m > 45:
            T[44, 0], T[45, 3], T[46, 1] = np.nan, np.inf, 0.5
        return T
    n = 2 if sol.target == "p2" else 3
    cols = [2, 5] if robot.planar else [3, 7, 11]
    P = T.reshape(m, robot.pose_shape[0] * robot.pose_shape[1])[:, cols[:n]].copy()
    if m > 45:
        P[44, 0], P[45, 1] = np.nan, np.inf
    return P


@pytest.mark.parametrize("m", SIZES)
def test_ikine_batch(built, m):
    robot, _, b, _ = built
    ffi, lib = b.ffi, b.lib
    sol = b.solution
    T = _targets(robot, m)
    q = np.full((m, sol.nsol, robot.n), -7.0)
    count = np.full(m, -1, dtype=np.intc)
    found = getattr(lib, f"{robot.name}_ikine_batch")(
        m, _in(ffi, T), _out(ffi, q), ffi.from_buffer("int[]", count, require_writable=True)
        if m else ffi.NULL)
    if m == 0:
        assert found == 0
        return
    (scalar,), counts = harness.call(b, "ikine", [T], [(sol.nsol, robot.n)])
    assert (count == counts).all() and found == int((counts > 0).sum())
    assert np.array_equal(np.isnan(q), np.isnan(scalar))
    # angles are wrapped to (-pi, pi]: an angle at ±pi may land on the other end
    d = np.remainder(q - scalar + np.pi, 2 * np.pi) - np.pi
    assert np.nanmax(np.abs(d), initial=0.0) <= TOL
    if m > 45:
        assert (count[44:46] == 0).all()
    # a NULL count is allowed
    q2 = np.empty_like(q)
    getattr(lib, f"{robot.name}_ikine_batch")(m, _in(ffi, T), _out(ffi, q2), ffi.NULL)
    assert np.array_equal(q2, q, equal_nan=True)


def test_ikine_num_batch_equals_scalar(built):
    robot, _, b, _ = built
    ffi, lib = b.ffi, b.lib
    m = 11
    T = reference.fkine(robot, sampling.uniform(robot, m, seed=3)).reshape(m, -1)
    T[3, 0] = np.nan  # invalid: INVALID_INPUT
    Q0 = np.zeros((m, robot.n))
    q = np.empty((m, robot.n))
    status = np.empty(m, dtype=np.intc)
    res, its = np.empty(m), np.empty(m, dtype=np.intc)
    conv = getattr(lib, f"{robot.name}_ikine_num_batch")(
        m, _in(ffi, T), _in(ffi, Q0), ffi.NULL, _out(ffi, q),
        ffi.from_buffer("int[]", status, require_writable=True), _out(ffi, res),
        ffi.from_buffer("int[]", its, require_writable=True))
    fn = getattr(lib, f"{robot.name}_ikine_num_info")
    info = ffi.new("kg_ik_info *")
    qk = ffi.new("double[]", robot.n)
    for k in range(m):
        s = fn(ffi.from_buffer("double[]", T[k].copy()), ffi.new("double[]", robot.n),
               ffi.NULL, qk, info)
        assert s == status[k] and info.iterations == its[k]
        assert np.array_equal(np.frombuffer(ffi.buffer(qk), dtype=float), q[k], equal_nan=True)
        assert res[k] == info.residual or (np.isnan(res[k]) and np.isnan(info.residual))
    assert status[3] == 3 and conv == int((status == 0).sum()) and conv >= m - 2
    # the solutions reach their targets (reference FK)
    ok = status == 0
    got = reference.fkine(robot, q[ok]).reshape(int(ok.sum()), -1)
    np.testing.assert_allclose(got, T[ok], rtol=0, atol=1e-10)


def test_check_batch_passes_and_catches_a_wrong_kernel(built):
    """kingen --check --batch: the batch C against the scalar C and the reference; an FK
    kernel with joint 1's sine halved (the scalar C left alone) fails it."""
    robot, files, b, _ = built
    report = check_batch(robot, files, b.solution, count=100)
    assert report.ok, report.table()
    names = [r.function for r in report.rows]
    assert names == ["fkine_batch", "fkine_batch", "jacob0_batch", "ikine_batch",
                     "ikine_batch"]
    assert report.rows[-1].samples == 10 * 100 + 100 + len(robot.configs) * 11
    stem = f"{robot.name}_batch.c"
    sine = "= sin(kg_in[0][kg_l]);"  # joint 1's sine in the first kernel (the FK's)
    assert files[stem].index(sine) < files[stem].index("kg_jacob0_block")
    bad = dict(files, **{stem: files[stem].replace(sine, "= 0.5 * sin(kg_in[0][kg_l]);", 1)})
    report = check_batch(robot, bad, b.solution, count=100)
    assert not report.ok
    assert any(not r.ok for r in report.rows if r.function == "fkine_batch")
