"""Hostile and broken model files (issue 6): injected text never reaches code, and a
fuzz test over mutated model files and ETS strings ends every case in a valid model or
the documented clean error."""

from __future__ import annotations

import io
import os
import random
import re
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
import sympy

import kingen
from kingen.cli import main
from kingen.codegen import emit
from kingen.model.errors import ModelError
from kingen.verify import reference

from helpers import ROOT

BASE = (ROOT / "models" / "planar2r.yaml").read_text()
HOSTILE = ['x"); system("echo pwned', "*/ #include <stdio.h> /*", "\n__import__('os')",
           "'''\nimport os\nos.system('echo pwned')\n'''", "\\\n#define DOF 0", "\x00\x1b[2J"]


@pytest.mark.parametrize("text", HOSTILE)
def test_hostile_names_are_refused(text, tmp_path):
    bad = BASE.replace("name: planar2r", f"name: {text!r}")
    path = tmp_path / "m.yaml"
    path.write_text(bad)
    out = tmp_path / "out"
    err = io.StringIO()
    with redirect_stderr(err), redirect_stdout(io.StringIO()):
        assert main([str(path), "--out", str(out)]) == 2
    assert "error:" in err.getvalue() and "Traceback" not in err.getvalue()
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("text", HOSTILE)
def test_hostile_free_text_only_reaches_comments(text, tmp_path):
    """description, manufacturer, units and source with comment terminators, newlines and
    code: the generated code is the same as without them, and importing it runs nothing."""
    quoted = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    quoted = quoted.replace("\x00", "\\0").replace("\x1b", "\\e")
    hostile = BASE
    for key in ("description", "source", "units"):
        hostile = re.sub(rf"^{key}: .*$", lambda _m, k=key: f'{k}: "{quoted}"', hostile,
                         flags=re.M)
    hostile += f'manufacturer: "{quoted}"\n'
    try:
        robot = kingen.load_text(hostile, "hostile.yaml")
    except ModelError as e:  # control characters are refused: also a safe outcome
        assert "control character" in str(e) or "not allowed" in str(e)
        return
    clean = kingen.load_text(BASE, "hostile.yaml")
    files = kingen.generate(robot, ["c", "python"])
    reference_files = kingen.generate(clean, ["c", "python"])
    for name, code in files.items():
        strip = (lambda s: s.split("*/", 1)[1]) if name.endswith((".c", ".h")) else \
            (lambda s: s.split('"""Kinematics', 1)[1])
        assert strip(code) == strip(reference_files[name]), name  # code identical
        if name.endswith((".c", ".h")):
            banner = code.split("*/", 1)[0]
            assert "*/" not in banner[2:]  # the comment is not closed early
            assert "#include <stdio.h>" not in code.split("*/", 1)[1]
    emit.write_files(files, tmp_path)
    # the module imports and computes as the clean one; nothing is executed
    probe = (f"import sys; sys.path.insert(0, {str(tmp_path)!r}); import planar2r as m; "
             "print(m.fkine([0.3, 0.4])[0][2])")
    run = subprocess.run([sys.executable, "-I", "-c", probe], capture_output=True, text=True,
                         check=True)
    assert "pwned" not in run.stdout + run.stderr
    want = reference.fkine(clean, np.array([[0.3, 0.4]]))[0][0, 2]
    assert abs(float(run.stdout.strip()) - want) < 1e-15
    # and the C compiles to the same function
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-c", str(tmp_path / "planar2r.c"),
                    "-o", str(tmp_path / "p.o")], check=True)


# ---------------------------------------------------------------- fuzzing

SEEDS = [(ROOT / "models" / f"{m}.yaml").read_text()
         for m in ("planar2r", "puma560", "cobra600", "leg", "baxter_left")]
ALPHABET = "qRTxyz()[]{}:,-+*/^.0123456789 \n\t#'\"&*!|>%@`~πdeg" + "abcLpi"


def mutate(text: str, rng: random.Random) -> str:
    """One to four random edits: delete, insert, replace, duplicate or swap spans."""
    chars = list(text)
    for _ in range(rng.randint(1, 4)):
        if not chars:
            chars = list("x")
        i = rng.randrange(len(chars))
        op = rng.randrange(6)
        if op == 0:
            del chars[i:i + rng.randint(1, 8)]
        elif op == 1:
            chars[i:i] = rng.choice(ALPHABET) * rng.randint(1, 3)
        elif op == 2:
            chars[i] = rng.choice(ALPHABET)
        elif op == 3:
            j = min(len(chars), i + rng.randint(1, 40))
            chars[i:i] = chars[i:j]
        elif op == 4:
            j = rng.randrange(len(chars))
            chars[i], chars[j] = chars[j], chars[i]
        else:  # a value replaced by something nasty
            chars[i:i] = rng.choice(["1e999", "nan", "-0", "1/0", "10^10^10", "q99", "((((",
                                     "'", "*a", "&a", "!!python/object", "\u2028", "9" * 40])
    return "".join(chars)


def test_fuzz_mutated_model_files():
    """≥ 10,000 mutated model files: each ends in a valid model or a ModelError that
    names the file (and a line when it has one) — no other exception, no hang."""
    rng = random.Random(20261213)
    outcomes = {"valid": 0, "error": 0}
    for k in range(10_000):
        text = mutate(rng.choice(SEEDS), rng)
        try:
            robot = kingen.load_text(text, "fuzz.yaml")
        except ModelError as e:
            message = str(e)
            assert message.startswith("fuzz.yaml"), message
            assert "\n" not in message.strip()
            outcomes["error"] += 1
            continue
        assert 1 <= robot.n <= 16, k
        outcomes["valid"] += 1
    assert outcomes["valid"] > 100 and outcomes["error"] > 1000, outcomes


def test_fuzz_ets_strings():
    """≥ 10,000 random and mutated ETS strings through the parser."""
    rng = random.Random(7)
    base = ["Rz(q1) Tx(a1) Rz(q2) Tx(a2)", "Tz(L1) Rz(q1) Ry(q2) Ty(L2) Tz(L3) Ry(q3)"]
    for _ in range(10_000):
        text = mutate(rng.choice(base), rng)
        try:
            kingen.parse_ets(text, resolve=lambda n, c: sympy.Symbol(n))
        except ModelError as e:
            assert "error:" in str(e) and "\n" not in str(e).strip()


def test_fuzz_through_the_cli_never_half_writes(tmp_path):
    """A sample of mutated files through the CLI: exit 0 with all files written, or exit 2
    with one error line and an output folder exactly as it was (a good earlier output is
    never replaced by a failed run)."""
    rng = random.Random(99)
    out = tmp_path / "out"
    assert main([str(ROOT / "models" / "planar2r.yaml"), "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    path = tmp_path / "m.yaml"
    for _ in range(150):
        text = mutate(SEEDS[0], rng)
        if "name: planar2r" not in text:
            continue
        path.write_text(text, encoding="utf-8", errors="surrogateescape")
        err, std = io.StringIO(), io.StringIO()
        with redirect_stderr(err), redirect_stdout(std):
            status = main([str(path), "--out", str(out), "--lang", "python"])
        assert status in (0, 2), err.getvalue()
        assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporaries
        if status == 2:
            assert err.getvalue().count("\n") == 1 and "Traceback" not in err.getvalue()
            assert {p.name: p.read_bytes() for p in out.iterdir()} == before
        else:
            before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert os.listdir(out)

