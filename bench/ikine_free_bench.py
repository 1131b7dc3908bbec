"""Free-joint class benchmark (issue 11 item 4): instructions and ns per call of
`<name>_ikine_free` and `<name>_ikine_nearest`, and derivation + emission CPU time.

    python bench/ikine_free_bench.py                         # models/iiwa14.yaml
    python bench/ikine_free_bench.py --model models/X.yaml
    python bench/ikine_free_bench.py --model models/gantry_ur5.yaml  # two free joints

Two free joints (8-joint arms): `_ikine_free(T, qfree[2], q)` only (no `_ikine_nearest` is
emitted for them).

Inputs: 4,096 reachable targets, fkine (kingen's numpy reference) of joint vectors
uniform within the joint limits by 0.2 rad; `_ikine_free` is called at qfree = the joint
vector's own free joint, `_ikine_nearest` from q_prev = the joint vector plus ±1e-3 rad
of uniform noise (as from the previous step of a control loop).

- instructions per call: `valgrind --tool=callgrind` (libm included), the harness run
  twice with different call counts, the difference in total instructions over the
  difference in calls (start-up and loading cancel);
- ns per call: the same harness (-O2, the generated C a separate translation unit),
  median of 7 passes over the targets;
- `_ikine_nearest`: also the mean number of `_ikine_free` calls it makes (counted by a
  second build in which `_ikine_free` is renamed and wrapped by a counter: `build`);
- derivation + emission: `kingen.generate(robot, ["c", "python"])` CPU time in a fresh
  interpreter (`import kingen` and `kingen.load` excluded), and of it `kingen.solve_ik`.

Before timing, every valid row of `_ikine_free` must reproduce its target to 1e-10 through
`kingen.verify.reference.fkine`, and `_ikine_nearest` too; otherwise the benchmark aborts.
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import kingen
from kingen.verify import reference

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "NAME.h"

#ifdef NO_NEAREST /* two free joints: no _ikine_nearest; its mode is never run */
#define NAME_ikine_nearest(T, P, Q) ((void)(T), (void)(P), (Q)[0] = 0.0)
#endif

static double T[NT][16], QP[NT][DOF], QF[NT]NFREE;
volatile double sink;

int main(int argc, char **argv)
{
    FILE *f = fopen(argv[1], "rb");
    const int nearest = strcmp(argv[2], "nearest") == 0;
    const int timing = strcmp(argv[3], "time") == 0;
    long n = atol(argv[4]), i;
    double q[MACRO_NSOL][DOF], q1[DOF];
    if (!f || fread(T, sizeof T, 1, f) != 1 || fread(QP, sizeof QP, 1, f) != 1 ||
        fread(QF, sizeof QF, 1, f) != 1) {
        return 2;
    }
    fclose(f);
    if (argc > 5) { /* check mode: print the results */
        for (i = 0; i < NT; ++i) {
            int j, k;
            if (nearest) {
                NAME_ikine_nearest(T[i], QP[i], q1);
                for (j = 0; j < DOF; ++j) printf("%.17g ", q1[j]);
            } else {
                NAME_ikine_free(T[i], QF[i], q);
                for (k = 0; k < MACRO_NSOL; ++k)
                    for (j = 0; j < DOF; ++j) printf("%.17g ", q[k][j]);
            }
            printf("\n");
        }
        return 0;
    }
    if (timing) {
        int pass;
        for (pass = 0; pass < 7; ++pass) {
            struct timespec a, b;
            clock_gettime(CLOCK_MONOTONIC, &a);
            for (i = 0; i < n; ++i) {
                if (nearest) {
                    NAME_ikine_nearest(T[i % NT], QP[i % NT], q1);
                    sink = q1[0];
                } else {
                    NAME_ikine_free(T[i % NT], QF[i % NT], q);
                    sink = q[0][0];
                }
            }
            clock_gettime(CLOCK_MONOTONIC, &b);
            printf("%.3f\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / n);
        }
        return 0;
    }
    for (i = 0; i < n; ++i) {
        if (nearest) {
            NAME_ikine_nearest(T[i % NT], QP[i % NT], q1);
            sink = q1[0];
        } else {
            NAME_ikine_free(T[i % NT], QF[i % NT], q);
            sink = q[0][0];
        }
    }
    return 0;
}
"""

