"""Numerical-IK and Jacobian benchmark (issue 5): prints one table.

    python bench/ikine_num_bench.py                  # Puma 560, Panda, Baxter: plain text
    python bench/ikine_num_bench.py --markdown       # the same as markdown (README)
    python bench/ikine_num_bench.py --success-all    # plus the success table for every model
    python bench/ikine_num_bench.py --models puma560 --targets 2000 --reps 3

The code measured is generated afresh through the kingen API into a temporary directory
(`kingen.generate` + `kingen.codegen.emit.write_files`), not read from `generated/`.

Per model, on the same `--targets` (default 10,000) random reachable targets (numpy
reference FK of q uniform within the joint limits) from random starts (uniform within the
limits), default options (`KG_IK_OPTIONS_DEFAULT`: tol 1e-12, up to 100 iterations per
attempt and 50 restarts):
- generated C `<name>_ikine_num_info` from a C harness (bench/harness_ikine_num.c, -O2,
  separate translation units): µs per solve (median of `--reps` passes over all targets),
  converged %, median and p99 iterations (FK+Jacobian evaluations, all solves), max
  residual of the converged solves, and the max error of the converged solutions against
  the target measured with the numpy reference FK (must be ≤ 1e-10);
- instructions per solve with `valgrind --tool=callgrind` (libm included): two runs over
  the first 100 and 1,100 targets; the difference over 1,000 solves excludes start-up;
- the same C through cffi (API mode, -O2) from a Python loop, inputs copied from Python
  floats each call, and whether it gave the same results as the harness;
- the numpy batch solver `ikine_num_batch` over all targets at once, per target.
For the first model (default the Puma 560) also the Jacobians: ns/call of jacob0,
fkine_jacob0, fkine and manipulability over 65,536 distinct configurations (C harness),
and callgrind instructions per call.

Benchmarks print figures; they do not fail: the last column says PASS or MISS against
the targets of the issue (Puma 560 figures).
"""

from __future__ import annotations

import argparse
import platform
import re
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from fkine_bench import Row, cc_version, fmt_table, machine, median_spread, run, verdict  # noqa: E402

import kingen  # noqa: E402
import kingen.codegen.emit  # noqa: E402
from kingen.kinematics import jacobian as kjac  # noqa: E402
from kingen.verify import ikine_num, jacobian, reference  # noqa: E402
from kingen.verify.harness import compile_c, import_python  # noqa: E402

ROOT = HERE.parent
HARNESS = HERE / "harness_ikine_num.c"
CC_FLAGS = ["-std=c99", "-O2"]
DEFAULT_MODELS = ["puma560", "panda", "baxter_left"]
LABELS = {"puma560": "Puma 560", "panda": "Panda", "baxter_left": "Baxter left arm"}
SEED = 2024
CG_SOLVES = (100, 1100)
CG_CALLS = (16384, 49152)

# Anchors and targets of issue 5 (Puma 560, this machine class) and issue 13 item 5.
ANCHOR_RTB_US = 96.0  # roboticstoolbox-python C++ LM, per Puma solve from Python
TARGET_SOLVE_US = 10.0
TARGET_SUCCESS = 0.99
TARGET_RESIDUAL = 1e-10
TARGET_JACOB_NS = 100.0
TARGET_INSTRUCTIONS = 40_000  # Puma, per solve (issue 13)
TARGET_SUCCESS_ALL = 0.999  # every shipped model, 10,000 targets (issue 13)


def write_config(path: Path, robot: kingen.Robot) -> None:
    lim = robot.joint_limits()
    lo = ", ".join(repr(float(a)) for a, _ in lim)
    hi = ", ".join(repr(float(b)) for _, b in lim)
    rows, cols = robot.pose_shape
    path.write_text(
        "/* Rendered by bench/ikine_num_bench.py for bench/harness_ikine_num.c. */\n"
        f'#include "{robot.name}.h"\n'
        f"#define KB_PREFIX(fn) {robot.name}_##fn\n"
        f"#define KB_DOF {robot.n}\n#define KB_POSE {rows * cols}\n"
        f"#define KB_ROWS {kjac.task_rows(robot)}\n"
        f"static const double kb_qlo[KB_DOF] = {{{lo}}};\n"
        f"static const double kb_qhi[KB_DOF] = {{{hi}}};\n", encoding="utf-8")


