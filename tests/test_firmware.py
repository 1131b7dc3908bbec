"""The generated C on emulated Cortex-M (issue 6): cross-compiled with the strict warnings
and -Werror for a Cortex-M4F (mps2-an386) and a Cortex-M7 (mps2-an500), run under QEMU
with tests/firmware/ (startup, linker scripts, semihosting, harness.c), and its printed
results compared with the host: the numpy reference for fkine, the host-compiled double C
for every other function. Needs arm-none-eabi-gcc, newlib and qemu-system-arm: the tests
fail without them (.ci/run installs them). Figures: `python tests/firmware/report.py`."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import kingen
from kingen.codegen.lower.ikine_num import DEFAULTS, FLOAT_DEFAULTS
from kingen.verify import harness, reference

from helpers import ROOT

_spec = importlib.util.spec_from_file_location(
    "kingen_fwbuild", Path(__file__).parent / "firmware" / "fwbuild.py")
assert _spec and _spec.loader
fw = sys.modules.get(_spec.name) or importlib.util.module_from_spec(_spec)
if _spec.name not in sys.modules:   # one instance (and one render cache) for all tests
    sys.modules[_spec.name] = fw
    _spec.loader.exec_module(fw)

MODELS = ["puma560", "planar2r"]
# The builds run on the targets. "float" (the <name>_f single-precision C) plugs in here
# once its tolerances (fwbuild.TOLERANCE, RESIDUAL) are measured and settled.
REALS = ["double", "float"]
RESIDUAL = {"double": 1e-9, "float": 1e-3}   # a valid IK row must reproduce its target


def test_toolchain_installed():
    fw.require_tools()


@pytest.fixture(scope="module", params=MODELS)
def model(request, tmp_path_factory):
    """The model and its freshly generated double C compiled on the host (cffi)."""
    fw.require_tools()
    robot, files = fw.load_and_render(str(ROOT / "models" / f"{request.param}.yaml"))
    host = harness.build(robot, files, tmp_path_factory.mktemp(f"host-{robot.name}"),
                         kingen.closed_form(robot))
    return robot, host


@pytest.fixture(scope="module", params=[(t, r) for t in sorted(fw.TARGETS) for r in REALS],
                ids=lambda p: f"{p[0]}-{p[1]}")
def run(request, model, tmp_path_factory):
    """Built for the target and run under QEMU once: (robot, host, real, build, qemu,
    output)."""
    robot, host = model
    target, real = fw.TARGETS[request.param[0]], request.param[1]
    _, files = fw.load_and_render(str(ROOT / "models" / f"{robot.name}.yaml"), real)
    b = fw.build(robot, files, target,
                 tmp_path_factory.mktemp(f"{robot.name}-{target.name}-{real}"), real)
    r = fw.run_qemu(b.elf, target)
    return robot, host, real, b, r, fw.parse_output(r.stdout + r.stderr, real)


def _host_call(host, name: str, args_in: list, out_shapes: list[int], ret: bool):
    """Call <model>_<name> of the host's double build with flat inputs."""
    ffi, lib = host.ffi, host.lib
    bufs = [ffi.new("double[]", list(map(float, a))) for a in args_in]
    outs = [ffi.new("double[]", n) for n in out_shapes]
    r = getattr(lib, f"{host.robot.name}_{name}")(*bufs, *outs)
    vals = [x for o, n in zip(outs, out_shapes, strict=True) for x in ffi.unpack(o, n)]
    return vals + [r] if ret else vals


