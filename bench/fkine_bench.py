"""Forward-kinematics benchmark (issue 2, section 8): prints one table for a model.

    python bench/fkine_bench.py                      # Puma 560, plain-text table
    python bench/fkine_bench.py --markdown           # the same as markdown (README)
    python bench/fkine_bench.py --model models/X.yaml

The code measured is generated afresh through the kingen API into a temporary
directory (`kingen.generate` + `kingen.codegen.emit.write_files`), not read from `generated/`.

Rows:
- generated C `<name>_fkine`, called from a small C harness (bench/harness_fkine.c) built
  with -O2 as separate translation units: ns/call, median of many passes over 65,536
  distinct configurations (uniform within the joint limits; fewer and the branch predictor
  learns libm's branches), results stored to a volatile sink;
- instructions per call with `valgrind --tool=callgrind`, libm included: the harness runs
  twice with different call counts, and the difference in instructions over the
  difference in calls excludes start-up. This is the repeatable figure to track;
- the generated C through cffi (API mode, -O2) from a Python loop with preallocated
  buffers, and the bare cffi cost of a no-op C function of the same signature;
- the generated scalar Python `fkine(q)`, the numpy `fkine_batch(Q)` and kingen's numpy
  reference `kingen.verify.reference.fkine(robot, Q)`, the last two per configuration at M = 100k;
- generation time: `kingen.load` + `kingen.generate(robot, ["c", "python"])`, each run
  in a fresh interpreter (cold sympy caches; imports excluded and reported separately).

For the Puma 560 a hand-expanded C version (bench/hand_puma560.c) is measured in the same
harness on the same inputs, as a like-for-like baseline for the anchors.

Benchmarks print figures; they do not fail: the last column says PASS or MISS against
the targets of the issue.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import kingen
import kingen.codegen.emit
from kingen.verify import reference
from kingen.verify.harness import import_python

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
DEFAULT_MODEL = ROOT / "models" / "puma560.yaml"
HARNESS = HERE / "harness_fkine.c"
HAND_PUMA = HERE / "hand_puma560.c"

NQ = 65536  # distinct inputs in the C harness (must match KB_NQ in harness_fkine.c)
BATCH = 100_000  # configurations per numpy batch
CG_CALLS = (NQ, 3 * NQ)  # the two callgrind runs

# Anchors and targets of issue 2, section 8 (Puma 560, this machine class).
HAND_INSTR = 940
TARGET_INSTR = 990  # 1.05 x the hand-expanded count
TARGET_CFFI_US = 0.5
TARGET_BATCH_US = 0.1
TARGET_GEN_S = 2.0

CC_FLAGS = ["-std=c99", "-O2"]


@dataclass
class Row:
    what: str
    value: str
    anchor: str = ""
    target: str = ""
    status: str = ""


# ----------------------------------------------------------------------------- helpers


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


def median_spread(values: list[float]) -> tuple[float, float, float]:
    """Median and the 10th/90th percentiles."""
    v = sorted(values)
    q = np.percentile(v, [10, 90])
    return statistics.median(v), float(q[0]), float(q[1])


def verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def sample(robot: kingen.Robot, m: int, seed: int = 2) -> np.ndarray:
    lim = np.array(robot.joint_limits(), dtype=float)
    return np.random.default_rng(seed).uniform(lim[:, 0], lim[:, 1], size=(m, robot.n))


def max_error(got: np.ndarray, expected: np.ndarray) -> float:
    return float(np.max(np.abs(got - expected)))


# ----------------------------------------------------------------------------- C harness


def write_config(path: Path, header: str, fn: str, dof: int, robot: kingen.Robot) -> None:
    lim = robot.joint_limits()
    lo = ", ".join(repr(float(a)) for a, _ in lim)
    hi = ", ".join(repr(float(b)) for _, b in lim)
    rows, cols = robot.pose_shape
    decl = f'#include "{header}"\n' if header else f"void {fn}(const double *q, double *T);\n"
    path.write_text(
        "/* Rendered by bench/fkine_bench.py for bench/harness_fkine.c. */\n"
        + decl
        + f"#define KB_FKINE {fn}\n#define KB_DOF {dof}\n#define KB_POSE {rows * cols}\n"
        + f"#define KB_SINK {cols - 1} /* T[0][last]: translation x */\n"
        + f"static const double kb_qlo[KB_DOF] = {{{lo}}};\n"
        + f"static const double kb_qhi[KB_DOF] = {{{hi}}};\n",
        encoding="utf-8")


def build_harness(cc: str, source: Path, incdir: Path, work: Path, robot: kingen.Robot,
                  header: str, fn: str, dof: int) -> Path:
    work.mkdir(parents=True, exist_ok=True)
    write_config(work / "kb_config.h", header, fn, dof, robot)
    exe = work / "harness"
    run([cc, *CC_FLAGS, "-I", str(work), "-I", str(incdir), str(HARNESS), str(source),
         "-o", str(exe), "-lm"])
    return exe


def harness_error(exe: Path, robot: kingen.Robot) -> float:
    """Max abs difference of the harness's first result from the numpy reference."""
    out = run([str(exe), "check"]).stdout.split("\n")
    q = np.array([float(x) for x in out[0].split()])
    T = np.array([float(x) for x in out[1].split()])
    return max_error(T, reference.fkine(robot, q[None, :]).reshape(-1))