NT = 4096


def run(cmd: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=True, capture_output=True, text=True)


def build(robot, work: Path, count_free: bool = False) -> Path:
    """The harness and the generated double C (`count_free`: `_ikine_free` renamed and
    wrapped by a counter, to count the calls `_ikine_nearest` makes)."""
    files = kingen.generate(robot, ["c"])
    name = robot.name
    for fname, text in files.items():
        if count_free and fname.endswith(".c"):
            text = text.replace(f"int {name}_ikine_free(", f"int {name}_ikine_free_raw(", 1)
            text += (f"\nlong kg_free_calls;\nint {name}_ikine_free(const double T[16], double "
                     f"qfree, double q[{name.upper()}_NSOL][{name.upper()}_DOF])\n{{\n"
                     f"    ++kg_free_calls;\n    return {name}_ikine_free_raw(T, qfree, q);\n}}\n")
            text = text.replace(f"int {name}_ikine_free(const double T[16]",
                                f"int {name}_ikine_free_raw(const double T[16], double qfree, "
                                f"double q[{name.upper()}_NSOL][{name.upper()}_DOF]);\n"
                                f"int {name}_ikine_free(const double T[16]", 1)
        (work / fname).write_text(text)
    two = len(kingen.closed_form(robot).free) == 2
    src = (HARNESS.replace("NFREE", "[2]" if two else "").replace("NAME", name)
           .replace("MACRO", name.upper())
           .replace("NT]", f"{NT}]").replace("DOF", f"{name.upper()}_DOF")
           .replace("% NT", f"% {NT}").replace("i < NT", f"i < {NT}"))
    if count_free:
        src = src.replace("    return 0;\n}\n", "    fprintf(stderr, \"%ld\\n\", "
                          "kg_free_calls);\n    return 0;\n}\n")
        src = src.replace("volatile double sink;", "volatile double sink;\nextern long "
                          "kg_free_calls;")
    (work / "harness.c").write_text(src)
    exe = work / ("harness_count" if count_free else "harness")
    run(["gcc", "-std=c99", "-O2", "-D_POSIX_C_SOURCE=199309L", "-I", str(work),
         *(["-DNO_NEAREST"] if two else []),
         str(work / "harness.c"), str(work / f"{name}.c"), "-o", str(exe), "-lm"])
    return exe


def instructions(exe: Path, data: Path, mode: str, calls: tuple[int, int]) -> float | None:
    if not shutil.which("valgrind"):
        return None
    totals = []
    for n in calls:
        out = exe.parent / f"cg.{mode}.{n}.out"
        run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe),
             str(data), mode, "count", str(n)])
        m = re.search(r"^(?:totals|summary): (\d+)", out.read_text(), re.M)
        totals.append(int(m.group(1)))
    return (totals[1] - totals[0]) / (calls[1] - calls[0])


def derivation_time(model: str) -> tuple[float, float]:
    """(generate, of it solve_ik) CPU seconds in a fresh interpreter."""
    code = (f"import time, kingen\nr = kingen.load({model!r})\nt = time.process_time()\n"
            "kingen.solve_ik(r)\nd = time.process_time() - t\n"
            "kingen.generate(r, ['c', 'python'])\nprint(time.process_time() - t, d)\n")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout.split()
    return float(out[0]), float(out[1])