def build_harness(cc: str, robot: kingen.Robot, gen: Path, work: Path) -> Path:
    work.mkdir(parents=True, exist_ok=True)
    write_config(work / "kb_ik_config.h", robot)
    exe = work / "harness"
    run([cc, *CC_FLAGS, "-I", str(work), "-I", str(gen), str(HARNESS),
         str(gen / f"{robot.name}.c"), "-o", str(exe), "-lm"])
    return exe


def write_cases(path: Path, T: np.ndarray, Q0: np.ndarray) -> None:
    data = np.concatenate([T.reshape(len(T), -1), Q0], axis=1)
    path.write_bytes(np.concatenate([[float(len(T))], data.reshape(-1)]).tobytes())


def read_results(path: Path, n: int):
    rows = [line.split() for line in path.read_text().splitlines()]
    status = np.array([int(r[0]) for r in rows])
    iters = np.array([int(r[1]) for r in rows])
    attempts = np.array([int(r[2]) for r in rows])
    resid = np.array([float(r[3]) for r in rows])
    Q = np.array([[float(v) for v in r[4:4 + n]] for r in rows])
    return status, iters, attempts, resid, Q


def stats(robot, T, status, iters, resid, Q) -> dict:
    conv = status == ikine_num.CONVERGED
    err = 0.0
    if conv.any():
        err = float(ikine_num.pose_error(robot, reference.fkine(robot, Q[conv]), T[conv]).max())
    return {"conv": float(conv.mean()), "median": float(np.median(iters)),
            "p99": float(np.percentile(iters, 99)),
            "max_res": float(resid[conv].max()) if conv.any() else float("nan"),
            "err": err, "status": np.bincount(status, minlength=4).tolist(),
            "above_tol": int(np.sum(conv & (resid > ikine_num.DEFAULTS["tol"])))}


def callgrind_total(cmd: list[str], out: Path) -> int:
    run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *cmd])
    text = out.read_text(encoding="utf-8", errors="replace")
    return int(re.search(r"^totals:\s*(\d+)", text, re.M).group(1))


def have_callgrind() -> bool:
    return bool(shutil.which("valgrind"))


def time_cffi(robot, ffi, lib, T, Q0, passes: int):
    """µs per solve from a Python loop (inputs copied from Python floats each call)."""
    fn = getattr(lib, f"{robot.name}_ikine_num_info")
    opt = ffi.new("kg_ik_options *")
    getattr(lib, f"{robot.name}_ikine_num_defaults")(opt)
    size, n = T[0].size, robot.n
    tb, qb, out = ffi.new("double[]", size), ffi.new("double[]", n), ffi.new("double[]", n)
    info = ffi.new("kg_ik_info *")
    tl, ql = T.reshape(len(T), -1).tolist(), Q0.tolist()
    results = []

    def one_pass(record: bool):
        for t, q0 in zip(tl, ql, strict=True):
            tb[0:size] = t
            qb[0:n] = q0
            s = fn(tb, qb, opt, out, info)
            if record:
                results.append((s, info.iterations, list(out), info.residual))

    one_pass(True)
    times = []
    for _ in range(passes):
        t0 = time.perf_counter()
        one_pass(False)
        times.append((time.perf_counter() - t0) / len(tl) * 1e6)
    return statistics.median(times), results