def _angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b|, an angle near ±π printed as its other wrap counting as equal."""
    d = np.abs(a - b)
    return np.minimum(d, np.abs(d - 2 * math.pi))


def _residual(robot, Q: np.ndarray, target: np.ndarray, size: int) -> float:
    """Max abs difference between the IK's target and the reference FK of solutions Q
    (position only for an arm with fewer joints than the pose has freedoms)."""
    err = np.abs(fw.pose_to_target(robot, reference.fkine(robot, Q), size) - target)
    if size == robot.pose_shape[0] ** 2 and robot.n < 3 * (robot.pose_shape[0] - 2):
        err = err.reshape(len(err), *robot.pose_shape)[:, :-1, -1]
    return float(err.max())


def test_runs_to_completion(run):
    robot, _, real, b, r, out = run
    assert r.returncode == 0, f"QEMU exit status {r.returncode}:\n{r.stderr[-2000:]}"
    assert out.complete and out.model == b.header.model and out.startup == "ok"
    assert out.real_size == (8 if real == "double" else 4)


def test_fkine_matches_host_reference(run):
    robot, _, real, b, _, out = run
    Q = b.cases.Q
    expected = reference.fkine(robot, Q).reshape(len(Q), -1)
    got = out.q["fkine"]
    assert got.shape == expected.shape
    assert np.all(np.isfinite(got))
    assert np.max(np.abs(got - expected)) <= fw.TOLERANCE[real]


def test_every_q_function_matches_host_c(run):
    """fkine, jacob0, jacobe, fkine_jacob0, manipulability, ...: whatever the header has."""
    robot, host, real, b, _, out = run
    fns = fw.q_functions(b.header, real)
    assert "fkine" in {f.name for f in fns}
    assert set(out.q) == {f.name for f in fns}
    for fn in fns:
        sizes = [p.dims[0] for p in fn.params[1:]]
        expected = np.array([_host_call(host, fn.name, [q], sizes, fn.ret == real)
                             for q in b.cases.Q])
        got = out.q[fn.name]
        assert got.shape == expected.shape, fn.name
        assert np.all(np.isfinite(got)), fn.name
        assert np.max(np.abs(got - expected)) <= fw.TOLERANCE[real], fn.name


def test_ikine_matches_host_c_and_reproduces_targets(run):
    robot, host, real, b, _, out = run
    nsol, dof = b.header.nsol, b.header.dof
    size = fw.ik_target_size(b.header)
    ffi, lib, tol = host.ffi, host.lib, fw.TOLERANCE[real]
    for c, (target, kind) in enumerate(zip(b.cases.targets, b.cases.kinds, strict=True)):
        n, q = out.ik[c]
        q = q.reshape(nsol, dof)
        tbuf = ffi.new("double[]", target.tolist())
        qbuf = ffi.new(f"double[{nsol}][{dof}]")
        n_host = getattr(lib, f"{robot.name}_ikine")(tbuf, qbuf)
        q_host = np.array([ffi.unpack(qbuf[k], dof) for k in range(nsol)])
        valid = np.all(np.isfinite(q), axis=1)
        assert n == n_host == int(valid.sum()), (kind, c)
        assert np.array_equal(valid, np.all(np.isfinite(q_host), axis=1)), (kind, c)
        assert np.all(np.isnan(q[~valid])), (kind, c)
        if valid.any():
            if real == "double":  # float angles: only the residual (q4/q6 singular pairs)
                assert np.max(_angle_diff(q[valid], q_host[valid])) <= tol, (kind, c)
            assert _residual(robot, q[valid], target, size) <= RESIDUAL[real], (kind, c)
        for config in range(nsol):
            # ikine_config: as on the host, valid exactly when ikine's row is, and then a
            # solution too (not always ikine's row: at a wrist singularity q4 and q6 are
            # only determined together).
            ret, qc = out.ikc[c, config]
            qc_host = ffi.new(f"double[{dof}]")
            ret_host = getattr(lib, f"{robot.name}_ikine_config")(tbuf, config, qc_host)
            assert (ret == 0) == (ret_host == 0) == bool(valid[config]), (kind, c, config)
            if ret == 0:
                if real == "double":
                    assert np.max(_angle_diff(qc, np.array(ffi.unpack(qc_host, dof)))) <= tol
                assert _residual(robot, qc[None], target, size) <= RESIDUAL[real], (kind, c)
            else:
                assert np.all(np.isnan(qc)), (kind, c, config)
        assert out.target_valid[c] == (0 if kind in ("nan", "not-orthonormal") else 1)
        if kind == "reachable":
            assert n >= 1, c
        else:
            assert n == 0, (kind, c)        # unreachable or invalid: nothing on the target
    assert "unreachable" in b.cases.kinds


# The numerical IK's default tolerance on the residual, and how well a converged solution
# reproduces its target (max abs pose element, numpy reference FK in double).
NUM_TOL = {"double": DEFAULTS["tol"], "float": FLOAT_DEFAULTS["tol"]}
NUM_REPRODUCE = {"double": 1e-9, "float": 5e-5}


def test_ikine_num_converges_on_target(run):
    """<name>_ikine_num and, in float, <name>_f_ikine_num from q0 = 0 with the default
    options on the target: converged within the default tol (double 1e-12, float 1e-5),
    and the solution reproduces its target with the host's double reference FK."""
    robot, _, real, b, _, out = run
    if b.cases.num_targets is None:
        pytest.skip(f"no {b.header.model}_ikine_num")
    assert len(out.ikn) == len(b.cases.num_targets)
    for c, target in enumerate(b.cases.num_targets):
        status, q, residual = out.ikn[c]
        assert status == 0 and residual <= NUM_TOL[real], (c, status, residual)
        T = reference.fkine(robot, q)[0].reshape(-1)
        assert np.max(np.abs(T - target)) <= NUM_REPRODUCE[real], c


