"""DH factorisation benchmark (issue 3, "Speed"): prints one table.

    python bench/factor_bench.py              # Puma ETS, and 10,000 random ETS strings
    python bench/factor_bench.py --count 2000 --workers 2

Rows:
- the Puma ETS of kinematics-reference.md factorised in a fresh interpreter (cold sympy
  and kingen caches; imports excluded and reported separately), and warm in-process
  (median of 20; the factoriser's own caches are cleared before each run);
- the random ETS strings of tests/test_factor.py (the same generator and seeds: 1–8
  joints, random axes, revolute and prismatic, constants of every kind), each factorised
  in the standard and the modified convention (each call includes `factor`'s own
  numerical self-check); totals and per-string figures, and how many needed an oblique
  common normal or numeric angles. The parse of the ETS strings is not timed.

Benchmarks print figures; they do not fail: the last column says PASS or MISS against
the target of the issue (Puma under 0.5 s).
"""

from __future__ import annotations

import argparse
import importlib.util
import random
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PUMA = "Tz(L1) Rz(q1) Ry(q2) Ty(L2) Tz(L3) Ry(q3) Tx(L4) Ty(L5) Tz(L6) Rz(q4) Ry(q5) Rz(q6)"

COLD = f"""
import time
t0 = time.perf_counter()
import sympy as sp
from kingen.verify.factor import factor
from kingen.model.parse import parse_ets
e = parse_ets({PUMA!r}, resolve=lambda n, c: sp.Symbol(n, real=True))
t1 = time.perf_counter()
f = factor(e)
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def _tests_module():
    """tests/test_factor.py, for its random-ETS generator (one generator for both)."""
    spec = importlib.util.spec_from_file_location("test_factor",
                                                  ROOT / "tests" / "test_factor.py")
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _chunk(seeds: range) -> tuple[int, float, float, int, int]:
    """Factor the random ETS of each seed in both conventions: (count, standard s,
    modified s, oblique, numeric)."""
    from kingen.verify.factor import factor

    T = _tests_module()
    ets = [T.ets(*T.random_ets(random.Random(s))) for s in seeds]
    std = mod = 0.0
    oblique = numeric = 0
    for e in ets:
        t0 = time.perf_counter()
        f = factor(e, "standard")
        t1 = time.perf_counter()
        factor(e, "modified")
        t2 = time.perf_counter()
        std += t1 - t0
        mod += t2 - t1
        oblique += any("oblique" in n for n in f.notes)
        numeric += any("numerically" in n for n in f.notes)
    return len(ets), std, mod, oblique, numeric


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--count", type=int, default=10000, help="random ETS strings (10000)")
    p.add_argument("--workers", type=int, default=1, help="processes (1: a single core)")
    args = p.parse_args(argv)

    out = subprocess.run([sys.executable, "-c", COLD], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    imports, cold = (float(x) for x in out.stdout.split())

    from kingen.kinematics import factor as F

    e = _tests_module().ets(PUMA)
    warm = []
    for _ in range(20):
        F._CORE_CACHE.clear()
        t0 = time.perf_counter()
        F.factor(e)
        warm.append(time.perf_counter() - t0)

    chunks = [range(i, min(i + 500, args.count)) for i in range(0, args.count, 500)]
    t0 = time.perf_counter()
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as ex:
            parts = list(ex.map(_chunk, chunks))
    else:
        parts = [_chunk(c) for c in chunks]
    wall = time.perf_counter() - t0
    n = sum(x[0] for x in parts)
    std, mod = sum(x[1] for x in parts), sum(x[2] for x in parts)
    oblique, numeric = sum(x[3] for x in parts), sum(x[4] for x in parts)

    rows = [
        ("Puma ETS, cold interpreter", f"{cold * 1e3:.1f} ms",
         "PASS" if cold < 0.5 else "MISS"),
        ("  (imports of sympy and kingen)", f"{imports * 1e3:.0f} ms", ""),
        ("Puma ETS, warm (median of 20)", f"{statistics.median(warm) * 1e3:.2f} ms",
         "PASS" if statistics.median(warm) < 0.5 else "MISS"),
        (f"{n} random ETS, standard", f"{std:.1f} s ({std / n * 1e3:.2f} ms each)", ""),
        (f"{n} random ETS, modified", f"{mod:.1f} s ({mod / n * 1e3:.2f} ms each)", ""),
        (f"  wall time on {args.workers} worker(s)", f"{wall:.1f} s", ""),
        ("  with an oblique common normal", str(oblique), ""),
        ("  with numerically computed angles", str(numeric), ""),
    ]
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    for a, b, c in rows:
        print(f"{a.ljust(w0)}  {b.ljust(w1)}  {c}".rstrip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
