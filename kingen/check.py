"""Numerical check of generated code: compile the C with cffi, import the Python, and
compare both with the independent numpy reference (`kingen.reference`)."""

from __future__ import annotations

import hashlib
import importlib.util
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import reference
from .errors import CheckError
from .model import Robot

TOLERANCE = 1e-12


@dataclass
class CheckRow:
    function: str
    language: str
    samples: int
    max_error: float


@dataclass
class CheckReport:
    robot: str
    tolerance: float
    rows: list[CheckRow] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return all(r.max_error <= self.tolerance for r in self.rows)

    def table(self) -> str:
        lines = [f"{'function':<16} {'language':<14} {'samples':>8} {'max abs error':>14}"]
        for r in self.rows:
            flag = "" if r.max_error <= self.tolerance else "  FAIL"
            lines.append(f"{r.function:<16} {r.language:<14} {r.samples:>8} "
                         f"{r.max_error:>14.3e}{flag}")
        verdict = "ok" if self.ok else "FAILED"
        lines.append(f"{self.robot}: {verdict} (tolerance {self.tolerance:g})")
        return "\n".join(lines)


def sample_configurations(robot: Robot, count: int = 1000, seed: int = 1) -> np.ndarray:
    """`count` uniform random configurations within the joint limits, then every named one."""
    rng = np.random.default_rng(seed)
    lim = np.array(robot.joint_limits(), dtype=float)
    Q = rng.uniform(lim[:, 0], lim[:, 1], size=(count, robot.n))
    named = [robot.config_values(c) for c in robot.configs]
    return np.vstack([Q] + ([np.array(named, dtype=float)] if named else []))


def _unique_name(prefix: str, text: str) -> str:
    return f"{prefix}_{hashlib.sha256(text.encode()).hexdigest()[:12]}"


def compile_c(robot: Robot, files: dict[str, str], workdir: Path):
    """Build the generated C as a cffi extension in `workdir`; returns its `lib`."""
    import cffi

    src_dir = workdir / "src"
    src_dir.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        if name.endswith((".c", ".h")):
            (src_dir / name).write_text(text, encoding="utf-8")
    ffi = cffi.FFI()
    decls = [f"void {robot.name}_fkine(const double *q, double *T);"]
    ffi.cdef("\n".join(decls))
    modname = _unique_name(f"_kingen_{robot.name}", files[f"{robot.name}.c"])
    ffi.set_source(modname, f'#include "{robot.name}.h"',
                   sources=[str(src_dir / f"{robot.name}.c")], include_dirs=[str(src_dir)],
                   extra_compile_args=["-O2", "-std=c99"], libraries=["m"])
    try:
        so = ffi.compile(tmpdir=str(workdir / "build"), verbose=False)
    except Exception as e:  # a compiler failure is a check failure, reported as such
        raise CheckError(f"generated C for {robot.name} did not compile: {e}") from None
    spec = importlib.util.spec_from_file_location(modname, so)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ffi, module.lib


def import_python(robot: Robot, files: dict[str, str], workdir: Path):
    """Import the generated Python module from `workdir` without touching sys.path."""
    path = workdir / f"{robot.name}.py"
    path.write_text(files[f"{robot.name}.py"], encoding="utf-8")
    modname = _unique_name(f"_kingen_py_{robot.name}", files[f"{robot.name}.py"])
    spec = importlib.util.spec_from_file_location(modname, path)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    spec.loader.exec_module(module)
    return module


def c_fkine(ffi, lib, robot: Robot, Q: np.ndarray) -> np.ndarray:
    """Evaluate the compiled `<name>_fkine` at every row of Q."""
    rows, cols = robot.pose_shape
    fn = getattr(lib, f"{robot.name}_fkine")
    out = np.empty((Q.shape[0], rows * cols))
    qbuf = ffi.new("double[]", robot.n)
    tbuf = ffi.new("double[]", rows * cols)
    for k, q in enumerate(Q):
        qbuf[0:robot.n] = q.tolist()
        fn(qbuf, tbuf)
        out[k] = ffi.unpack(tbuf, rows * cols)
    return out.reshape(-1, rows, cols)


def check(robot: Robot, files: dict[str, str], count: int = 1000, seed: int = 1,
          tolerance: float = TOLERANCE) -> CheckReport:
    """Compare every generated language in `files` with the numpy reference."""
    Q = sample_configurations(robot, count, seed)
    expected = reference.fkine(robot, Q)
    report = CheckReport(robot.name, tolerance)
    with tempfile.TemporaryDirectory(prefix="kingen-check-") as tmp:
        work = Path(tmp)
        if f"{robot.name}.c" in files:
            ffi, lib = compile_c(robot, files, work / "c")
            got = c_fkine(ffi, lib, robot, Q)
            report.rows.append(CheckRow("fkine", "C", len(Q), _err(got, expected)))
        if f"{robot.name}.py" in files:
            (work / "py").mkdir()
            mod = import_python(robot, files, work / "py")
            got = np.array([mod.fkine(q.tolist()) for q in Q])
            report.rows.append(CheckRow("fkine", "Python", len(Q), _err(got, expected)))
            got = mod.fkine_batch(Q)
            report.rows.append(CheckRow("fkine_batch", "Python/numpy", len(Q),
                                        _err(got, expected)))
    return report


def _err(got: np.ndarray, expected: np.ndarray) -> float:
    if got.shape != expected.shape:
        return float("inf")
    diff = np.abs(got - expected)
    return float("inf") if not np.all(np.isfinite(diff)) else float(diff.max())