def model_rows(name: str, args, work: Path, notes: list[str]) -> tuple[list[Row], dict]:
    robot = kingen.load(ROOT / "models" / f"{name}.yaml")
    label = LABELS.get(name, name)
    puma = name == "puma560"
    files = kingen.generate(robot, ["c", "python"])
    gen = work / name / "gen"
    kingen.codegen.emit.write_files(files, gen)
    exe = build_harness(args.cc, robot, gen, work / name / "c")
    _, T, Q0 = ikine_num.random_targets(robot, args.targets, SEED)
    cases = work / name / "cases.bin"
    write_cases(cases, T, Q0)
    out = work / name / "results.txt"
    ns = [float(x) for x in run([str(exe), "ik", str(cases), str(out), str(args.reps)]
                                ).stdout.split()]
    us = median_spread(ns)[0] / 1000
    st, it, att, res, Q = read_results(out, robot.n)
    s = stats(robot, T, st, it, res, Q)
    rows = []
    ok = (s["conv"] >= TARGET_SUCCESS and s["err"] <= TARGET_RESIDUAL
          and us < TARGET_SOLVE_US and s["above_tol"] == 0)
    rows.append(Row(f"{label}: C `{name}_ikine_num`, per solve (C harness, {args.cc} -O2)",
                    f"{us:.2f} µs", "", f"< {TARGET_SOLVE_US:g} µs at ≥ 99% and ≤ 1e-10"
                    if puma else "", verdict(ok) if puma else ""))
    rows.append(Row("  converged / iterations median, p99 / max residual / max error (ref. FK)",
                    f"{100 * s['conv']:.2f}% / {s['median']:.0f}, {s['p99']:.0f} / "
                    f"{s['max_res']:.1e} / {s['err']:.1e}",
                    "toolbox: success at residual ~1e-3 m" if puma else ""))
    if have_callgrind() and not args.no_callgrind:
        tot = [callgrind_total([str(exe), "ikcount", str(cases), str(k)],
                               work / name / f"cg.ik.{k}") for k in CG_SOLVES]
        per = (tot[1] - tot[0]) / (CG_SOLVES[1] - CG_SOLVES[0])
        rows.append(Row("  instructions per solve (callgrind, libm incl., mean of 1,000)",
                        f"{per:,.0f}", "", f"≤ {TARGET_INSTRUCTIONS:,}" if puma else "",
                        verdict(per <= TARGET_INSTRUCTIONS) if puma else ""))
    ffi, lib = compile_c(files, robot.name, work / name / "cffi")
    cf_us, cf_res = time_cffi(robot, ffi, lib, T, Q0, max(1, args.reps // 2))
    same = all(a[0] == b and a[1] == c and np.array_equal(a[2], q)
               for a, b, c, q in zip(cf_res, st, it, Q, strict=True))
    rows.append(Row("  through cffi, per solve (Python loop, lists in)", f"{cf_us:.2f} µs",
                    f"toolbox C++ LM ≈ {ANCHOR_RTB_US:g} µs" if puma else "",
                    "", "same results" if same else "DIFFERENT results"))
    (work / name / "py").mkdir()
    py = import_python(files, robot.name, work / name / "py")
    t0 = time.perf_counter()
    bst, bq, bres, bit = py.ikine_num_batch(T, Q0)
    b_us = (time.perf_counter() - t0) / len(T) * 1e6
    bs = stats(robot, T, bst, bit, bres, bq)
    rows.append(Row(f"  numpy `ikine_num_batch`, per target (M = {len(T):,})", f"{b_us:.1f} µs",
                    "", "", f"{100 * bs['conv']:.2f}%, max error {bs['err']:.1e}"))
    summary = {"label": label, "conv": s["conv"], "median": s["median"], "p99": s["p99"],
               "max_res": s["max_res"], "err": s["err"], "us": us, "status": s["status"]}
    if s["above_tol"]:
        notes.append(f"{name}: {s['above_tol']} solves reported converged above tol")
    return rows, summary | {"robot": robot, "exe": exe, "gen": gen}


def jacobian_rows(info: dict, args, work: Path) -> list[Row]:
    robot, exe = info["robot"], info["exe"]
    name = robot.name
    puma = name == "puma560"
    lines = [line.split() for line in run([str(exe), "jtime", str(args.reps * 10)]
                                          ).stdout.splitlines()]
    per = {p: median_spread([float(v) for k, v in lines if int(k) == p])[0] for p in range(4)}
    out = run([str(exe), "jcheck"]).stdout.splitlines()
    q = np.array([float(x) for x in out[0].split()])
    J = np.array([float(x) for x in out[1].split()]).reshape(kjac.task_rows(robot), robot.n)
    err = float(np.abs(J - jacobian.fd_jacobians(robot, q[None])[0][0]).max())
    rows = [Row(f"{info['label']}: C `{name}_jacob0`, ns/call (C harness)", f"{per[0]:.0f} ns",
                "", f"< {TARGET_JACOB_NS:g} ns" if puma else "",
                verdict(per[0] < TARGET_JACOB_NS) if puma else ""),
            Row(f"  `{name}_fkine_jacob0` / `{name}_fkine` / `{name}_manipulability`, ns/call",
                f"{per[1]:.0f} / {per[2]:.0f} / {per[3]:.0f} ns")]
    if have_callgrind() and not args.no_callgrind:
        counts = []
        for fn in ("jacob0", "fkine_jacob0", "fkine"):
            tot = [callgrind_total([str(exe), "jcount", fn, str(c)], work / f"cg.{fn}.{c}")
                   for c in CG_CALLS]
            counts.append((tot[1] - tot[0]) / (CG_CALLS[1] - CG_CALLS[0]))
        rows.append(Row("  instructions/call jacob0 / fkine_jacob0 / fkine (callgrind, libm incl.)",
                        " / ".join(f"{c:,.0f}" for c in counts)))
    rows.append(Row("  harness jacob0 vs central differences of the numpy reference",
                    f"{err:.1e}"))
    return rows


def success_table(args, work: Path) -> list[str]:
    """10,000-target success rates for every model (C through cffi)."""
    lines = ["| model | targets | converged | iterations median / p99 | max residual | "
             f"max error (ref. FK) | µs/solve (cffi) | ≥ {100 * TARGET_SUCCESS_ALL:g}%, "
             "≤ 1e-10 |", "|---|--:|--:|--:|--:|--:|--:|---|"]
    for path in sorted((ROOT / "models").glob("*.yaml")):
        robot = kingen.load(path)
        files = kingen.generate(robot, ["c"])
        ffi, lib = compile_c(files, robot.name, work / "all" / robot.name)
        _, T, Q0 = ikine_num.random_targets(robot, args.targets, SEED)
        us, res = time_cffi(robot, ffi, lib, T, Q0, 1)
        st = np.array([r[0] for r in res])
        it = np.array([r[1] for r in res])
        Q = np.array([r[2] for r in res])
        resid = np.array([r[3] for r in res])
        s = stats(robot, T, st, it, resid, Q)
        lines.append(f"| {robot.name} | {len(T):,} | {100 * s['conv']:.2f}% | "
                     f"{s['median']:.0f} / {s['p99']:.0f} | {s['max_res']:.1e} | "
                     f"{s['err']:.1e} | {us:.1f} | "
                     f"{verdict(s['conv'] >= TARGET_SUCCESS_ALL and s['err'] <= TARGET_RESIDUAL)}"
                     " |")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", default=",".join(DEFAULT_MODELS),
                    help="comma-separated model names (default puma560,panda,baxter_left)")
    ap.add_argument("--targets", type=int, default=10_000, help="targets per model")
    ap.add_argument("--reps", type=int, default=5, help="timed passes of the C harness")
    ap.add_argument("--cc", default="gcc", help="C compiler for the harness (default gcc)")
    ap.add_argument("--markdown", action="store_true", help="print the tables as markdown")
    ap.add_argument("--no-callgrind", action="store_true", help="skip the instruction counts")
    ap.add_argument("--success-all", action="store_true",
                    help="also the success table for every model in models/ (C via cffi)")
    args = ap.parse_args(argv)
    started = time.perf_counter()
    names = [m.strip() for m in args.models.split(",") if m.strip()]
    rows: list[Row] = []
    notes: list[str] = []
    with tempfile.TemporaryDirectory(prefix="kingen-ikbench-") as tmp:
        work = Path(tmp)
        infos = []
        for name in names:
            r, info = model_rows(name, args, work, notes)
            rows += r
            infos.append(info)
        rows += jacobian_rows(infos[0], args, work)
        table_all = success_table(args, work) if args.success_all else []
    title = f"kingen {kingen.__version__} numerical-IK and Jacobian benchmark"
    notes = [
        f"machine: {machine()}; {cc_version(args.cc)}; Python {platform.python_version()}, "
        f"numpy {np.__version__}",
        f"{args.targets:,} targets per model: numpy reference FK of random q within the "
        f"limits, random starts within the limits (seed {SEED}); default options "
        "(tol 1e-12, 100 iterations per attempt, 50 restarts, lambda0 0.1); iterations are "
        "FK+Jacobian evaluations of all attempts; max error: converged solutions against "
        "their target, numpy reference FK",
        f"C harness: median of {args.reps} passes over all targets after a warm-up pass",
        "instructions: callgrind, libm included, differences of two runs (start-up cancels)",
        "anchor: roboticstoolbox-python's C++ Levenberg-Marquardt ≈ 96 µs per Puma solve from "
        "Python, reporting success at residuals around 1e-3 m (figures given in issue 5, not "
        "measured here)",
        "timings are wall-clock medians and move with machine load; instruction counts "
        "are the repeatable figure",
        *notes,
    ]
    print(f"### {title}\n" if args.markdown else f"{title}\n")
    print(fmt_table(rows, args.markdown))
    if table_all:
        print()
        print("\n".join(table_all))
    print()
    for n in notes:
        print(f"- {n}" if args.markdown else f"  {n}")
    print(f"\n{'- ' if args.markdown else '  '}benchmark ran in "
          f"{time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
