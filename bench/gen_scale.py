"""Generation-time scaling benchmark (issue 13, item 1): prints one table.

    python bench/gen_scale.py                      # synthetic 2..16 joints + shipped models
    python bench/gen_scale.py --joints 2 4 6 --no-models --no-check

Each row is one model generated in a fresh interpreter (`kingen MODEL --lang all --real
both --out TMP`: FK, Jacobians, closed-form IK where a class applies, numerical IK; C
double and float, and Python), and again with `--check` (which also compiles, imports
and compares everything against the numpy reference). The figure is the child's CPU
time (user + system, from ``resource.getrusage(RUSAGE_CHILDREN)``), so other load on the
machine changes it less than wall time; the C compilers `--check` runs are children of
the child and are counted too.

The synthetic chains are revolute, with axes z, y, x in turn and alternating Tx/Tz links
(``Rz(q1) Tx(0.3) Ry(q2) Tz(0.25) Rx(q3) Tx(0.3) …``), written as ETS models into a
temporary folder. The growth exponent is the least-squares slope of log(CPU) against
log(joints) over the synthetic chains from 6 joints on (below that, start-up dominates).

Measured on 2026-12-18 on the shared 2-core machine (load 5-10, so CPU figures are
inflated and noisy; compare within one run): `--lang all --real both` of chain14 took
28.8 and 30.3 s on main and 8.1 and 7.3 s with the DAG-walking lowering, alternating in
one session (3.5-4.1x); puma560 7.5 s -> 6.5 s. Full table after: startup 1.74 s,
chain2 2.31, chain6 4.52, chain10 5.70, chain12 6.67, chain16 9.15 s (k = 0.77 over
N >= 6; before 49.2 s at 16 joints, k = 2.51); --check of puma560 20.0 s. On 2026-12-24
(load 3-5, `--lang all --real both`): puma560 3.5-3.8 s, chain16 4.4-4.5 s, --check of
puma560 10.8-11.0 s and ur5 10.5-11.2 s (docs/benchmarks.md, "Generation time"). Later
that day, main and the `gen` branch alternating (load 2.4-3.1, best of 3): puma560 4.67
-> 3.50 s, ur5 3.35 -> 3.01, iiwa14 4.96 -> 3.92, panda 7.52 -> 5.96, wristfirst_mdh
14.99 -> 10.50, chain16 5.43 -> 4.74; --check puma560 13.26 -> 11.88, ur5 13.68 -> 12.54.

Benchmarks print figures; they do not fail: the last columns say PASS or MISS against
the targets of the issue (≤ 3 s CPU for `--lang all` up to 16 joints, ≤ 10 s for
`--check` of a 6-joint arm, growth no faster than N²).
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GEN_TARGET = 3.0     # s CPU, --lang all, any model with at most 16 joints
CHECK_TARGET = 10.0  # s CPU, --check of a 6-joint arm


def synthetic_ets(n: int) -> str:
    """The issue's synthetic chain: revolute joints about z, y, x in turn, Tx/Tz links."""
    parts = []
    for j in range(n):
        parts.append(f"R{'zyx'[j % 3]}(q{j + 1})")
        parts.append("Tx(0.3)" if j % 2 == 0 else "Tz(0.25)")
    return " ".join(parts)


# the wrist-first arm of tests/test_ikine_inverted.py (modified DH, axes 1-3 meet 0.3
# above the base frame, offsets, flips, a base and a tool): the slowest 6R derivation
WRIST_FIRST_MDH = (ROOT / "tests" / "data" / "wristfirst_mdh.yaml").read_text(encoding="utf-8")


def write_synthetic(folder: Path, n: int) -> Path:
    path = folder / f"chain{n}.yaml"
    path.write_text(f"kingen: 1\nname: chain{n}\ndescription: synthetic zyx chain, {n} joints\n"
                    f"units: m\nets: \"{synthetic_ets(n)}\"\n")
    return path


