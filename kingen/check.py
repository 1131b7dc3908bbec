"""Numerical check of generated code: compile the C with cffi, import the Python, and
compare both with the independent numpy reference (`kingen.reference`)."""

from __future__ import annotations

import hashlib
import importlib.util
import re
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
    tolerance: float = TOLERANCE
    note: str = ""

    @property
    def ok(self) -> bool:
        return self.max_error <= self.tolerance


@dataclass
class CheckReport:
    robot: str
    tolerance: float
    rows: list[CheckRow] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return all(r.ok for r in self.rows)

    def table(self) -> str:
        lines = [f"{'function':<22} {'language':<14} {'samples':>8} {'max abs error':>14} "
                 f"{'tolerance':>10}"]
        for r in self.rows:
            flag = "" if r.ok else "  FAIL"
            note = f"  {r.note}" if r.note else ""
            lines.append(f"{r.function:<22} {r.language:<14} {r.samples:>8} "
                         f"{r.max_error:>14.3e} {r.tolerance:>10.0e}{flag}{note}")
        verdict = "ok" if self.ok else "FAILED"
        lines.append(f"{self.robot}: {verdict}")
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


def cdef_from_header(header: str) -> str:
    """The generated header as cffi declarations: comments and preprocessor lines
    dropped, integer macros (``PUMA560_DOF``) replaced by their values."""
    macros = dict(re.findall(r"^#define\s+(\w+)\s+(\d+)\s*$", header, flags=re.M))
    text = re.sub(r"/\*.*?\*/", "", header, flags=re.S)
    text = "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("#"))
    for name, value in macros.items():
        text = re.sub(rf"\b{name}\b", value, text)
    return text


def compile_c(robot: Robot, files: dict[str, str], workdir: Path):
    """Build the generated C as a cffi extension in `workdir`; returns its `lib`."""
    import cffi

    src_dir = workdir / "src"
    src_dir.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        if name.endswith((".c", ".h")):
            (src_dir / name).write_text(text, encoding="utf-8")
    ffi = cffi.FFI()
    ffi.cdef(cdef_from_header(files[f"{robot.name}.h"]))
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


@dataclass
class Built:
    """The generated code, loaded: cffi `ffi`/`lib` for C, the Python module."""

    robot: Robot
    ffi: object = None
    lib: object = None
    py: object = None


def check_fkine(built: Built, Q: np.ndarray) -> list[CheckRow]:
    """fkine in every language against `reference.fkine`."""
    robot = built.robot
    expected = reference.fkine(robot, Q)
    rows = []
    if built.lib is not None:
        got = c_fkine(built.ffi, built.lib, robot, Q)
        rows.append(CheckRow("fkine", "C", len(Q), _err(got, expected)))
    if built.py is not None:
        got = np.array([built.py.fkine(q.tolist()) for q in Q])
        rows.append(CheckRow("fkine", "Python", len(Q), _err(got, expected)))
        got = built.py.fkine_batch(Q)
        rows.append(CheckRow("fkine_batch", "Python/numpy", len(Q), _err(got, expected)))
    return rows


def checkers() -> list:
    """Every check, in report order: one per generated capability."""
    from . import ikine, ikine_num, jacobian

    return [check_fkine, jacobian.check_rows, ikine.check_rows, ikine_num.check_rows]


def build(robot: Robot, files: dict[str, str], workdir: Path) -> Built:
    """Compile and import whatever languages `files` holds."""
    built = Built(robot)
    files = {k: v for k, v in files.items() if not k.startswith(f"{robot.name}_f.")}
    if f"{robot.name}.c" in files:
        built.ffi, built.lib = compile_c(robot, files, workdir / "c")
    if f"{robot.name}.py" in files:
        (workdir / "py").mkdir(parents=True, exist_ok=True)
        built.py = import_python(robot, files, workdir / "py")
    return built


def check(robot: Robot, files: dict[str, str], count: int = 1000, seed: int = 1,
          tolerance: float = TOLERANCE) -> CheckReport:
    """Compare every generated language in `files` with the numpy reference."""
    Q = sample_configurations(robot, count, seed)
    report = CheckReport(robot.name, tolerance)
    with tempfile.TemporaryDirectory(prefix="kingen-check-") as tmp:
        built = build(robot, files, Path(tmp))
        for checker in checkers():
            report.rows.extend(checker(built, Q))
    return report


