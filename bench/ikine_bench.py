"""Closed-form inverse-kinematics benchmark (issue 4, "Performance"): one table for a model.

    python bench/ikine_bench.py                      # Puma 560, plain-text table
    python bench/ikine_bench.py --markdown           # the same as markdown (README)
    python bench/ikine_bench.py --model models/X.yaml  # any model with a closed-form IK
    python bench/ikine_bench.py --keep DIR           # also keep the code and profiles
    python bench/ikine_bench.py --model bench/puma560_back.yaml  # the chain-inverted classes
    python bench/ikine_bench.py --model bench/ur5_back.yaml      # (arms written backwards)
    python bench/ikine_bench.py --classes [--quick] [--markdown]  # issue 11: every class

The code measured is generated afresh through the kingen API into a temporary
directory (`kingen.generate` + `kingen.codegen.emit.write_files`), not read from `generated/`.

Inputs: 65,536 distinct reachable targets, fkine (kingen's numpy reference) of joint
vectors uniform within the joint limits, written to a file the C harness reads.

Rows:
- generated C `<name>_ikine` (all solutions) and `<name>_ikine_config` (one configuration:
  configuration 0, and the configurations in turn, call i using configuration i mod NSOL,
  i.e. the mean over configurations), called from a small C harness
  (bench/harness_ikine.c) built with -O2 as separate translation units: ns/call, median
  of many passes over the 65,536 targets, results stored to a volatile sink;
- instructions per call with `valgrind --tool=callgrind`, libm included: the harness runs
  twice with different call counts and the difference in instructions over the difference
  in calls excludes start-up and loading. The callgrind call graph then splits each call
  into the solver's own instructions and every library function it calls (atan2, acos,
  sincos, sqrt, fmin/fmax, ...), with the number of calls and instructions per call;
- the generated C through cffi (API mode, -O2) from a Python loop with preallocated
  buffers, and the bare cffi cost of a no-op C function of the same signature;
- generated C `<name>_ikine_nearest` (the solution nearest q_prev; q_prev of target i is
  the joint vector it came from plus uniform noise of ±1e-3 rad or m, as from the previous
  step of a control loop): instructions and ns per call in the same harness, beside
  `<name>_ikine`, which it calls;
- the generated scalar Python `ikine(T)` / `ikine_config(T, 0)` and the numpy
  `ikine_batch(X)` per target;
- derivation + emission: `kingen.generate(robot, ["c", "python"])` in a fresh
  interpreter (cold caches; `import kingen` and `kingen.load` excluded and reported), the
  median of a few runs; one more fresh run splits it into the derivation
  (`kingen.solve_ik`), the IK functions' intermediate form (`kingen.codegen.lower.ikine`)
  and the rest of `render` with the derivation cached.

Before anything is timed, the harness solves a subsample of the targets: every valid
solution of `<name>_ikine` and of `<name>_ikine_config` must reproduce its target through
`kingen.verify.reference.fkine` to 1e-10, the return values must match the valid rows, and every
target must get a solution; `<name>_ikine_nearest` must reproduce its target to 1e-10, lie
within the limits and be no farther from q_prev than the original joint vector away from
singularities (`kingen.verify.ikine.evaluate_nearest`); otherwise the benchmark aborts.

For the Puma 560 and the UR5 a hand-written C solver (bench/hand_ikine_puma560.c,
bench/hand_ikine_ur5.c, after Hawkins 2013) is measured in the same harness on the same
targets, as a like-for-like baseline for the anchors (after the same validation; skipped
with a note when it does not solve this model). Issue 11's target: the UR5's `_ikine`
within 1.3x the hand-written instructions.

`--classes` (issue 11, "Benchmark") runs one model per closed-form class (CLASS_MODELS:
spherical wrist, three parallel axes, both chain-inverted, axes 3-5 meeting, yaw-pitch
4R and 5R, free joint, planar, SCARA, 3-joint position) through the same harness and validation,
with fewer rows: instructions and ns per call of all solutions (`_ikine`, or `_ikine_free`
through bench/ikine_free_bench.py for a free-joint class) and of `_ikine_nearest`; the
hand-written baselines beside theirs; the CPU seconds of `kingen MODEL --lang all` in a
child process (bench/gen_scale.py's measure; target ≤ 3 s); and, where EAIK is
installed (the extra `bench`), kingen's C through cffi against EAIK's `IK(T)` per pose
from Python on the UR5 and the Panda with joint 7 fixed (`_ikine_free` at the same
value), both checked by bench/peers.py's success test (target: kingen ≥ 5x faster).
`--quick` makes every count small, for a smoke run.

Benchmarks print figures; they do not fail (except on wrong solutions): the last column
says PASS or MISS against the targets of the issue.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import kingen
import kingen.codegen.emit
import kingen.verify.ikine
from kingen.kinematics.ikine.solution import TARGET_DOC
from kingen.verify.harness import import_python

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
DEFAULT_MODEL = ROOT / "models" / "puma560.yaml"
HARNESS = HERE / "harness_ikine.c"
HAND_PUMA = HERE / "hand_ikine_puma560.c"
HAND_UR5 = HERE / "hand_ikine_ur5.c"
# hand-written baselines of the kingen signatures, by model name (prefix hand_<name>)
HANDS = {"puma560": HAND_PUMA, "ur5": HAND_UR5}

NQ = 65536  # distinct targets in the C harness (must match KB_NQ in harness_ikine.c)
VALIDATE = 4096  # targets solved and checked before timing
TOL = 1e-10  # residual of every valid solution through kingen.verify.reference.fkine
TARGET_SIZE = {"T16": 16, "T9": 9, "p3": 3, "p2": 2}

# Anchors and targets of issue 4, "Performance" (Puma 560, this machine class).
ANCHOR_EAIK_US = 3.9
ANCHOR_IKGEO_US = 4.4
ANCHOR_CODEGEN_US = 5.2
HAND_ALL_INSTR = 3250
HAND_ONE_INSTR = 1100
# issue 13, item 2: all 8 solutions (target_valid included) and one configuration
TARGET_ALL_INSTR = 3300
TARGET_ONE_INSTR = 1150
TARGET_GEN_S = 3.0
TARGET_HAND_UR5 = 1.3  # issue 11: UR5 instructions ≤ 1.3 x the hand-written count

CC_FLAGS = ["-std=c99", "-O2"]
LIBM_KINDS = ("atan2", "acos", "asin", "atan", "sincos", "sin", "cos", "sqrt", "hypot",
              "fmin", "fmax")


@dataclass
class Row:
    what: str
    value: str
    anchor: str = ""
    target: str = ""
    status: str = ""


class BenchError(RuntimeError):
    """A wrong solution or a failed tool: the benchmark stops."""


# ----------------------------------------------------------------------------- helpers


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)
    except subprocess.CalledProcessError as e:
        raise BenchError(f"{' '.join(map(str, cmd))} failed ({e.returncode}):\n"
                         f"{e.stderr.strip()}") from None


def median_spread(values: list[float]) -> tuple[float, float, float]:
    """Median and the 10th/90th percentiles."""
    q = np.percentile(values, [10, 90])
    return statistics.median(values), float(q[0]), float(q[1])


def verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def sample(robot: kingen.Robot, m: int, seed: int) -> np.ndarray:
    lim = np.array(robot.joint_limits(), dtype=float)
    return np.random.default_rng(seed).uniform(lim[:, 0], lim[:, 1], size=(m, robot.n))


def wrapped_diff(robot: kingen.Robot, a: np.ndarray, b: np.ndarray) -> float:
    """Max abs difference of joint vectors, revolute joints modulo 2π (NaN rows skipped)."""
    d = a - b
    rev = np.array([c == "R" for c in robot.structure])
    d[..., rev] = (d[..., rev] + math.pi) % (2 * math.pi) - math.pi
    d = d[~np.isnan(d).any(axis=-1)]
    return float(np.abs(d).max()) if d.size else 0.0


# ----------------------------------------------------------------------------- C harness


@dataclass
class Solver:
    """A C solver of the kingen signatures, built into the harness."""

    label: str
    ikine: str
    ikine_config: str
    exe: Path
    ikine_nearest: str | None = None


def write_config(path: Path, decl: str, ikine: str, ikine_config: str, dof: int, nsol: int,
                 tgt: int, ikine_nearest: str | None = None) -> None:
    path.write_text(
        "/* Rendered by bench/ikine_bench.py for bench/harness_ikine.c. */\n" + decl
        + f"#define KB_IKINE {ikine}\n#define KB_IKCONFIG {ikine_config}\n"
        + (f"#define KB_IKNEAREST {ikine_nearest}\n" if ikine_nearest else "")
        + f"#define KB_DOF {dof}\n#define KB_NSOL {nsol}\n#define KB_TGT {tgt}\n",
        encoding="utf-8")


def build_harness(cc: str, label: str, source: Path, incdir: Path, work: Path, decl: str,
                  prefix: str, dof: int, nsol: int, tgt: int, nearest: bool = False) -> Solver:
    work.mkdir(parents=True, exist_ok=True)
    ik, ikc = f"{prefix}_ikine", f"{prefix}_ikine_config"
    ikn = f"{prefix}_ikine_nearest" if nearest else None
    write_config(work / "kb_config.h", decl, ik, ikc, dof, nsol, tgt, ikn)
    exe = work / "harness"
    run([cc, *CC_FLAGS, "-I", str(work), "-I", str(incdir), str(HARNESS), str(source),
         "-o", str(exe), "-lm"])
    return Solver(label, ik, ikc, exe, ikn)


@dataclass
class Validation:
    targets: int = 0
    solutions: int = 0
    max_residual: float = 0.0
    config_residual: float = 0.0
    config_vs_all: float = 0.0  # ikine_config(c) vs row c of ikine, modulo 2π
    recovered: int = 0
    unrecovered: int = 0  # not recovered (singular or wrong: see evaluate)
    min_valid: int = 0
    nearest: object = None  # kingen.verify.ikine.NearestStats of ikine_nearest


def prepare(robot: kingen.Robot, sol, files: dict[str, str], work: Path
            ) -> tuple[np.ndarray, np.ndarray, Path, Path]:
    """Write the generated code to work/generated and NQ targets (with their q_prev) to
    work/targets.bin: returns (Q, X, targets file, generated folder)."""
    gen = work / "generated"
    kingen.codegen.emit.write_files(files, gen)
    Q = sample(robot, NQ, seed=2)
    X = kingen.verify.ikine.targets(sol, Q)
    tfile = work / "targets.bin"
    np.ascontiguousarray(X, dtype=np.float64).tofile(tfile)
    prev = Q + np.random.default_rng(3).uniform(-1e-3, 1e-3, Q.shape)
    np.ascontiguousarray(prev, dtype=np.float64).tofile(Path(f"{tfile}.qprev"))
    return Q, X, tfile, gen


def hand_solver(cc: str, robot: kingen.Robot, nsol: int, tgt: int, gen: Path,
                work: Path) -> Solver | None:
    """The hand-written baseline of this model (HANDS), built into the harness, if any."""
    src = HANDS.get(robot.name)
    if src is None or not src.exists():
        return None
    p, n = f"hand_{robot.name}", robot.n
    decl = (f"int {p}_ikine(const double T[16], double q[{nsol}][{n}]);\n"
            f"int {p}_ikine_config(const double T[16], unsigned config, double q[{n}]);\n")
    return build_harness(cc, "hand-written C", src, gen, work / "hand", decl, p, n, nsol, tgt)


def validate(solver: Solver, sol, targets_file: Path, Q: np.ndarray, work: Path) -> Validation:
    """Solve the first VALIDATE targets in the harness and check every valid solution."""
    robot = sol.robot
    nsol, n, m = sol.nsol, robot.n, min(VALIDATE, len(Q))
    out = work / "solve.bin"
    run([str(solver.exe), str(targets_file), "solve", str(m), str(out)])
    raw = np.fromfile(out, dtype=np.float64)
    per = 1 + nsol * n + nsol * (1 + n)
    if raw.size != m * per:
        raise BenchError(f"{solver.label}: harness wrote {raw.size} values, expected {m * per}")
    raw = raw.reshape(m, per)
    ret = raw[:, 0]
    rows = raw[:, 1:1 + nsol * n].reshape(m, nsol, n)
    cfg = raw[:, 1 + nsol * n:].reshape(m, nsol, 1 + n)
    status, crows = cfg[:, :, 0], cfg[:, :, 1:]
    finite = ~np.isnan(rows).any(axis=2)
    if np.any(ret != finite.sum(axis=1)):
        raise BenchError(f"{solver.label}: `ikine` returned a count that is not the number "
                         "of valid rows")
    cfinite = ~np.isnan(crows).any(axis=2)
    if np.any((status == 0) != cfinite):
        raise BenchError(f"{solver.label}: `ikine_config` status disagrees with its output")
    st = kingen.verify.ikine.evaluate(sol, Q[:m], rows)
    cst = kingen.verify.ikine.evaluate(sol, Q[:m], crows)
    v = Validation(targets=m, solutions=st.solutions, max_residual=st.max_residual,
                   config_residual=cst.max_residual,
                   config_vs_all=wrapped_diff(robot, crows, rows), recovered=st.recovered,
                   unrecovered=m - st.recovered, min_valid=int(finite.sum(axis=1).min()))
    bad = max(v.max_residual, v.config_residual)
    if not bad <= TOL:
        raise BenchError(f"{solver.label}: a valid solution misses its target by {bad:.2e} "
                         f"(> {TOL:g}) through the numpy reference: not timing wrong code")
    if v.min_valid == 0:
        raise BenchError(f"{solver.label}: a reachable target got no valid solution")
    if solver.ikine_nearest:
        out = work / "nearest.bin"
        run([str(solver.exe), str(targets_file), "nearest", str(m), str(out)])
        raw = np.fromfile(out, dtype=np.float64).reshape(m, 1 + n)
        q = raw[:, 1:]
        if np.any((raw[:, 0] == 0) == np.isnan(q).any(axis=1)):
            raise BenchError(f"{solver.label}: `ikine_nearest` status disagrees with its "
                             "output")
        P = np.fromfile(Path(f"{targets_file}.qprev"), dtype=np.float64).reshape(-1, n)[:m]
        ns = kingen.verify.ikine.evaluate_nearest(sol, Q[:m], P, q)
        if not ns.max_residual <= TOL or ns.wrong:
            raise BenchError(f"{solver.label}: `ikine_nearest` misses its target by "
                             f"{ns.max_residual:.2e} or is not the nearest ({ns.wrong} "
                             "targets): not timing wrong code")
        v.nearest = ns
    return v


def time_c(solver: Solver, targets_file: Path, mode: list[str], reps: int):
    out = run([str(solver.exe), str(targets_file), "time", *mode, str(reps)]).stdout
    return median_spread([float(x) for x in out.split()])


# ----------------------------------------------------------------------------- callgrind


def parse_callgrind(text: str) -> tuple[int, dict[str, int], dict[tuple[str, str], list[int]]]:
    """Totals, self cost per function and (calls, inclusive cost) per caller → callee,
    from a callgrind output file (name compression understood; files and objects
    ignored: a function is its name)."""
    names: dict[str, str] = {}

    def resolve(spec: str) -> str:
        m = re.match(r"\((\d+)\)(?:\s+(.*))?$", spec.strip())
        if not m:
            return spec.strip()
        if m.group(2) is not None:
            names[m.group(1)] = m.group(2)
        return names.get(m.group(1), spec)

    total = 0
    selfc: dict[str, int] = defaultdict(int)
    calls: dict[tuple[str, str], list[int]] = defaultdict(lambda: [0, 0])
    fn = cfn = ""
    pending: int | None = None
    for line in text.splitlines():
        if not line:
            continue
        c = line[0]
        if c.isdigit() or c in "+-*":
            parts = line.split()
            cost = int(parts[1]) if len(parts) > 1 else 0
            if pending is not None:
                acc = calls[(fn, cfn)]
                acc[0] += pending
                acc[1] += cost
                pending = None
            else:
                selfc[fn] += cost
        elif line.startswith("fn="):
            fn = resolve(line[3:])
        elif line.startswith("cfn="):
            cfn = resolve(line[4:])
        elif line.startswith("calls="):
            pending = int(line[6:].split()[0])
        elif line.startswith("totals:") or line.startswith("summary:"):
            total = int(line.split()[1])
    return total, selfc, calls


def libm_kind(name: str) -> str:
    """atan2, sincos, ... for a library entry point (`atan2`, `__sincos_fma`, ...)."""
    base = re.sub(r"@.*$", "", name).lstrip("_")
    base = re.sub(r"^(ieee754_)", "", base)
    base = re.sub(r"_(fma4?|avx2?|sse2|sse41|finite)$", "", base)
    return base if base in LIBM_KINDS else name


@dataclass
class Instr:
    per_call: float  # difference method: everything executed per extra call
    body: float  # the solver function's own instructions (its PLT jumps included)
    helpers: float  # own instructions of the program functions it calls (target_valid, ...)
    library: float  # everything it (or its helpers) calls outside the program, inclusive
    loop: float  # the harness loop
    by_helper: dict[str, tuple[float, float]] = field(default_factory=dict)  # calls, self
    by_kind: dict[str, tuple[float, float]] = field(default_factory=dict)  # calls, incl.


def callgrind(solver: Solver, fn: str, targets_file: Path, mode: list[str],
              calls: tuple[int, int], work: Path, program_fns: set[str]) -> Instr | None:
    """Instructions per call from two callgrind runs (start-up cancels in the difference),
    split along the call graph: the solver, the program functions it calls (transitively;
    their own instructions) and the library functions they call (inclusive), by kind."""
    if not shutil.which("valgrind"):
        return None
    results = []
    tag = "_".join(mode).replace("-", "m")
    for k, n in enumerate(calls):
        out = work / f"callgrind.{tag}.{k}.out"
        run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(solver.exe),
             str(targets_file), "count", *mode, str(n)])
        results.append(parse_callgrind(out.read_text(encoding="utf-8", errors="replace")))
    dn = calls[1] - calls[0]
    (t0, s0, c0), (t1, s1, c1) = results

    def delta(key, a, b) -> tuple[float, float]:
        n1, i1 = b.get(key, (0, 0))
        n0, i0 = a.get(key, (0, 0))
        return (n1 - n0) / dn, (i1 - i0) / dn

    # program functions reachable from the solver (each run calls only this solver)
    inside, todo = {fn}, [fn]
    while todo:
        caller = todo.pop()
        for (a, b) in c1:
            if a == caller and b in program_fns and b not in inside:
                inside.add(b)
                todo.append(b)
    by_helper: dict[str, tuple[float, float]] = {}
    by_kind: dict[str, tuple[float, float]] = {}
    for (caller, callee) in c1:
        if caller not in inside:
            continue
        ncall, instr = delta((caller, callee), c0, c1)
        if ncall == 0 and instr == 0:
            continue
        if callee in inside:
            a, b = by_helper.get(callee, (0.0, 0.0))
            by_helper[callee] = (a + ncall, b)
        else:
            a, b = by_kind.get(libm_kind(callee), (0.0, 0.0))
            by_kind[libm_kind(callee)] = (a + ncall, b + instr)
    for h, (ncall, _) in by_helper.items():
        by_helper[h] = (ncall, (s1[h] - s0[h]) / dn)
    per_call = (t1 - t0) / dn
    body = (s1[fn] - s0[fn]) / dn
    helpers = sum(v[1] for v in by_helper.values())
    library = sum(v[1] for v in by_kind.values())
    return Instr(per_call, body, helpers, library, per_call - body - helpers - library,
                 by_helper, by_kind)


def program_functions(exe: Path) -> set[str]:
    """Names of the functions defined in the harness binary (nm), to tell them from libm."""
    if not shutil.which("nm"):
        return set()
    out = run(["nm", "--defined-only", str(exe)]).stdout
    return {ln.split()[-1] for ln in out.splitlines() if len(ln.split()) == 3
            and ln.split()[1] in "tT"}


# ----------------------------------------------------------------------------- source counts


def function_source(c_source: str, fn: str) -> str:
    m = re.search(rf"^int {re.escape(fn)}\(.*?^\}}$", c_source, re.M | re.S)
    return m.group(0) if m else ""


_CALL = re.compile(r"\b(atan2|acos|asin|atan|sqrt|hypot|sincos|sin|cos|fmin|fmax)\s*\(")


def source_calls(body: str) -> dict[str, int]:
    counts: dict[str, int] = defaultdict(int)
    for m in _CALL.finditer(body):
        counts[m.group(1)] += 1
    return dict(counts)


def trig_pairs(body: str) -> tuple[int, int, int]:
    """Distinct sin arguments, distinct cos arguments, and arguments with both."""
    sins = set(re.findall(r"\bsin\(([^()]*)\)", body))
    coss = set(re.findall(r"\bcos\(([^()]*)\)", body))
    return len(sins), len(coss), len(sins & coss)


def compiled_calls(exe: Path, fns: list[str]) -> dict[str, int]:
    """Library call sites (PLT names) and inline sqrtsd/divsd in the compiled functions
    (objdump); calls between the functions listed are not counted."""
    if not shutil.which("objdump"):
        return {}
    text = run(["objdump", "-d", "--no-show-raw-insn", str(exe)]).stdout
    code = []
    for fn in fns:
        m = re.search(rf"^[0-9a-f]+ <{re.escape(fn)}>:\n(.*?)(?:\n\n|\Z)", text, re.M | re.S)
        code += m.group(1).splitlines() if m else []
    counts: dict[str, int] = defaultdict(int)
    for line in code:
        c = re.search(r"\bcall\w*\s+[0-9a-f]+ <([^>]+)>", line)
        if c and c.group(1) not in fns:
            counts[libm_kind(c.group(1).replace("@plt", ""))] += 1
        for op in ("sqrtsd", "divsd"):
            if re.search(rf"\s{op}\s", line):
                counts[f"{op} (inline)"] += 1
    return dict(counts)


# ----------------------------------------------------------------------------- Python side


def build_cffi(robot: kingen.Robot, nsol: int, gen: Path, work: Path):
    """The generated C as a cffi API-mode extension (-O2), plus no-ops of the same types."""
    import cffi

    name, n = robot.name, robot.n
    ffi = cffi.FFI()
    ffi.cdef(f"int {name}_ikine(const double *T, double q[{nsol}][{n}]);\n"
             f"int {name}_ikine_config(const double *T, unsigned config, double *q);\n"
             f"int kb_noop(const double *T, double q[{nsol}][{n}]);\n"
             "int kb_noop_config(const double *T, unsigned config, double *q);")
    modname = f"_kb_ikine_bench_{name}"
    ffi.set_source(modname, f'#include "{name}.h"\n'
                   f"static int kb_noop(const double *T, double q[{nsol}][{n}])"
                   " { (void)T; (void)q; return 0; }\n"
                   "static int kb_noop_config(const double *T, unsigned c, double *q)"
                   " { (void)T; (void)c; (void)q; return 0; }\n",
                   sources=[str(gen / f"{name}.c")], include_dirs=[str(gen)],
                   extra_compile_args=CC_FLAGS, libraries=["m"])
    so = ffi.compile(tmpdir=str(work), verbose=False)
    spec = importlib.util.spec_from_file_location(modname, so)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ffi, module.lib


def time_loop(body, reps: int) -> list[float]:
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        body()
        out.append(time.perf_counter() - t0)
    return out


def time_cffi(sol, X: np.ndarray, Q: np.ndarray, ffi, lib, reps: int) -> dict[str, float]:
    """ns per call from a Python loop over NQ preallocated target pointers."""
    robot = sol.robot
    name, n, nsol, size = robot.name, robot.n, sol.nsol, X.shape[1]
    xall = ffi.new("double[]", X.size)
    xall[0:X.size] = X.reshape(-1).tolist()
    ptrs = [xall + size * i for i in range(len(X))]
    qb = ffi.new(f"double[{nsol}][{n}]")
    q1 = ffi.new("double[]", n)
    ik, ikc = getattr(lib, f"{name}_ikine"), getattr(lib, f"{name}_ikine_config")
    noop, noopc = lib.kb_noop, lib.kb_noop_config
    xlists = X[:8192].tolist()
    tb = ffi.new("double[]", size)
    unpack = ffi.unpack

    def calls():
        for p in ptrs:
            ik(p, qb)

    def calls_config():
        for p in ptrs:
            ikc(p, 0, q1)

    def noops():
        for p in ptrs:
            noop(p, qb)

    def noops_config():
        for p in ptrs:
            noopc(p, 0, q1)

    def convert():  # list in, list of rows out: what a caller holding Python floats pays
        for x in xlists:
            tb[0:size] = x
            ik(tb, qb)
            [unpack(qb[r], n) for r in range(nsol)]

    got = []
    for x in X[:256]:
        tb[0:size] = x.tolist()
        ik(tb, qb)
        got.append([unpack(qb[r], n) for r in range(nsol)])
    st = kingen.verify.ikine.evaluate(sol, Q[:256], np.array(got, dtype=float))
    return {
        "call": statistics.median(time_loop(calls, reps)) / len(ptrs) * 1e9,
        "config": statistics.median(time_loop(calls_config, reps)) / len(ptrs) * 1e9,
        "noop": statistics.median(time_loop(noops, reps)) / len(ptrs) * 1e9,
        "noop_config": statistics.median(time_loop(noops_config, reps)) / len(ptrs) * 1e9,
        "convert": statistics.median(time_loop(convert, reps)) / len(xlists) * 1e9,
        "residual": st.max_residual,
    }


def time_python(sol, X: np.ndarray, Q: np.ndarray, mod, reps: int) -> dict[str, float]:
    xlists = X[:2048].tolist()
    ikine, ikine_config, batch = mod.ikine, mod.ikine_config, mod.ikine_batch

    def scalar():
        for x in xlists:
            ikine(x)

    def scalar_config():
        for x in xlists:
            ikine_config(x, 0)

    valid = getattr(mod, "target_valid", None)
    rows = list(np.asarray(X[:8192]))  # what `ikine_batch` loops over

    def validity():
        for r in rows:
            valid(r)

    m = 512
    res = [kingen.verify.ikine.evaluate(sol, Q[:m], np.array([ikine(x) for x in xlists[:m]],
                                                       dtype=float)).max_residual,
           kingen.verify.ikine.evaluate(sol, Q, np.asarray(batch(X), dtype=float)).max_residual]
    return {
        "scalar": statistics.median(time_loop(scalar, reps)) / len(xlists) * 1e6,
        "config": statistics.median(time_loop(scalar_config, reps)) / len(xlists) * 1e6,
        "batch": statistics.median(time_loop(lambda: batch(X), max(3, reps // 2)))
        / len(X) * 1e6,
        "valid": statistics.median(time_loop(validity, reps)) / len(rows) * 1e6
        if valid else math.nan,
        "residual": max(res),
    }


_GEN_SCRIPT = """
import sys, time
t0 = time.perf_counter()
import kingen
import kingen.codegen.emit
import kingen.verify.ikine
t1 = time.perf_counter()
robot = kingen.load(sys.argv[1])
t2 = time.perf_counter()
c2 = time.process_time()
if sys.argv[2] == "split":
    kingen.solve_ik(robot)
    t3 = time.perf_counter()
    kingen.codegen.lower.functions(robot, kingen.closed_form(robot))
    t4 = time.perf_counter()
    kingen.generate(robot, ["c", "python"])
    t5 = time.perf_counter()
    print(t3 - t2, t4 - t3, t5 - t4)