def time_c(exe: Path, reps: int) -> tuple[float, float, float]:
    ns = [float(x) for x in run([str(exe), "time", str(reps)]).stdout.split()]
    return median_spread(ns)


@dataclass
class Instr:
    per_call: float  # difference method: everything executed per extra call
    body: float  # the fkine function itself
    libm: float  # sin/cos (sincos) and PLT stubs: everything outside the program
    loop: float  # the harness loop (main)


_CG_LINE = re.compile(r"^\s*([\d,]+)\s+\([\s\d.]+%\)\s+(.*)$")


def callgrind(exe: Path, fn: str, work: Path) -> Instr | None:
    """Instructions per call from two callgrind runs (start-up cancels in the difference)."""
    if not shutil.which("valgrind") or not shutil.which("callgrind_annotate"):
        return None
    totals, parts = [], []
    for k, n in enumerate(CG_CALLS):
        out = work / f"callgrind.{k}.out"
        run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe),
             "count", str(n)])
        text = out.read_text(encoding="utf-8", errors="replace")
        totals.append(int(re.search(r"^totals:\s*(\d+)", text, re.M).group(1)))
        ann = run(["callgrind_annotate", "--threshold=100", "--inclusive=no", str(out)]).stdout
        split = {"body": 0, "loop": 0}
        for line in ann.splitlines():
            m = _CG_LINE.match(line)
            if not m or "PROGRAM TOTALS" in m.group(2):
                continue
            ir = int(m.group(1).replace(",", ""))
            func = m.group(2).split(":", 1)[-1].split(" [")[0].strip()
            if func == fn:
                split["body"] += ir
            elif func in ("main", "calls", "pass"):
                split["loop"] += ir
        parts.append(split)
    dn = CG_CALLS[1] - CG_CALLS[0]
    per_call = (totals[1] - totals[0]) / dn
    body = (parts[1]["body"] - parts[0]["body"]) / dn
    loop = (parts[1]["loop"] - parts[0]["loop"]) / dn
    return Instr(per_call, body, per_call - body - loop, loop)


# ----------------------------------------------------------------------------- Python side


