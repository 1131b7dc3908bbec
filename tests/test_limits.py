"""Bounded work (issue 14, item 2): every model within the documented input limits either
finishes or stops at the CPU-time limit with one clear error (exit status 4), nothing
written, never a hang. The 16-joint shape grid runs with a small --time-limit; a wall
clock timeout on each run fails the test if the limit does not stop it."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kingen import api, cli
from kingen.model.errors import LimitError

LIMIT = 4.0  # CPU seconds given to each run of the grid
HANG = 120.0  # wall seconds after which a run counts as a hang (a shared 2-core machine)


def _dh(convention: str, links: list[str]) -> str:
    return (f"kingen: 1\nname: shape\ndh:\n  convention: {convention}\n  links:\n"
            + "".join(f"    - {{{lk}}}\n" for lk in links))


def _shapes() -> dict[str, str]:
    rng = random.Random(14)
    axes = ["Rz", "Ry", "Rx"]
    out = {
        "ets 16R": "kingen: 1\nname: shape\nets: \"" + " ".join(
            f"Tz(0.1) {axes[j % 3]}(q{j + 1}) Tx(0.2)" for j in range(16)) + "\"\n",
        "ets 12R 4P": "kingen: 1\nname: shape\nets: \"" + " ".join(
            f"Tz(0.1) {('T' if j % 4 == 1 else 'R') + 'zyx'[j % 3]}(q{j + 1}) Tx(0.2)"
            for j in range(16)) + "\"\n",
        "modified DH, long constants": _dh("modified", [
            f"theta: q{j + 1}, d: 0.1234567891234*pi/7 + 1/3, a: 0.2345678912345*pi/11 + 1/7,"
            f" alpha: {['pi/2', '-pi/2', '0'][j % 3]}" for j in range(16)]),
        "standard DH, 4 prismatic, decimal twists": _dh("standard", [
            (f"type: P, theta: 0.3, d: q{j + 1}, a: 0.1" if j % 4 == 1 else
             f"theta: q{j + 1}, d: 0.05, a: 0.2") + f", alpha: {rng.uniform(-3, 3):.4f}"
            for j in range(16)]),
    }
    parts = []
    for j in range(16):
        parts += [f"{rng.choice(['Tx', 'Ty', 'Tz', 'Rx', 'Ry', 'Rz'])}({rng.uniform(-1, 1):.3f})"
                  for _ in range(31)]
        parts.append(f"{axes[j % 3]}(q{j + 1})")
    out["ets 16R + 496 constant transforms (512)"] = ("kingen: 1\nname: shape\nets: \""
                                                     + " ".join(parts) + "\"\n")
    return out


SHAPES = _shapes()


@pytest.mark.parametrize("shape", list(SHAPES), ids=list(SHAPES))
def test_16_joint_shapes_finish_or_stop_at_the_limit(tmp_path, shape):
    model = tmp_path / "shape.yaml"
    model.write_text(SHAPES[shape])
    out = tmp_path / "out"
    start = time.perf_counter()
    try:
        run = subprocess.run([sys.executable, "-m", "kingen.cli", str(model), "--lang", "all",
                              "--time-limit", str(LIMIT), "--out", str(out)],
                             capture_output=True, text=True, timeout=HANG)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{shape}: no answer after {HANG:g} s with --time-limit {LIMIT:g}")
    wall = time.perf_counter() - start
    if run.returncode == 0:
        assert sorted(p.name for p in out.iterdir()) == ["shape.c", "shape.h", "shape.py"]
    else:
        assert run.returncode == 4, run.stderr
        lines = [ln for ln in run.stderr.splitlines() if "note:" not in ln]
        assert lines == [f"kingen: {model}: error: generating shape used more than its "
                         f"CPU-time limit of {LIMIT:g} s: expected a smaller model (fewer "
                         "joints or constant transforms) or a larger --time-limit"]
        assert not out.exists()
    print(f"{shape}: exit {run.returncode} after {wall:.1f} s wall")


def test_the_limit_interrupts_pure_python_work_and_restores_the_handler():
    before = signal.getsignal(signal.SIGPROF)
    start = time.process_time()
    with pytest.raises(LimitError, match=r"spinning used more than its CPU-time limit of "
                                         r"0\.3 s"), api.time_limit(0.3, "spinning", "m.yaml"):
        while True:
            sum(range(1000))
    assert 0.25 <= time.process_time() - start < 5
    assert signal.getsignal(signal.SIGPROF) == before
    assert signal.getitimer(signal.ITIMER_PROF) == (0.0, 0.0)
    with api.time_limit(0, "no limit"):  # 0: unlimited, and nothing armed
        assert signal.getitimer(signal.ITIMER_PROF) == (0.0, 0.0)


def test_a_negative_limit_is_a_usage_error(tmp_path, capsys):
    model = Path(tmp_path / "m.yaml")
    model.write_text(SHAPES["ets 16R"])
    assert cli.main([str(model), "--time-limit", "-1", "--out", str(tmp_path / "o")]) == 2
    assert "--time-limit must be 0 (no limit) or a number of seconds" in capsys.readouterr().err