else:
    kingen.generate(robot, ["c", "python"])
    t3 = time.perf_counter()
    print(t1 - t0, t2 - t1, t3 - t2, time.process_time() - c2)
"""


def time_generation(model: Path, runs: int) -> dict[str, float]:
    """Cold render (median of fresh interpreters), import and load, and one split run."""
    imports, loads, gens, cpus = [], [], [], []
    for _ in range(runs):
        out = run([sys.executable, "-c", _GEN_SCRIPT, str(model), "cold"]).stdout.split()
        imports.append(float(out[0]))
        loads.append(float(out[1]))
        gens.append(float(out[2]))
        cpus.append(float(out[3]))
    split = [float(x) for x in run([sys.executable, "-c", _GEN_SCRIPT, str(model),
                                    "split"]).stdout.split()]
    return {"render": statistics.median(gens), "min": min(gens), "max": max(gens),
            "cpu": statistics.median(cpus),
            "import": statistics.median(imports), "load": statistics.median(loads),
            "derive": split[0], "ik_ir": split[1], "rest": split[2]}


# ----------------------------------------------------------------------------- report


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = f", load average {os.getloadavg()[0]:.1f}"
    except OSError:
        load = ""
    return f"{cpu}, {os.cpu_count()} CPUs{load}, {platform.system()} {platform.release()}"


def cc_version(cc: str) -> str:
    try:
        return run([cc, "--version"]).stdout.splitlines()[0]
    except (OSError, BenchError):
        return cc


def fmt_table(head: list[str], rows: list[list[str]], markdown: bool,
              right: tuple[int, ...] = (1,)) -> str:
    if markdown:
        out = ["| " + " | ".join(head) + " |",
               "|" + "|".join("--:" if i in right else "---" for i in range(len(head))) + "|"]
        out += ["| " + " | ".join([re.sub(r"^  ", "↳ ", r[0]), *r[1:]]) + " |" for r in rows]
        return "\n".join(out)
    cols = [head, *rows]
    widths = [max(len(c[i]) for c in cols) for i in range(len(head))]
    lines = []
    for k, c in enumerate(cols):
        lines.append("  ".join(s.rjust(w) if i in right else s.ljust(w)
                               for i, (s, w) in enumerate(zip(c, widths, strict=True)))
                     .rstrip())
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def split_row(instr: Instr) -> str:
    return (f"{instr.body:,.0f} / {instr.helpers:,.0f} / {instr.library:,.0f} / "
            f"{instr.loop:,.0f}")


def libm_table(sections: list[tuple[str, Instr | None, dict[str, int], dict[str, int]]],
               markdown: bool) -> str:
    """Per library function: source calls, compiled call sites, calls and instructions
    per solve (callgrind), instructions per call, share of the solve."""
    head = ["Function", "kind", "source calls", "call sites (-O2)", "calls/solve",
            "instr/call", "instr/solve", "share"]
    rows = []

    def num(x: float) -> str:
        return f"{x:.2f}".rstrip("0").rstrip(".") if x else "0"

    for label, instr, src, sites in sections:
        if instr is None:
            continue
        kinds = sorted(set(instr.by_kind) | set(src) | set(sites),
                       key=lambda k: (-instr.by_kind.get(k, (0, 0))[1], k))
        for k in kinds:
            ncall, ins = instr.by_kind.get(k, (0.0, 0.0))
            src_n = str(src[k]) if src.get(k) else ""
            site_n = str(sites[k]) if sites.get(k) else ""
            if k.endswith("(inline)"):
                rows.append([label, k, src_n, site_n, "inline", "", "in own code", ""])
            elif k == "sqrt" and not ncall:
                rows.append([label, k, src_n, site_n, "0 (inline sqrtsd)", "", "", ""])
            else:
                rows.append([label, k, src_n, site_n, num(ncall),
                             f"{ins / ncall:,.1f}" if ncall else "", f"{ins:,.0f}",
                             f"{ins / instr.per_call:.1%}"])
        rows.append([label, "own code", "", "", "", "", f"{instr.body:,.0f}",
                     f"{instr.body / instr.per_call:.1%}"])
        for h, (ncall, ins) in sorted(instr.by_helper.items(), key=lambda kv: -kv[1][1]):
            rows.append([label, f"own code: {h}", "", "", num(ncall),
                         f"{ins / ncall:,.1f}" if ncall else "", f"{ins:,.0f}",
                         f"{ins / instr.per_call:.1%}"])
        rows.append([label, "harness loop", "", "", "", "", f"{instr.loop:,.0f}",
                     f"{instr.loop / instr.per_call:.1%}"])
        rows.append([label, "total", "", "", "", "", f"{instr.per_call:,.0f}", "100%"])
    return fmt_table(head, rows, markdown, right=(2, 3, 4, 5, 6, 7))


# ----------------------------------------------------------------------------- issue 11


# One model per closed-form class (issue 11, "Benchmark"); the class is what kingen derives.
CLASS_MODELS = [
    ROOT / "models" / "puma560.yaml",  # spherical wrist
    ROOT / "models" / "ur5.yaml",  # three parallel axes
    HERE / "puma560_back.yaml",  # spherical wrist, chain inverted (axes 1-3 meet)
    HERE / "ur5_back.yaml",  # three parallel axes, chain inverted
    ROOT / "models" / "mid35.yaml",  # axes 3-5 meet (q6 from a quartic)
    ROOT / "models" / "pitch4_mdh.yaml",  # yaw + parallel pitch, 4R
    ROOT / "models" / "pitch5.yaml",  # yaw + parallel pitch + roll, 5R
    ROOT / "models" / "iiwa14.yaml",  # free joint (SRS)
    ROOT / "models" / "panda.yaml",  # free joint 7
    ROOT / "models" / "planar3r.yaml",  # planar 3R
    ROOT / "models" / "cobra600.yaml",  # SCARA
    ROOT / "models" / "leg.yaml",  # 3-joint position
]
EAIK_MODELS = [(ROOT / "models" / "ur5.yaml", None), (ROOT / "models" / "panda.yaml", 0.3)]
TARGET_EAIK = 5.0  # issue 11: kingen ≥ 5x faster than EAIK per pose (UR5, Panda)


def generation_cpu(model: Path) -> float:
    """CPU seconds of `kingen MODEL --lang all` in a child process (bench/gen_scale.py's
    measure: user + system of the child and its children)."""
    import gen_scale

    with tempfile.TemporaryDirectory(prefix="kingen-gencpu-") as tmp:
        cpu, rc = gen_scale.child_cpu([str(model), "--lang", "all", "--out", f"{tmp}/out"],
                                      Path(tmp))
    if rc != 0:
        raise BenchError(f"kingen {model.name} --lang all exited {rc}")
    return cpu


def class_figures(model: Path, args: argparse.Namespace) -> dict:
    """Instructions and ns per call of `_ikine` (all solutions; `_ikine_free` for a
    free-joint class, through bench/ikine_free_bench.py) and `_ikine_nearest` of one
    model, after the same validation as the full benchmark; the hand-written baseline
    where there is one; CPU of `kingen MODEL --lang all`."""
    robot = kingen.load(str(model))
    sol = kingen.solve_ik(robot)
    name = robot.name
    out: dict = {"model": model, "name": name, "cls": sol.cls, "nsol": sol.nsol,
                 "hand": None}
    cg_calls = (args.cg_calls, 2 * args.cg_calls)
    if sol.free is not None:
        import ikine_free_bench

        m = ikine_free_bench.measure(str(model), quick=args.quick, generation=False)
        (_, fi, fns), (_, ni, nns) = m["rows"]
        out.update(fn=f"{name}_ikine_free", all=(fi, fns), near=(ni, nns),
                   check=f"{m['valid']:,} valid rows of {ikine_free_bench.NT:,} targets "
                         f"(max residual {m['max_residual']:.1e}), nearest found "
                         f"{m['found']:,}; `_ikine_nearest` calls `_ikine_free` "
                         f"{m['free_calls']:.1f}× per call")
    else:
        files = kingen.generate(robot, ["c"])
        tgt = TARGET_SIZE[sol.target]
        with tempfile.TemporaryDirectory(prefix="kingen-ikclass-") as tmp:
            work = Path(tmp)
            Q, _, tfile, gen = prepare(robot, sol, files, work)
            s = build_harness(args.cc, "generated C", gen / f"{name}.c", gen, work / "c",
                              f'#include "{name}.h"\n', name, robot.n, sol.nsol, tgt,
                              nearest=True)
            v = validate(s, sol, tfile, Q, s.exe.parent)
            pf = program_functions(s.exe)
            ia = callgrind(s, s.ikine, tfile, ["all"], cg_calls, s.exe.parent, pf)
            inear = callgrind(s, s.ikine_nearest, tfile, ["nearest"], cg_calls,
                              s.exe.parent, pf)
            out.update(fn=f"{name}_ikine",
                       all=(ia.per_call if ia else None,
                            time_c(s, tfile, ["all"], args.reps)[0]),
                       near=(inear.per_call if inear else None,
                             time_c(s, tfile, ["nearest"], args.reps)[0]),
                       check=f"{v.solutions:,} valid rows of {v.targets:,} targets (max "
                             f"residual {v.max_residual:.1e}), q recovered "
                             f"{v.recovered:,}; nearest max residual "
                             f"{v.nearest.max_residual:.1e}")
            h = hand_solver(args.cc, robot, sol.nsol, tgt, gen, work)
            try:
                hv = validate(h, sol, tfile, Q, h.exe.parent) if h else None
            except BenchError as e:  # a baseline that does not solve this model: skipped
                print(f"ikine_bench: hand-written C skipped: {e}", file=sys.stderr)
                h = None
            if h and hv:
                hi = callgrind(h, h.ikine, tfile, ["all"], cg_calls, h.exe.parent,
                               program_functions(h.exe))
                out["hand"] = {"file": HANDS[name].name,
                               "all": (hi.per_call if hi else None,
                                       time_c(h, tfile, ["all"], args.reps)[0]),
                               "check": f"{hv.solutions:,} valid rows (max residual "
                                        f"{hv.max_residual:.1e}), q recovered "
                                        f"{hv.recovered:,}/{hv.targets:,}"}
    out["gen_cpu"] = generation_cpu(model)
    return out


def eaik_figures(model: Path, qfree: float | None, poses: int, rounds: int) -> dict:
    """kingen's C through cffi (`_ikine`, or `_ikine_free` at `qfree`) against EAIK's
    `IK(T)` from Python, per pose, on the same reachable poses (the free joint at `qfree`
    in all of them: EAIK locks it when the robot is built). EAIK's robot is an
    `HPRobot` built from kingen's geometry (bench/peers.py `hp_axes`) and its FK is
    checked against the reference first; both solvers' solutions are checked by
    peers.py's one success test (`solution_stats`). Interleaved rounds; the speed-up is
    the median of the per-round EAIK/kingen ratios."""
    import peers
    from eaik.IK_HP import HPRobot

    robot = kingen.load(str(model))
    sol = kingen.solve_ik(robot)
    name = robot.name
    if sol.free is not None and len(sol.free) != 1:
        raise BenchError(f"{name}: EAIK is compared on one free joint, not {len(sol.free)}")
    k = None if sol.free is None else sol.free[0]
    if (k is None) != (qfree is None):
        raise BenchError(f"{name}: a free joint value is needed exactly for a free-joint "
                         "class")
    Q = sample(robot, poses, seed=11)
    if k is not None:
        Q[:, k] = qfree
    T = kingen.verify.reference.fkine(robot, Q)
    H, P, R0 = peers.hp_axes(robot)
    ebot = HPRobot(H, P, fixed_axes=[(k, qfree)] if k is not None else None)
    C = np.eye(4)
    C[:3, :3] = R0.T
    fk = np.array([ebot.fwdKin(q) for q in Q[:64]]) @ np.linalg.inv(C)
    fk_err = float(np.abs(fk - T[:64]).max())
    if not fk_err <= peers.FK_AGREE:
        raise BenchError(f"{name}: EAIK's FK differs from the reference by {fk_err:.1e}")
    eposes = [np.ascontiguousarray(t @ C) for t in T]
    eik = ebot.IK
    egot = [np.asarray(eik(p).Q, dtype=float).reshape(-1, robot.n) for p in eposes]

    with tempfile.TemporaryDirectory(prefix="kingen-eaik-") as tmp:
        files = kingen.generate(robot, ["c"])
        ffi, lib = kingen.verify.harness.compile_c(files, name, Path(tmp))
        tall = ffi.new("double[]", T.size)
        tall[0:T.size] = T.reshape(-1).tolist()
        ptrs = [tall + 16 * i for i in range(poses)]
        qbuf = ffi.new(f"double[{sol.nsol}][{robot.n}]")
        if k is None:
            ik = getattr(lib, f"{name}_ikine")
            fn = f"{name}_ikine"

            def k_c() -> None:
                for p in ptrs:
                    ik(p, qbuf)

            def one(p) -> None:
                ik(p, qbuf)
        else:
            ikf = getattr(lib, f"{name}_ikine_free")
            fn = f"{name}_ikine_free(T, {qfree:g})"

            def k_c() -> None:
                for p in ptrs:
                    ikf(p, qfree, qbuf)

            def one(p) -> None:
                ikf(p, qfree, qbuf)
        kgot = []
        for p in ptrs:
            one(p)
            kgot.append(np.frombuffer(ffi.buffer(qbuf), dtype=float).copy())

        def e_ik() -> None:
            for p in eposes:
                eik(p)

        rows = [peers.Row("ik", f"kingen C `{fn}` via cffi", k_c, poses, kingen=True),
                peers.Row("ik", "EAIK `IK(T)`", e_ik, poses)]
        peers.interleave(rows, rounds)
    speed = [e / kk for kk, e in zip(rows[0].times, rows[1].times, strict=True)]
    lo, hi = np.percentile(speed, [10, 90])
    return {"name": name, "fn": fn, "family": ebot.getKinematicFamily(), "fk_err": fk_err,
            "kingen": rows[0].per_item(), "eaik": rows[1].per_item(),
            "speedup": statistics.median(speed), "spread": (float(lo), float(hi)),
            "kcheck": peers.ik_check(peers.solution_stats(robot, kgot, T, Q), poses),
            "echeck": peers.ik_check(peers.solution_stats(robot, egot, T, Q), poses)}


def classes(args: argparse.Namespace) -> int:
    """Issue 11's benchmark: one table over the closed-form classes, the UR5 against its
    hand-written baseline, kingen against EAIK, and generation CPU per model."""
    started = time.perf_counter()
    when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    load0 = " ".join(f"{x:.1f}" for x in os.getloadavg())
    figs = []
    for model in CLASS_MODELS:
        print(f"  {model.name} ...", file=sys.stderr, flush=True)
        figs.append(class_figures(model, args))
    import gen_scale

    startup, _ = gen_scale.child_cpu(["--version"], ROOT)  # import kingen, the parser
    eaik: list[dict] = []
    eaik_note = ""
    if importlib.util.find_spec("eaik") is None:
        eaik_note = "EAIK not installed (pip install eaik, or the extra `bench`): skipped"
    else:
        for model, qfree in EAIK_MODELS:
            print(f"  EAIK {model.name} ...", file=sys.stderr, flush=True)
            eaik.append(eaik_figures(model, qfree, args.eaik_poses, args.eaik_rounds))
    md = args.markdown

    def num(x: float | None, unit: str = "") -> str:
        return "n/a" if x is None else f"{x:,.0f}{unit}"

    head = ["class (kingen)", "model", "sol.", "all solutions", "instr/call", "ns/call",
            "`_ikine_nearest` instr/call", "ns/call", "`kingen --lang all` CPU"]
    body = []
    for f in figs:
        gen_ok = verdict(f["gen_cpu"] <= TARGET_GEN_S)
        body.append([f["cls"], f["model"].name, str(f["nsol"]), f"`{f['fn']}`",
                     num(f["all"][0]), num(f["all"][1]), num(f["near"][0]),
                     num(f["near"][1]), f"{f['gen_cpu']:.2f} s {gen_ok}"])
    print(("### " if md else "") + f"kingen {kingen.__version__}: closed-form IK per class "
          "(issue 11)\n")
    print(fmt_table(head, body, md, right=(2, 4, 5, 6, 7, 8)))
    print()
    bullet = "- " if md else "  "
    lines = [f"machine: {machine()}; {cc_version(args.cc)}; Python "
             f"{platform.python_version()}, numpy {np.__version__}",
             f"date: {when}; load average (1, 5, 15 min) at the start {load0}, at the end "
             + " ".join(f"{x:.1f}" for x in os.getloadavg()),
             f"instructions: callgrind, libm included, difference of two call counts "
             f"({args.cg_calls:,} and {2 * args.cg_calls:,} for `_ikine`/`_ikine_nearest`; "
             "bench/ikine_free_bench.py's counts for the free-joint class); ns: harness "
             f"medians ({args.reps} passes over {NQ:,} targets; free joint: 7 passes over "
             "4,096), wall clock, moved by the load",
             "`kingen --lang all` CPU: user + system of a fresh `kingen MODEL --lang all` "
             f"process and its children (bench/gen_scale.py's `child_cpu`); target ≤ "
             f"{TARGET_GEN_S:g} s per model; of it the start-up (`kingen --version`: "
             f"import kingen, the parser) {startup:.2f} s",
             *(f"{f['model'].name}: {f['check']}" for f in figs)]
    hands = [f for f in figs if f["hand"]]
    for f in hands:
        h = f["hand"]
        ratio_i = f["all"][0] / h["all"][0] if f["all"][0] and h["all"][0] else None
        target = (f" (target ≤ {TARGET_HAND_UR5:g}×: "
                  f"{verdict(ratio_i is not None and ratio_i <= TARGET_HAND_UR5)})"
                  if f["name"] == "ur5" else "")
        lines.append(f"hand-written C bench/{h['file']} ({f['name']}): "
                     f"{num(h['all'][0])} instructions, {num(h['all'][1])} ns per call of all "
                     f"solutions; kingen/hand instructions "
                     f"{'n/a' if ratio_i is None else f'{ratio_i:.2f}×'}{target}, ns "
                     f"{f['all'][1] / h['all'][1]:.2f}×; {h['check']}")
    for s in lines:
        print(f"{bullet}{s}")
    if eaik or eaik_note:
        print(f"\n{'#### ' if md else ''}kingen against EAIK, per pose from Python\n")
    if eaik:
        head = ["model", "kingen", "per pose", "EAIK `IK(T)`",
                "kingen/EAIK time; speed-up (p10–p90)",
                f"target ≥ {TARGET_EAIK:g}×", "kingen check", "EAIK check"]
        body = [[e["name"], f"`{e['fn']}`", f"{e['kingen'] * 1e9:,.0f} ns",
                 f"{e['eaik'] * 1e9:,.0f} ns",
                 f"{1 / e['speedup']:.2f}; {e['speedup']:.1f}× "
                 f"({e['spread'][0]:.1f}–{e['spread'][1]:.1f})",
                 verdict(e["speedup"] >= TARGET_EAIK), e["kcheck"], e["echeck"]]
                for e in eaik]
        print(fmt_table(head, body, md, right=(2, 3, 4)))
        print()
        import peers

        for s in [f"{args.eaik_poses:,} reachable poses (reference FK of q uniform within "
                  "the limits, the Panda's free joint 7 at 0.3 rad in every pose: EAIK "
                  "locks it when the robot is built, kingen gets the same qfree); "
                  f"{args.eaik_rounds} interleaved rounds (bench/peers.py `interleave`)",
                  "EAIK: `HPRobot(H, P, fixed_axes)` from kingen's axes at q = 0 "
                  "(bench/peers.py `hp_axes`), its family "
                  + ", ".join(f"{e['name']} {e['family']}" for e in eaik)
                  + "; FK against the reference "
                  + ", ".join(f"{e['name']} {e['fk_err']:.1e}" for e in eaik),
                  "check: every returned row through the reference FK, "
                  f"‖[Δt; rotation angle]‖ ≤ {peers.SUCCESS:g} (bench/peers.py "
                  "`solution_stats`)"]:
            print(f"{bullet}{s}")
    if eaik_note:
        print(f"{bullet}{eaik_note}")
    print(f"\n{bullet}benchmark ran in {time.perf_counter() - started:.0f} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", type=Path, default=DEFAULT_MODEL, help="model YAML")
    ap.add_argument("--markdown", action="store_true", help="print the tables as markdown")
    ap.add_argument("--cc", default="gcc", help="C compiler for the harness (default gcc)")
    ap.add_argument("--reps", type=int, default=51,
                    help="timed passes of the C harness over the 65,536 targets (default 51)")
    ap.add_argument("--py-reps", type=int, default=5, help="repetitions of Python timings")
    ap.add_argument("--gen-runs", type=int, default=3, help="fresh-process render runs")
    ap.add_argument("--cg-calls", type=int, default=16384,
                    help="callgrind: calls in the first run; the second makes twice as many "
                         "(default 16384: the difference spans 16,384 distinct targets)")
    ap.add_argument("--keep", type=Path, metavar="DIR",
                    help="copy the rendered code, harness builds and callgrind outputs to DIR")
    ap.add_argument("--classes", action="store_true",
                    help="issue 11: one model per closed-form class, the UR5 hand baseline, "
                         "EAIK, generation CPU (instead of the one-model table)")
    ap.add_argument("--quick", action="store_true",
                    help="--classes with small counts: 5 passes, 2,048 callgrind calls, "
                         "300 EAIK poses, 3 rounds")
    ap.add_argument("--eaik-poses", type=int, default=2000, help="--classes: EAIK poses")
    ap.add_argument("--eaik-rounds", type=int, default=15, help="--classes: EAIK rounds")
    args = ap.parse_args(argv)
    if args.quick:
        args.reps, args.cg_calls, args.eaik_poses, args.eaik_rounds = 5, 2048, 300, 3
    try:
        return classes(args) if args.classes else bench(args)
    except (BenchError, kingen.IKError) as e:
        print(f"ikine_bench: {e}", file=sys.stderr)
        return 1


def bench(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    model = args.model.resolve()
    robot = kingen.load(str(model))
    name = robot.name
    is_puma = name == "puma560"
    sol = kingen.solve_ik(robot)
    files = kingen.generate(robot, ["c", "python"])
    nsol, tgt = sol.nsol, TARGET_SIZE[sol.target]
    csrc = files[f"{name}.c"]
    ops = {m.group(1): (m.group(2), m.group(3)) for m in re.finditer(
        r"\*\s+\w+?_(ikine|ikine_config): (\d+) operations \(([^)]*)\)", csrc)}
    body_all = function_source(csrc, f"{name}_ikine")
    body_one = function_source(csrc, f"{name}_ikine_config")
    cg_calls = (args.cg_calls, 2 * args.cg_calls)

    notes: list[str] = []
    with tempfile.TemporaryDirectory(prefix="kingen-ikbench-") as tmp:
        work = Path(tmp)
        Q, X, tfile, gen = prepare(robot, sol, files, work)

        decl = f'#include "{name}.h"\n'
        solvers = [build_harness(args.cc, "generated C", gen / f"{name}.c", gen,
                                 work / "c", decl, name, robot.n, nsol, tgt, nearest=True)]
        hand = hand_solver(args.cc, robot, nsol, tgt, gen, work)
        if hand:
            solvers.append(hand)
        checks: dict[str, Validation] = {}
        for s in list(solvers):
            try:
                checks[s.label] = validate(s, sol, tfile, Q, s.exe.parent)
            except BenchError as e:
                if s.label == "generated C":
                    raise
                notes.append(f"hand-written C skipped: {e}")
                solvers.remove(s)
        hand_s = solvers[1] if len(solvers) > 1 else None

        # Instruction counts (callgrind), then wall-clock times.
        cg: dict[tuple[str, str], Instr | None] = {}
        for s in solvers:
            pf = program_functions(s.exe)
            cg[(s.label, "all")] = callgrind(s, s.ikine, tfile, ["all"], cg_calls,
                                             s.exe.parent, pf)
            cg[(s.label, "c0")] = callgrind(s, s.ikine_config, tfile, ["config", "0"],
                                            cg_calls, s.exe.parent, pf)
            cg[(s.label, "cyc")] = callgrind(s, s.ikine_config, tfile, ["config", "-1"],
                                             cg_calls, s.exe.parent, pf)
            if s.ikine_nearest:
                cg[(s.label, "near")] = callgrind(s, s.ikine_nearest, tfile, ["nearest"],
                                                  cg_calls, s.exe.parent, pf)
        sites = {}
        for s in solvers:
            for k, fn, ck in (("all", s.ikine, "all"), ("one", s.ikine_config, "c0")):
                helpers = list(cg[(s.label, ck)].by_helper) if cg[(s.label, ck)] else []
                sites[(s.label, k)] = compiled_calls(s.exe, [fn, *helpers])
        ns: dict[tuple[str, str], tuple[float, float, float]] = {}
        for s in solvers:
            ns[(s.label, "all")] = time_c(s, tfile, ["all"], args.reps)
            ns[(s.label, "c0")] = time_c(s, tfile, ["config", "0"], args.reps)
            ns[(s.label, "cyc")] = time_c(s, tfile, ["config", "-1"], args.reps)
            if s.ikine_nearest:
                ns[(s.label, "near")] = time_c(s, tfile, ["nearest"], args.reps)

        # Python side.
        ffi, lib = build_cffi(robot, nsol, gen, work / "cffi")
        cf = time_cffi(sol, X, Q, ffi, lib, args.py_reps)
        (work / "py").mkdir()
        py = time_python(sol, X, Q, import_python(files, robot.name, work / "py"), args.py_reps)
        if args.keep:
            shutil.copytree(work, args.keep, dirs_exist_ok=True,
                            ignore=shutil.ignore_patterns("targets.bin", "cffi", "py"))
    if max(cf["residual"], py["residual"]) > TOL:
        raise BenchError(f"cffi/Python solutions miss their targets by "
                         f"{max(cf['residual'], py['residual']):.2e} (> {TOL:g})")
    gt = time_generation(model, args.gen_runs)

    puma = is_puma  # the anchors and targets are Puma 560 figures
    label = "Puma 560" if puma else name
    if not puma:
        notes.append("anchors and targets of issue 4 are Puma 560 figures: not shown")
    G = "generated C"
    ia, i0, ic = cg[(G, "all")], cg[(G, "c0")], cg[(G, "cyc")]
    rows: list[Row] = []
    if ia:
        rows.append(Row(f"C `{name}_ikine` (all {nsol}), instructions/call (callgrind, libm "
                        "incl.)", f"{ia.per_call:,.0f}",
                        f"hand-written C ≈ {HAND_ALL_INSTR:,}" if puma else "",
                        f"≤ {TARGET_ALL_INSTR:,}" if puma else "",
                        f"{verdict(ia.per_call <= TARGET_ALL_INSTR)} "
                        f"({ia.per_call / HAND_ALL_INSTR:.2f}× anchor)" if puma else ""))
        rows.append(Row("  solver body / program functions it calls / libm / harness loop",
                        split_row(ia),
                        "nearly all in 17 atan2 + 6 sqrt" if puma else ""))
    if i0 and ic:
        rows.append(Row(f"C `{name}_ikine_config`, instructions/call: config 0 / mean over "
                        "configs", f"{i0.per_call:,.0f} / {ic.per_call:,.0f}",
                        f"hand-written C ≈ {HAND_ONE_INSTR:,}" if puma else "",
                        f"≤ {TARGET_ONE_INSTR:,}" if puma else "",
                        f"{verdict(i0.per_call <= TARGET_ONE_INSTR)} "
                        f"({i0.per_call / HAND_ONE_INSTR:.2f}× anchor)" if puma else ""))
        rows.append(Row("  solver body / program functions it calls / libm / harness loop",
                        split_row(i0)))
    inear = cg.get((G, "near"))
    if ia and inear:
        rows.append(Row(f"C `{name}_ikine_nearest` (q_prev = q ± 1e-3), instructions/call",
                        f"{inear.per_call:,.0f}",
                        f"`{name}_ikine` {ia.per_call:,.0f}", "",
                        f"{inear.per_call / ia.per_call:.2f}× ikine, "
                        f"+{inear.per_call - ia.per_call:,.0f}"))
        rows.append(Row("  own code (unwrap, limits, distances) / program functions "
                        "(ikine) / libm / harness loop", split_row(inear)))
    if not ia:
        rows.append(Row("C instructions/call (callgrind)", "n/a (no valgrind)"))
    if hand_s:
        ha, h0, hc = (cg[(hand_s.label, k)] for k in ("all", "c0", "cyc"))
        if ha and h0 and hc:
            ur5 = name == "ur5" and ia
            rows.append(Row(f"hand-written C (bench/{HANDS[name].name}), instructions/call: "
                            f"all {nsol} / config 0 / mean over configs",
                            f"{ha.per_call:,.0f} / {h0.per_call:,.0f} / {hc.per_call:,.0f}",
                            "same harness and targets",
                            f"kingen `ikine` ≤ {TARGET_HAND_UR5:g}× hand" if ur5 else "",
                            (f"{verdict(ia.per_call <= TARGET_HAND_UR5 * ha.per_call)} " if ur5
                             else "")
                            + (f"kingen {ia.per_call / ha.per_call:.2f}× / "
                               f"{i0.per_call / h0.per_call:.2f}×" if ia and i0 else "")))
    a = ns[(G, "all")]
    rows.append(Row(f"C `{name}_ikine` (all {nsol}), ns/call ({args.cc} -O2)",
                    f"{a[0]:,.0f} ns",
                    f"EAIK {ANCHOR_EAIK_US} µs, IK-Geo {ANCHOR_IKGEO_US} µs, codegen "
                    f"{ANCHOR_CODEGEN_US} µs; hand C ≈ 0.43 µs" if puma else ""))
    rows.append(Row(f"C `{name}_ikine_config`, ns/call: config 0 / mean over configs",
                    f"{ns[(G, 'c0')][0]:,.0f} / {ns[(G, 'cyc')][0]:,.0f} ns",
                    "hand C ≈ 0.14 µs" if puma else ""))
    if (G, "near") in ns:
        rows.append(Row(f"C `{name}_ikine_nearest`, ns/call",
                        f"{ns[(G, 'near')][0]:,.0f} ns", f"`{name}_ikine` {a[0]:,.0f} ns"))
    if hand_s:
        h = [ns[(hand_s.label, k)][0] for k in ("all", "c0", "cyc")]
        rows.append(Row(f"hand-written C, ns/call: all {nsol} / config 0 / mean over configs",
                        f"{h[0]:,.0f} / {h[1]:,.0f} / {h[2]:,.0f} ns", "same harness"))
    rows.append(Row("C through cffi, per call: `ikine` / `ikine_config(T, 0)`",
                    f"{cf['call'] / 1000:.2f} / {cf['config'] / 1000:.2f} µs"))
    rows.append(Row("  bare cffi call, no-op C of the same signatures",
                    f"{cf['noop'] / 1000:.2f} / {cf['noop_config'] / 1000:.2f} µs"))
    rows.append(Row("  cffi with a list in, `ffi.unpack` rows out (`ikine`)",
                    f"{cf['convert'] / 1000:.2f} µs"))
    rows.append(Row("generated Python, per call: `ikine(T)` / `ikine_config(T, 0)`",
                    f"{py['scalar']:.1f} / {py['config']:.1f} µs"))
    rows.append(Row(f"generated numpy `ikine_batch(X)`, per target (M = {NQ:,})",
                    f"{py['batch']:.2f} µs"))
    if not math.isnan(py["valid"]):
        rows.append(Row("  `target_valid(row)` per target numpy row (a Python loop in "
                        "`ikine_batch`)", f"{py['valid']:.2f} µs"))
    rows.append(Row("derivation + emission: `render(robot, [\"c\", \"python\"])`, fresh "
                    "process, median wall (CPU)", f"{gt['render']:.2f} s ({gt['cpu']:.2f} s)",
                    "",
                    f"< {TARGET_GEN_S:g} s" if puma else "",
                    verdict(gt["render"] < TARGET_GEN_S) if puma else ""))
    rows.append(Row("  derivation `solve_ik` / IK functions' IR / rest of render (one run)",
                    f"{gt['derive']:.2f} / {gt['ik_ir']:.2f} / {gt['rest']:.2f} s"))

    v = checks[G]
    title = (f"kingen {kingen.__version__} closed-form IK benchmark: {label} "
             f"({model.name}, {sol.cls}, {nsol} configurations)")
    lines = [
        f"machine: {machine()}; {cc_version(args.cc)}; Python {platform.python_version()}, "
        f"numpy {np.__version__}; libc {' '.join(platform.libc_ver())}",
        f"targets: {NQ:,} distinct, fkine (numpy reference) of joint vectors uniform within "
        f"the joint limits; target = {TARGET_DOC[sol.target]}",
        f"validated before timing ({v.targets:,} targets, harness): {v.solutions:,} valid "
        f"solutions of `ikine`, max residual {v.max_residual:.1e} (`ikine_config` "
        f"{v.config_residual:.1e}) through the numpy reference over what the solver "
        "controls (verify.ikine.evaluate: the whole pose, a point, or SCARA position + yaw), "
        f"tolerance {TOL:g}; "
        f"`ikine_config(c)` = row c of `ikine` to {v.config_vs_all:.1e}; original q among "
        f"the solutions for {v.recovered:,}/{v.targets:,}; cffi/Python/numpy max residual "
        f"{max(cf['residual'], py['residual']):.1e}",
        f"`ikine_nearest` validated ({v.targets:,} targets, q_prev = q ± 1e-3): max residual "
        f"{v.nearest.max_residual:.1e}, {v.nearest.note()}, none farther from q_prev than q"
        if v.nearest else "",
        *(f"{s}: validated, {c.solutions:,} valid solutions, max residual "
          f"{c.max_residual:.1e}, original q recovered for {c.recovered:,}/{c.targets:,}"
          for s, c in checks.items() if s != G),
        f"generated operation counts (header): `ikine` {ops['ikine'][0]} ({ops['ikine'][1]}); "
        f"`ikine_config` {ops['ikine_config'][0]} ({ops['ikine_config'][1]})"
        if "ikine" in ops and "ikine_config" in ops else "",
        f"instructions: (I({2 * args.cg_calls:,} calls) − I({args.cg_calls:,} calls)) / "
        f"{args.cg_calls:,}, callgrind, libm included; the split follows the callgrind call "
        "graph (own code includes its PLT jumps; library calls are inclusive)" if ia else "",
        "C harness: {} passes over the targets, median (p10–p90): all {:.0f} ({:.0f}–{:.0f}) "
        "ns, config 0 {:.0f} ({:.0f}–{:.0f}) ns, configs in turn {:.0f} ({:.0f}–{:.0f}) ns"
        .format(args.reps, *ns[(G, "all")], *ns[(G, "c0")], *ns[(G, "cyc")]),
        f"cffi: C work inside the cffi call ≈ {cf['call'] - cf['noop']:.0f} ns (`ikine`), "
        f"{cf['config'] - cf['noop_config']:.0f} ns (`ikine_config`)",
        f"render: {args.gen_runs} fresh interpreters, {gt['min']:.2f}–{gt['max']:.2f} s wall "
        "(the verdict is on the wall median; the process CPU time is the figure that the "
        "load of a shared machine moves least); "
        f"`import kingen` adds {gt['import']:.2f} s and `kingen.load` {gt['load']:.2f} s",
        "timings are wall-clock medians and move with machine load; the instruction "
        "counts are the repeatable figures",
        *notes,
    ]
    lines = [s for s in lines if s]
    md = args.markdown
    print(f"### {title}\n" if md else f"{title}\n")
    print(fmt_table(["Measurement", "kingen", "Anchor", "Target", ""],
                    [[r.what, r.value, r.anchor, r.target, r.status] for r in rows], md))
    print()
    for s in lines:
        print(f"- {s}" if md else f"  {s}")
    sections = [(f"`{name}_ikine`", ia, source_calls(body_all), sites[(G, "all")]),
                (f"`{name}_ikine_config` (config 0)", i0, source_calls(body_one),
                 sites[(G, "one")]),
                (f"`{name}_ikine_config` (configs in turn)", ic, {}, {})]
    if hand_s:
        sections += [("hand `ikine`", cg[(hand_s.label, "all")], {},
                      sites[(hand_s.label, "all")]),
                     ("hand `ikine_config` (config 0)", cg[(hand_s.label, "c0")], {},
                      sites[(hand_s.label, "one")])]
    if ia:
        print(f"\n{'#### ' if md else ''}Where the instructions go (callgrind, per call)\n")
        print(libm_table(sections, md))
        ns_, nc_, both = trig_pairs(body_all)
        print()
        extra = [
            "source calls: calls written in the C source (sin and cos of one argument are "
            "merged by gcc into one `sincos` call); call sites: call instructions in the "
            "compiled function (objdump; `sqrt` call sites are the errno fallback of the "
            "inline `sqrtsd`, counted apart with `divsd`); calls/solve and instr/call: "
            "callgrind, inclusive; own code includes inline sqrtsd/divsd",
            f"`{name}_ikine` source: {ns_} distinct sin arguments, {nc_} distinct cos "
            f"arguments, {both} with both" if ns_ or nc_ else "",
        ]
        extra = [e for e in extra if e]
        for s in extra:
            print(f"- {s}" if md else f"  {s}")
    elapsed = time.perf_counter() - started
    print(f"\n{'- ' if md else '  '}benchmark ran in {elapsed:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