def test_code_size_and_stack_use_reported(run):
    """Every function of the header has a code size and a bounded, static stack frame;
    the generated object has no data or bss (nothing but code and constants)."""
    robot, _, real, b, _, out = run
    sizes, stack, worst = fw.function_sizes(b), fw.stack_usage(b), fw.stack_worst(b)
    for fn in b.header.functions.values():
        assert sizes.get(fn.symbol, 0) > 0, fn.symbol
        assert stack[fn.symbol][1] == "static", (fn.symbol, stack[fn.symbol])
        assert worst[fn.symbol] >= stack[fn.symbol][0]
    # measured on the target (stack painting, libm included): every function run has a
    # figure, within the painted 32 KB
    run_names = {f.name for f in fw.q_functions(b.header, real)}
    run_names |= {"ikine", "ikine_config", "target_valid"} if b.cases.targets is not None else set()
    run_names |= {"ikine_num"} if b.cases.num_targets is not None else set()
    assert set(out.stack) == run_names
    assert all(0 < v < 32768 - 32 for v in out.stack.values()), out.stack
    obj = fw.object_size(b)
    assert obj["data"] == 0 and obj["bss"] == 0 and obj["text"] > 0


@pytest.mark.parametrize("target", sorted(fw.TARGETS))
def test_qemu_exit_status_is_the_programs(target, tmp_path):
    fw.require_tools()
    robot, files = fw.load_and_render(str(ROOT / "models" / "planar1r.yaml"))
    b = fw.build(robot, files, fw.TARGETS[target], tmp_path, exit_status=42)
    r = fw.run_qemu(b.elf, fw.TARGETS[target])
    assert r.returncode == 42, r.stderr[-2000:]
    assert fw.parse_output(r.stdout + r.stderr).complete


FAULTING = """#include "semihost.h"
int main(void)
{
    volatile unsigned long *unmapped = (volatile unsigned long *)0xF0000000ul;
    sh_write0("reading an unmapped address\\n");
    return (int)*unmapped;
}
"""


@pytest.mark.parametrize("target", sorted(fw.TARGETS))
def test_a_fault_is_a_failed_run(target, tmp_path):
    """startup.c's fault handler ends the run with 128 + the exception number (HardFault:
    3), so a crash on the target fails the test instead of hanging QEMU."""
    fw.require_tools()
    t = fw.TARGETS[target]
    (tmp_path / "main.c").write_text(FAULTING)
    elf = tmp_path / "fault.elf"
    fw.run_checked(["arm-none-eabi-gcc", *t.cpu, *fw.STRICT, "-O2", f"-I{fw.HERE}",
                    "-nostartfiles", f"-L{fw.HERE}", f"-T{fw.HERE / t.ldscript}",
                    str(tmp_path / "main.c"), str(fw.HERE / "startup.c"),
                    str(fw.HERE / "semihost.c"), "-o", str(elf)], tmp_path)
    r = fw.run_qemu(elf, t, timeout=60)
    assert r.returncode == 128 + 3 and "FAULT" in r.stdout + r.stderr, (r.returncode, r.stderr)
