"""URDF import benchmark (issue 10, "Benchmark"): prints one table.

    python bench/urdf_bench.py

Rows:
- `kingen import` of the UR5 (models/ur5_robot.urdf, base_link → tool0) in-process:
  parse, convert and write the model text (median of 20, imports excluded);
- the same as a command (`kingen import …`, a fresh interpreter: Python start-up and the
  sympy import included), median of 3;
- `kingen ur5_robot.urdf --lang all` against `kingen ur5.yaml --lang all` (the model
  `kingen import` wrote), each a fresh interpreter, median of 3, measured in one run so
  that the ratio is meaningful on a shared machine.

Benchmarks print figures; they do not fail: the last column says PASS or MISS against
the targets of the issue (import under 0.2 s; from the URDF no slower than from YAML).
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from kingen.model.parse import load
from kingen.model.writers import urdf_yaml

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / "models" / "ur5_robot.urdf"
CHAIN = ["--base", "base_link", "--tip", "tool0"]


def _command(args: list[str], repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "kingen.cli", *args], check=True,
                       capture_output=True)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    times = []
    for _ in range(20):
        t = time.perf_counter()
        urdf_yaml(load(URDF, base="base_link", tip="tool0"))
        times.append(time.perf_counter() - t)
    convert = statistics.median(times)
    with tempfile.TemporaryDirectory() as tmp:
        model = Path(tmp) / "ur5.yaml"
        command = _command(["import", str(URDF), *CHAIN, "-o", str(model)])
        from_urdf = _command([str(URDF), *CHAIN, "--lang", "all", "--out", f"{tmp}/a"])
        from_yaml = _command([str(model), "--lang", "all", "--out", f"{tmp}/b"])
        same = all((Path(tmp) / "a" / f).read_bytes() == (Path(tmp) / "b" / f).read_bytes()
                   for f in ("ur5.h", "ur5.c", "ur5.py"))
    rows = [
        ("kingen import UR5, in-process", f"{convert * 1e3:.1f} ms", "< 200 ms",
         convert < 0.2),
        ("kingen import UR5, command", f"{command:.2f} s", "< 0.2 s", command < 0.2),
        ("kingen ur5_robot.urdf --lang all", f"{from_urdf:.2f} s", "", True),
        ("kingen ur5.yaml --lang all", f"{from_yaml:.2f} s", "", True),
        ("URDF / YAML", f"{from_urdf / from_yaml:.2f}x", "<= 1x (+ noise)",
         from_urdf / from_yaml <= 1.05),
        ("generated code identical", str(same), "True", same),
    ]
    print(f"{'measure':<36} {'figure':>12} {'target':>18}")
    for name, fig, target, ok in rows:
        print(f"{name:<36} {fig:>12} {target:>18}  {'PASS' if ok else 'MISS' if target else ''}")


if __name__ == "__main__":
    main()