def measure(model: str, quick: bool = False, generation: bool = True) -> dict:
    """Validate, then count and time `_ikine_free` and `_ikine_nearest` of one free-joint
    model (`quick`: a tenth of the calls); `generation`: also the derivation CPU time.
    Returns the figures `main` prints (and bench/ikine_bench.py --classes tabulates)."""
    robot = kingen.load(model)
    sol = kingen.solve_ik(robot)
    if sol.free is None:
        raise SystemExit(f"{robot.name}: not a free-joint class ({sol.cls})")
    two = len(sol.free) == 2
    k = list(sol.free) if two else sol.free[0]
    lim = np.array(robot.joint_limits(), float)
    rng = np.random.default_rng(1)
    Q = rng.uniform(lim[:, 0] + 0.2, lim[:, 1] - 0.2, (NT, robot.n))
    T = reference.fkine(robot, Q)
    P = Q + rng.uniform(-1e-3, 1e-3, Q.shape)
    scale = 10 if quick else 1
    with tempfile.TemporaryDirectory(prefix="kingen-free-bench-") as tmp:
        work = Path(tmp)
        data = work / "targets.bin"
        data.write_bytes(T.reshape(NT, 16).tobytes() + P.tobytes() + Q[:, k].copy().tobytes())
        exe = build(robot, work)
        # validation: every valid row reproduces its target
        S = np.array(run([str(exe), str(data), "free", "count", "0", "check"]).stdout.split(),
                     float).reshape(NT, sol.nsol, robot.n)
        ok = ~np.isnan(S).any(axis=2)
        err = np.abs(reference.fkine(robot, S[ok]) - np.repeat(T, sol.nsol, axis=0)[ok.ravel()])
        assert err.max() <= 1e-10, err.max()
        good = np.zeros(0, bool)
        if not two:
            N = np.array(run([str(exe), str(data), "nearest", "count", "0", "check"])
                         .stdout.split(), float).reshape(NT, robot.n)
            good = ~np.isnan(N).any(axis=1)
            assert good.mean() > 0.99 and \
                np.abs(reference.fkine(robot, N[good]) - T[good]).max() <= 1e-10
        rows = []
        modes = (("free", (20_000, 60_000)),) + ((("nearest", (1_000, 3_000)),) if not two
                                                 else ())
        for mode, calls in modes:
            calls = (calls[0] // scale, calls[1] // scale)
            ins = instructions(exe, data, mode, calls)
            ns = statistics.median(float(x) for x in run(
                [str(exe), str(data), mode, "time", str(calls[1])]).stdout.split())
            rows.append((mode, ins, ns))
        per = None
        if not two:
            cexe = build(robot, work, count_free=True)
            r = subprocess.run([str(cexe), str(data), "nearest", "count", str(NT)], check=True,
                               capture_output=True, text=True)
            per = int(r.stderr.split()[-1]) / NT
    gen, der = derivation_time(model) if generation else (float("nan"), float("nan"))
    return {"robot": robot, "sol": sol, "valid": int(ok.sum()), "found": int(good.sum()),
            "max_residual": float(err.max()), "rows": rows, "free_calls": per,
            "gen": gen, "derive": der}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", default=str(ROOT / "models" / "iiwa14.yaml"))
    ap.add_argument("--quick", action="store_true", help="a tenth of the calls")
    args = ap.parse_args()
    m = measure(args.model, args.quick)
    robot, sol, gen = m["robot"], m["sol"], m["gen"]
    print(f"{robot.name}: {sol.cls}, {sol.nsol} solutions; {NT} targets, valid rows "
          f"{m['valid']} ({m['valid'] / NT:.2f} per target), nearest found {m['found']}")
    for mode, ins, ns in m["rows"]:
        fname = f"{robot.name}_ikine_{mode}"
        shown = f"{ins:,.0f} instructions" if ins is not None else "valgrind missing"
        print(f"  {fname:28s} {shown:>24s}  {ns:10.1f} ns/call")
    if m["free_calls"] is not None:
        print(f"  {robot.name}_ikine_nearest calls _ikine_free {m['free_calls']:.2f} times per "
              f"call (bound {kingen.codegen.lower.ikine_free.max_calls()})")
    print(f"  derivation + emission (C and Python): {gen:.2f} s CPU, of it the derivation "
          f"{m['derive']:.2f} s (target 3 s: {'PASS' if gen <= 3 else 'MISS'})")


if __name__ == "__main__":
    main()