def _err(got: np.ndarray, expected: np.ndarray) -> float:
    if got.shape != expected.shape:
        return float("inf")
    diff = np.abs(got - expected)
    return float("inf") if not np.all(np.isfinite(diff)) else float(diff.max())


FLOAT_FK_TOLERANCE = 1e-5
FLOAT_IK_TOLERANCE = 1e-3


def check_float(robot: Robot, files: dict[str, str], count: int = 1000,
                seed: int = 1) -> CheckReport:
    """The single-precision C (`<name>_f.c`) against the double numpy reference: FK
    position and rotation errors, the IK residual of every valid solution (evaluated in
    double), and that unreachable targets are still flagged."""
    import cffi

    from . import ikine

    name = f"{robot.name}_f"
    report = CheckReport(name, FLOAT_FK_TOLERANCE)
    Q = sample_configurations(robot, count, seed)
    with tempfile.TemporaryDirectory(prefix="kingen-float-") as tmp:
        src = Path(tmp) / "src"
        src.mkdir()
        for fname in (f"{name}.h", f"{name}.c"):
            (src / fname).write_text(files[fname], encoding="utf-8")
        ffi = cffi.FFI()
        ffi.cdef(cdef_from_header(files[f"{name}.h"]))
        modname = _unique_name(f"_kingen_{name}", files[f"{name}.c"])
        ffi.set_source(modname, f'#include "{name}.h"', sources=[str(src / f"{name}.c")],
                       include_dirs=[str(src)], extra_compile_args=["-O2", "-std=c99"],
                       libraries=["m"])
        so = ffi.compile(tmpdir=str(Path(tmp) / "build"), verbose=False)
        spec = importlib.util.spec_from_file_location(modname, so)
        assert spec and spec.loader
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        lib, ffi = module.lib, module.ffi
        rows, cols = robot.pose_shape
        want = reference.fkine(robot, Q)
        qb, tb = ffi.new("float[]", robot.n), ffi.new("float[]", rows * cols)
        got = np.empty_like(want)
        for k, q in enumerate(Q):
            qb[0:robot.n] = q.tolist()
            getattr(lib, f"{name}_fkine")(qb, tb)
            got[k] = np.array(ffi.unpack(tb, rows * cols)).reshape(rows, cols)
        d = np.abs(got - want)
        report.rows.append(CheckRow("fkine position", "C float", len(Q),
                                    float(d[:, :-1, -1].max()), FLOAT_FK_TOLERANCE))
        report.rows.append(CheckRow("fkine rotation", "C float", len(Q),
                                    float(d[:, :-1, :-1].max()), FLOAT_FK_TOLERANCE))
        try:
            sol = ikine.solve_for(robot)
        except ikine.IKError:
            return report
        X = ikine.targets(sol, Q)
        xb = ffi.new("float[]", X.shape[1])
        sb = ffi.new(f"float[{sol.nsol}][{robot.n}]")
        S = np.empty((len(X), sol.nsol, robot.n))
        for k, x in enumerate(X):
            xb[0:X.shape[1]] = x.tolist()
            getattr(lib, f"{name}_ikine")(xb, sb)
            S[k] = [ffi.unpack(sb[r], robot.n) for r in range(sol.nsol)]
        st = ikine.evaluate(sol, Q, S)
        report.rows.append(CheckRow("ikine residual", "C float", st.samples, st.max_residual,
                                    FLOAT_IK_TOLERANCE, st.note()))
        # reachability must agree with double precision: targets 1 km out on each axis
        solve = ikine.numeric_solver(sol)
        disagree = 0
        for axis in range(cols - 1):
            far = np.eye(rows) if sol.target.startswith("T") else np.zeros((1, cols - 1))
            if sol.target.startswith("T"):
                far[axis, -1] = 1e3
                x = far.reshape(-1)
            else:
                far[0, axis] = 1e3
                x = far[0]
            xb[0:X.shape[1]] = x.tolist()
            n = getattr(lib, f"{name}_ikine")(xb, sb)
            n_double = int((~np.isnan(solve(list(x))).any(axis=1)).sum())
            disagree += n != n_double
        report.rows.append(CheckRow("ikine reachability", "C float", cols - 1, float(disagree),
                                    0.0, "targets 1 km away: float and double agree"))
    return report