def build_cffi(robot: kingen.Robot, gen: Path, work: Path):
    """The generated C as a cffi API-mode extension (-O2), plus a no-op of the same type."""
    import cffi

    name = robot.name
    ffi = cffi.FFI()
    ffi.cdef(f"void {name}_fkine(const double *q, double *T);\n"
             "void kb_noop(const double *q, double *T);")
    modname = f"_kb_fkine_bench_{name}"
    ffi.set_source(modname, f'#include "{name}.h"\n'
                   "static void kb_noop(const double *q, double *T) { (void)q; (void)T; }\n",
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


def time_cffi(robot: kingen.Robot, ffi, lib, reps: int) -> dict[str, float]:
    """ns per call from a Python loop over NQ preallocated input pointers."""
    rows, cols = robot.pose_shape
    pose, n = rows * cols, robot.n
    Q = sample(robot, NQ, seed=3)
    qall = ffi.new("double[]", Q.size)
    qall[0:Q.size] = Q.reshape(-1).tolist()
    ptrs = [qall + n * i for i in range(NQ)]
    tbuf = ffi.new("double[]", pose)
    fk, noop = getattr(lib, f"{robot.name}_fkine"), lib.kb_noop
    qlists = Q[:8192].tolist()
    qbuf = ffi.new("double[]", n)
    unpack = ffi.unpack

    def calls():
        for p in ptrs:
            fk(p, tbuf)

    def noops():
        for p in ptrs:
            noop(p, tbuf)

    def loop_only():
        for _p in ptrs:
            pass

    def convert():  # list in, list out: what a caller holding Python floats pays
        for q in qlists:
            qbuf[0:n] = q
            fk(qbuf, tbuf)
            unpack(tbuf, pose)

    got = []
    for q in Q[:64]:
        qbuf[0:n] = q.tolist()
        fk(qbuf, tbuf)
        got.append(unpack(tbuf, pose))
    err = max_error(np.array(got), reference.fkine(robot, Q[:64]).reshape(64, -1))
    return {
        "call": statistics.median(time_loop(calls, reps)) / NQ * 1e9,
        "noop": statistics.median(time_loop(noops, reps)) / NQ * 1e9,
        "loop": statistics.median(time_loop(loop_only, reps)) / NQ * 1e9,
        "convert": statistics.median(time_loop(convert, reps)) / len(qlists) * 1e9,
        "error": err,
    }


def time_python(robot: kingen.Robot, mod, reps: int) -> dict[str, float]:
    Q = sample(robot, BATCH, seed=4)
    expected = reference.fkine(robot, Q)
    qlists = Q[:8192].tolist()
    fkine, batch = mod.fkine, mod.fkine_batch

    def scalar():
        for q in qlists:
            fkine(q)

    err = max(max_error(np.array([fkine(q) for q in qlists[:256]]), expected[:256]),
              max_error(batch(Q), expected))
    return {
        "scalar": statistics.median(time_loop(scalar, reps)) / len(qlists) * 1e6,
        "batch": statistics.median(time_loop(lambda: batch(Q), reps)) / BATCH * 1e6,
        "reference": statistics.median(time_loop(lambda: reference.fkine(robot, Q),
                                                 max(3, reps // 2))) / BATCH * 1e6,
        "error": err,
    }


_GEN_SCRIPT = """
import sys, time
t0 = time.perf_counter()
import kingen
import kingen.codegen.emit
t1 = time.perf_counter()
robot = kingen.load(sys.argv[1])
files = kingen.generate(robot, ["c", "python"])
t2 = time.perf_counter()
print(t1 - t0, t2 - t1, sum(len(v) for v in files.values()))
"""


def time_generation(model: Path, runs: int) -> tuple[float, float, float, float]:
    """Median (load + render) and import time, each run in a fresh interpreter."""
    imports, gens = [], []
    for _ in range(runs):
        out = run([sys.executable, "-c", _GEN_SCRIPT, str(model)]).stdout.split()
        imports.append(float(out[0]))
        gens.append(float(out[1]))
    g = median_spread(gens)
    return g[0], min(gens), max(gens), statistics.median(imports)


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
    return f"{cpu}, {os.cpu_count()} CPUs, {platform.system()} {platform.release()}"


def cc_version(cc: str) -> str:
    try:
        return run([cc, "--version"]).stdout.splitlines()[0]
    except (OSError, subprocess.CalledProcessError):
        return cc


def fmt_table(rows: list[Row], markdown: bool) -> str:
    head = Row("Measurement", "kingen", "Anchor", "Target", "")
    if markdown:
        out = ["| " + " | ".join([head.what, head.value, head.anchor, head.target, ""])
               + " |", "|---|--:|---|---|---|"]
        out += ["| " + " | ".join([re.sub(r"^  ", "↳ ", r.what), r.value, r.anchor, r.target,
                                    r.status]) + " |" for r in rows]
        return "\n".join(out)
    cols = [[r.what, r.value, r.anchor, r.target, r.status] for r in [head, *rows]]
    widths = [max(len(c[i]) for c in cols) for i in range(5)]
    lines = []
    for k, c in enumerate(cols):
        lines.append("  ".join(s.rjust(w) if i == 1 else s.ljust(w)
                               for i, (s, w) in enumerate(zip(c, widths, strict=True)))
                     .rstrip())
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", type=Path, default=DEFAULT_MODEL, help="model YAML")
    ap.add_argument("--markdown", action="store_true", help="print the table as markdown")
    ap.add_argument("--cc", default="gcc", help="C compiler for the harness (default gcc)")
    ap.add_argument("--reps", type=int, default=101,
                    help="timed passes of the C harness over the 65,536 inputs (default 101)")
    ap.add_argument("--py-reps", type=int, default=9, help="repetitions of Python timings")
    ap.add_argument("--gen-runs", type=int, default=5, help="fresh-process generation runs")
    args = ap.parse_args(argv)
    started = time.perf_counter()

    model = args.model.resolve()
    robot = kingen.load(str(model))
    name = robot.name
    is_puma = name == "puma560"
    files = kingen.generate(robot, ["c", "python"])
    ops = re.search(r"_?fkine: (\d+) operations \(([^)]*)\)", files[f"{name}.c"])

    rows: list[Row] = []
    notes: list[str] = []
    with tempfile.TemporaryDirectory(prefix="kingen-bench-") as tmp:
        work = Path(tmp)
        gen = work / "generated"
        kingen.codegen.emit.write_files(files, gen)

        # C harness: generated code (and, for the Puma, the hand-expanded baseline).
        exe = build_harness(args.cc, gen / f"{name}.c", gen, work / "c", robot,
                            f"{name}.h", f"{name}_fkine", robot.n)
        c_err = harness_error(exe, robot)
        hand_exe = None
        if is_puma and HAND_PUMA.exists():
            hand_exe = build_harness(args.cc, HAND_PUMA, gen, work / "hand", robot, "",
                                     "hand_puma560_fkine", 6)
            if harness_error(hand_exe, robot) > 1e-12:
                notes.append("hand-expanded C skipped: it does not match this model's pose")
                hand_exe = None
        instr = callgrind(exe, f"{name}_fkine", work / "c")
        hand_instr = callgrind(hand_exe, "hand_puma560_fkine", work / "hand") if hand_exe \
            else None
        c_ns = time_c(exe, args.reps)
        hand_ns = time_c(hand_exe, args.reps) if hand_exe else None

        # Python side.
        ffi, lib = build_cffi(robot, gen, work / "cffi")
        cf = time_cffi(robot, ffi, lib, args.py_reps)
        (work / "py").mkdir()
        py = time_python(robot, import_python(files, robot.name, work / "py"), args.py_reps)
    gen_med, gen_min, gen_max, import_s = time_generation(model, args.gen_runs)

    label = "Puma 560" if is_puma else name
    puma = is_puma  # the anchors and targets are Puma 560 figures
    if not puma:
        notes.append("anchors and targets of issue 2 are Puma 560 figures: not shown")
    ncos = re.search(r"(\d+) cos", ops.group(2)) if ops else None
    if instr and ncos:
        notes.append(f"libm: {instr.libm / int(ncos.group(1)):.0f} instructions per joint's "
                     "sin/cos (gcc -O2 merges each pair into one sincos call); glibc's cost "
                     "grows with |q| (range reduction), so it depends on the joint limits")
    if instr:
        rows.append(Row(f"C `{name}_fkine`, instructions/call (callgrind, libm incl.)",
                        f"{instr.per_call:,.0f}",
                        "hand-expanded C ≈ 940; SymForce C++ ≈ 1,040" if puma else "",
                        f"≤ {TARGET_INSTR:,}" if puma else "",
                        verdict(instr.per_call <= TARGET_INSTR) if puma else ""))
        rows.append(Row("  of which: fkine body / libm sin+cos / harness loop",
                        f"{instr.body:,.0f} / {instr.libm:,.0f} / {instr.loop:,.0f}",
                        "six sin/cos pairs ≈ 70% of hand C" if puma else ""))
    else:
        rows.append(Row("C instructions/call (callgrind)", "n/a (no valgrind)"))
    if hand_instr:
        ratio = instr.per_call / hand_instr.per_call if instr else float("nan")
        rows.append(Row("hand-expanded C (bench/hand_puma560.c), same harness and inputs",
                        f"{hand_instr.per_call:,.0f}", "", "kingen ≤ 1.05× this",
                        f"{verdict(ratio <= 1.05)} ({ratio:.3f}×)" if instr else ""))
        rows.append(Row("  of which: fkine body / libm sin+cos / harness loop",
                        f"{hand_instr.body:,.0f} / {hand_instr.libm:,.0f} / "
                        f"{hand_instr.loop:,.0f}"))
    rows.append(Row(f"C `{name}_fkine`, ns/call (C harness, {args.cc} -O2)",
                    f"{c_ns[0]:.0f} ns",
                    "hand C ≈ 120 ns; Pinocchio C++ 230–330 ns" if puma else ""))
    if hand_ns:
        rows.append(Row("hand-expanded C, ns/call (same harness)", f"{hand_ns[0]:.0f} ns"))
    rows.append(Row("C through cffi, per call (Python loop, preallocated buffers)",
                    f"{cf['call'] / 1000:.2f} µs", "Pinocchio from Python 0.55 µs/call"
                    if puma else "", f"< {TARGET_CFFI_US} µs" if puma else "",
                    verdict(cf["call"] / 1000 < TARGET_CFFI_US) if puma else ""))
    rows.append(Row("  bare cffi call (no-op C function, same loop)",
                    f"{cf['noop'] / 1000:.2f} µs"))
    rows.append(Row("  cffi with list in, `ffi.unpack` out", f"{cf['convert'] / 1000:.2f} µs"))
    rows.append(Row("generated Python `fkine(q)`, per call", f"{py['scalar']:.2f} µs",
                    "Pinocchio from Python 0.55 µs/call" if puma else ""))
    rows.append(Row(f"generated numpy `fkine_batch(Q)`, per configuration (M = {BATCH:,})",
                    f"{py['batch']:.3f} µs", "best Python toolbox 0.72 µs (batched)"
                    if puma else "", f"< {TARGET_BATCH_US} µs" if puma else "",
                    verdict(py["batch"] < TARGET_BATCH_US) if puma else ""))
    rows.append(Row(f"numpy reference `kingen.verify.reference.fkine`, per configuration "
                    f"(M = {BATCH:,})", f"{py['reference']:.3f} µs",
                    "best Python toolbox 0.72 µs (batched)" if puma else ""))
    rows.append(Row("generation: load + render C and Python (fresh process, median)",
                    f"{gen_med:.2f} s", "", f"< {TARGET_GEN_S:g} s" if puma else "",
                    verdict(gen_med < TARGET_GEN_S) if puma else ""))

    title = f"kingen {kingen.__version__} forward-kinematics benchmark: {label} ({model.name})"
    c_lo, c_hi = c_ns[1], c_ns[2]
    notes = [
        f"machine: {machine()}; {cc_version(args.cc)}; Python {platform.python_version()}, "
        f"numpy {np.__version__}; libc {' '.join(platform.libc_ver())}",
        f"generated `{name}_fkine`: {ops.group(1)} operations after CSE ({ops.group(2)}); "
        f"max abs error vs numpy reference: harness {c_err:.1e}, cffi {cf['error']:.1e}, "
        f"Python/numpy {py['error']:.1e}" if ops else "",
        f"C harness: {NQ:,} distinct configurations uniform within the joint limits, "
        f"{args.reps} passes, median {c_ns[0]:.1f} ns (p10–p90 {c_lo:.1f}–{c_hi:.1f})"
        + (f"; hand-expanded {hand_ns[0]:.1f} ns (p10–p90 {hand_ns[1]:.1f}–{hand_ns[2]:.1f})"
           if hand_ns else ""),
        "instructions: (I(3·65,536 calls) − I(65,536 calls)) / 131,072, callgrind, libm "
        "included; split per function by callgrind_annotate (the body includes its PLT "
        "jumps; libm is everything outside the harness binary, i.e. sincos)" if instr else "",
        f"cffi: the Python `for` loop alone costs {cf['loop']:.0f} ns per iteration "
        f"(included above); C work inside the cffi call ≈ {cf['call'] - cf['noop']:.0f} ns",
        f"generation: {args.gen_runs} fresh interpreters, {gen_min:.2f}–{gen_max:.2f} s; "
        f"`import kingen` adds {import_s:.2f} s",
        "timings are wall-clock medians and move with machine load; the instruction "
        "count is the repeatable figure",
        *notes,
    ]
    notes = [n for n in notes if n]
    print(f"### {title}\n" if args.markdown else f"{title}\n")
    print(fmt_table(rows, args.markdown))
    print()
    for n in notes:
        print(f"- {n}" if args.markdown else f"  {n}")
    elapsed = time.perf_counter() - started
    print(f"\n{'- ' if args.markdown else '  '}benchmark ran in {elapsed:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