def child_cpu(args: list[str], cwd: Path) -> tuple[float, int]:
    """CPU seconds (user + system) of one fresh `kingen` process and its children."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run([sys.executable, "-m", "kingen.cli", *args], cwd=cwd, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        print(f"  ({' '.join(args[:1])}: exit {proc.returncode}: "
              f"{proc.stderr.strip().splitlines()[-1:]})", file=sys.stderr)
    return cpu, proc.returncode


def joints_of(path: Path) -> int:
    sys.path.insert(0, str(ROOT))
    from kingen.model.parse import load
    return load(str(path)).n


def fit_exponent(points: list[tuple[int, float]]) -> float:
    """Least-squares slope of log(cpu) over log(n)."""
    xs = [math.log(n) for n, _ in points]
    ys = [math.log(c) for _, c in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    return (sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True))
            / sum((x - mx) ** 2 for x in xs))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--joints", type=int, nargs="*", default=list(range(2, 17, 2)))
    ap.add_argument("--no-models", action="store_true", help="skip the shipped models")
    ap.add_argument("--no-check", action="store_true", help="skip the --check column")
    ap.add_argument("--models", nargs="*", default=None,
                    help="shipped models to run (default: every models/*.yaml)")
    args = ap.parse_args()
    # the startup alone: import kingen and build the CLI parser
    startup, _ = child_cpu(["--version"], ROOT)
    rows: list[tuple[str, int, float, float | None]] = []
    synth: list[tuple[int, float]] = []
    with tempfile.TemporaryDirectory(prefix="kg-genscale-") as tmp:
        folder = Path(tmp)
        models = [(f"chain{n}", write_synthetic(folder, n)) for n in args.joints]
        if not args.no_models:
            names = args.models if args.models is not None else sorted(
                p.stem for p in (ROOT / "models").glob("*.yaml"))
            models += [(name, ROOT / "models" / f"{name}.yaml") for name in names]
            wrist_first = folder / "wristfirst_mdh.yaml"
            wrist_first.write_text(WRIST_FIRST_MDH)
            models.append(("wristfirst_mdh", wrist_first))
        for name, path in models:
            n = joints_of(path)
            out = folder / "out" / name
            gen, rc = child_cpu([str(path), "--lang", "all", "--real", "both",
                                 "--out", str(out)], folder)
            chk = None
            if not args.no_check:
                chk, rc2 = child_cpu([str(path), "--lang", "all", "--real", "both",
                                      "--check", "--out", str(out) + "-check"], folder)
                rc = rc or rc2
            rows.append((name + ("" if rc == 0 else " (failed)"), n, gen, chk))
            if name.startswith("chain"):
                synth.append((n, gen))
            print(f"  {name}: {gen:.2f} s" + ("" if chk is None else f", check {chk:.2f} s"),
                  file=sys.stderr, flush=True)
    print(f"startup (kingen --version): {startup:.2f} s CPU")
    print(f"{'model':24} {'joints':>6} {'--lang all':>11} {'--check':>9}  targets")
    for name, n, gen, chk in rows:
        verdict = []
        if n <= 16:
            verdict.append("gen " + ("PASS" if gen <= GEN_TARGET else "MISS"))
        if chk is not None and n == 6:
            verdict.append("check " + ("PASS" if chk <= CHECK_TARGET else "MISS"))
        c = "" if chk is None else f"{chk:8.2f}s"
        print(f"{name:24} {n:6d} {gen:10.2f}s {c:>9}  {', '.join(verdict)}")
    fit = [(n, c) for n, c in synth if n >= 6]
    if len(fit) >= 2:
        k = fit_exponent(fit)
        print(f"growth exponent (CPU ~ N^k over synthetic chains, N >= 6): k = {k:.2f} "
              f"({'PASS' if k <= 2.0 else 'MISS'}: target k <= 2)")


if __name__ == "__main__":
    main()
