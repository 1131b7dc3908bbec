"""Batch C (`kingen --batch`) against the scalar C, and the compiled module (`--lang cext`)
against the pure-Python module: ns per configuration, and the ratio, in one run.

    python bench/batch_bench.py [MODEL ...] [--m 100000] [--repeat 15]

The C part generates the model's C and batch C afresh, builds the scalar file with the
repository's -O2 and the batch file with the vector flags (`harness.vector_flags()`),
and times, in one C program, a loop of scalar calls against one batch call over the same
M items (interleaved, best of --repeat; this machine is shared and noisy, so compare the
ratios). The Python part builds `<name>_cext` and times its batch functions against the
generated pure-Python module's at M items (best of --repeat // 3).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import kingen  # noqa: E402
from kingen.codegen import emit  # noqa: E402
from kingen.verify import harness, reference  # noqa: E402

HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "NAME_batch.h"
static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
static double best(double a, double b) { return a < b ? a : b; }
int main(int argc, char **argv)
{
    size_t m = (size_t)atol(argv[1]), i;
    int r, repeat = atoi(argv[2]);
    double *q = malloc(m * DOF * sizeof *q), *T = malloc(m * PS * sizeof *T);
    double *Ts = malloc(m * PS * sizeof *T), *J = malloc(m * JS * sizeof *J);
    double fs = 1e9, fb = 1e9, js = 1e9, jb = 1e9, is = 1e9, ib = 1e9, err = 0.0;
    srand(1);
    for (i = 0; i < m * DOF; ++i) q[i] = (2.0 * rand() / RAND_MAX - 1.0) * 3.14159;
    for (r = 0; r < repeat; ++r) {
        double t0 = now(), t1, t2, t3, t4;
        for (i = 0; i < m; ++i) NAME_fkine(q + DOF * i, Ts + PS * i);
        t1 = now();
        NAME_fkine_batch(m, q, T);
        t2 = now();
        for (i = 0; i < m; ++i) NAME_jacob0(q + DOF * i, J + JS * i);
        t3 = now();
        NAME_jacob0_batch(m, q, J);
        t4 = now();
        fs = best(fs, t1 - t0); fb = best(fb, t2 - t1);
        js = best(js, t3 - t2); jb = best(jb, t4 - t3);
    }
    for (i = 0; i < m * PS; ++i) err = fabs(T[i] - Ts[i]) > err ? fabs(T[i] - Ts[i]) : err;
    printf("fkine %.2f %.2f %.3g\n", 1e9 * fs / (double)m, 1e9 * fb / (double)m, err);
    printf("jacob0 %.2f %.2f\n", 1e9 * js / (double)m, 1e9 * jb / (double)m);
#ifdef NSOL
    {
        double *Q = malloc(m * NSOL * DOF * sizeof *Q);
        int *c = malloc(m * sizeof *c);
        for (r = 0; r < repeat; ++r) {
            double t0 = now(), t1, t2;
            for (i = 0; i < m; ++i)
                c[i] = NAME_ikine(Ts + PS * i, (double (*)[DOF])(Q + NSOL * DOF * i));
            t1 = now();
            NAME_ikine_batch(m, Ts, Q, c);
            t2 = now();
            is = best(is, t1 - t0); ib = best(ib, t2 - t1);
        }
        printf("ikine %.2f %.2f\n", 1e9 * is / (double)m, 1e9 * ib / (double)m);
    }
#endif
    return 0;
}
"""


def c_part(robot, files: dict[str, str], work: Path, m: int, repeat: int) -> list[tuple]:
    emit.write_files(files, work)
    name, macro = robot.name, robot.name.upper()
    ps = robot.pose_shape[0] * robot.pose_shape[1]
    js = (3 if robot.planar else 6) * robot.n
    sol = kingen.closed_form(robot)
    ik_ok = sol is not None and sol.target.startswith("T")  # the harness feeds poses
    defs = [f"-DDOF={macro}_DOF", f"-DPS={ps}", f"-DJS={js}"]
    defs += [f"-DNSOL={macro}_NSOL"] if ik_ok else []
    (work / "bench.c").write_text(HARNESS.replace("NAME", name), encoding="utf-8")
    cc = ["gcc", "-std=c99"]
    subprocess.run([*cc, "-O2", "-c", f"{name}.c", "-o", "s.o"], cwd=work, check=True)
    subprocess.run([*cc, *harness.vector_flags(), "-c", f"{name}_batch.c", "-o", "b.o"],
                   cwd=work, check=True)
    libs = [f"-l{lib}" for lib in harness.math_libraries()]
    subprocess.run([*cc, "-O2", *defs, "bench.c", "s.o", "b.o", "-o", "bench", *libs],
                   cwd=work, check=True)
    out = subprocess.run(["./bench", str(m), str(repeat)], cwd=work, check=True,
                         capture_output=True, text=True).stdout
    rows = []
    for line in out.splitlines():
        fname, scalar, batch, *err = line.split()
        rows.append((f"C {fname}", float(scalar), float(batch), err[0] if err else ""))
    return rows


def _best(fn, arg, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(arg)
        times.append(time.perf_counter() - t0)
    return min(times)


def python_part(robot, work: Path, m: int, repeat: int) -> list[tuple]:
    cext = harness.import_package(kingen.build_cext(robot, work / "build"))
    py = harness.import_python(kingen.generate(robot, ["python"]), robot.name, work / "py")
    rng = np.random.default_rng(1)
    Q = rng.uniform(-np.pi, np.pi, (m, robot.n))
    T = reference.fkine(robot, Q)
    rows = []
    for fname, arg in (("fkine_batch", Q), ("jacob0_batch", Q), ("ikine_batch", T)):
        if not hasattr(cext, fname):
            continue
        if fname == "ikine_batch" and kingen.closed_form(robot).target.startswith("p"):
            continue
        tp = _best(getattr(py, fname), arg, max(1, repeat // 3))
        tc = _best(getattr(cext, fname), arg, max(1, repeat // 3))
        err = np.nanmax(np.abs(getattr(cext, fname)(arg) - getattr(py, fname)(arg)))
        rows.append((f"Python {fname}", 1e9 * tp / m, 1e9 * tc / m, f"{err:.3g}"))
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("models", nargs="*", default=["puma560"])
    p.add_argument("--m", type=int, default=100_000, help="items per batch")
    p.add_argument("--repeat", type=int, default=15)
    args = p.parse_args(argv)
    print(f"flags of the batch C: {' '.join(harness.vector_flags())}; M = {args.m}")
    print(f"{'model':<12} {'function':<22} {'scalar ns':>10} {'batch ns':>10} {'ratio':>7}"
          "  max |diff|")
    for model in args.models:
        robot = kingen.load(model)
        with tempfile.TemporaryDirectory(prefix="kingen-batch-bench-") as tmp:
            work = Path(tmp)
            files = kingen.generate(robot, ["c"], batch=True)
            rows = c_part(robot, files, work / "c", args.m, args.repeat)
            rows += python_part(robot, work, args.m, args.repeat)
        for what, scalar, batch, err in rows:
            print(f"{robot.name:<12} {what:<22} {scalar:>10.1f} {batch:>10.1f} "
                  f"{scalar / batch:>6.2f}x  {err}")
    print("Python rows: the pure-Python module's numpy *_batch (scalar ns) against "
          "<name>_cext's (batch ns).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
