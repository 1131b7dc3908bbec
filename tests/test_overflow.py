"""Finite constants whose value, or whose product in the chain, overflows (issue 14.1).

Every number of a model is finite with |x| <= 1e6 (kingen.model.bounds); a constant the
derivation folds must be finite in each target precision (kingen.codegen.emit); and no
printer ever spells `inf`. Each refusal is one located error, exit status 2, nothing
written. The fuzzer at the end mutates the constants of shipped models with extreme
values: each outcome is a located ModelError or code that compiles and imports.
"""

from __future__ import annotations

import importlib.util
import math
import random
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from test_bad_input import ERROR_LINE, HEAD, position

from kingen.cli import main
from kingen.codegen import backends, emit, ir
from kingen.codegen.lower import fkine_function
from kingen.codegen.printers import (
    CFloatPrinter,
    CPrinter,
    NumPyBatchPrinter,
    PythonPrinter,
    float32_literal,
    float_literal,
)
from kingen.model.bounds import MAX_MAGNITUDE, finite_in
from kingen.model.errors import CodegenError, ModelError
from kingen.model.parse import load_text

from helpers import ROOT

PUMA = (ROOT / "models" / "puma560.yaml").read_text(encoding="utf-8")
RANGE = "is out of range: expected a magnitude of at most 1e6"


def dh(*links: str) -> str:
    return HEAD + "dh:\n  convention: standard\n  links:\n" + "".join(
        f"    - {lk}\n" for lk in links)


# (id, model text, the offending text (last occurrence: line and column), message,
#  extra command-line arguments). The first four are the cases of the issue.
CASES = [
    ("ets-1e308-twice", HEAD + "ets: Rz(q1) Tx(1e308) Tx(1e308)\n", "1e308) Tx",
     "Tx(1e308): value 1e+308 " + RANGE, ["--lang", "c"]),
    ("parameter-1e308-used-three-times",
     HEAD + "parameters: {L: 1e308}\nets: Rz(q1) Tx(L) Tx(L) Tx(L)\n", "1e308}",
     "parameter L: value 1e+308 " + RANGE, []),
    ("dh-two-links-1e308", dh("{d: 1e308, a: 1e308}", "{d: 1e308, a: 1e308}"),
     "1e308, a: 1e308}\n    - {", "dh.links[0].d: value 1e+308 " + RANGE, ["--lang", "c"]),
    ("float-1e300", HEAD + "ets: Rz(q1) Tx(1e300) Ty(1e-50)\n", "1e300",
     "Tx(1e300): value 1e+300 " + RANGE, ["--lang", "c", "--real", "float", "--check"]),
    ("puma-d4-1e200", PUMA.replace("d: 0.4318,", "d: 1e200,"), "1e200",
     "dh.links[3].d: value 1e+200 " + RANGE, ["--check"]),
    ("qlim-1e308", HEAD + "ets: Rz(q1)\nqlim: [[-1e308, 1e308]]\n", "-1e308",
     "qlim[0]: value -1e+308 " + RANGE, ["--check"]),
    # every other place a number is given
    ("folded-product", HEAD + "ets: Rz(q1) Tx(1e3*1e3 + 1)\n", "1e3*",
     "Tx(1e3*1e3 + 1): value 1e+06 " + RANGE, []),
    ("substituted-product", HEAD + "parameters: {L: 1e4}\nets: Rz(q1) Tx(L*L)\n", "L*L",
     "Tx(L*L): the value with its parameters substituted 1e+08 " + RANGE, []),
    ("substituted-in-dh", HEAD + "parameters: {L: 1e4}\n" + dh("{a: L*L}")[len(HEAD):],
     "L*L", "dh.links[0].a: the value with its parameters substituted 1e+08 " + RANGE, []),
    ("angle", HEAD + "ets: Rz(q1) Rx(2e6)\n", "2e6", "Rx(2e6): value 2e+06 " + RANGE, []),
    ("angle-in-degrees", HEAD + "ets: Rz(q1) Rx(1e8deg)\n", "1e8deg",
     "value 1.74533e+06 " + RANGE, []),
    ("dh-offset", dh("{a: 1, offset: -3e6}"), "-3e6", "dh.links[0].offset: value -3e+06 "
     + RANGE, []),
    ("dh-prismatic-theta", dh("{theta: 1e7, type: P}"), "1e7", "dh.links[0].theta", []),
    ("dh-link-qlim", dh("{a: 1, qlim: [-1, 1e7]}"), "1e7", "dh.links[0].qlim", []),
    ("tool-t", HEAD + "ets: Rz(q1)\ntool: {t: [0, 0, 1e7]}\n", "1e7", "tool.t: value 1e+07",
     []),
    ("base-rpy", HEAD + "ets: Rz(q1)\nbase: {rpy: [0, -1e9, 0]}\n", "-1e9", "base.rpy", []),
    ("planar-theta", HEAD + "planar: true\nets: Rz(q1)\ntool: {t: [1, 0], theta: 1e7}\n",
     "1e7", "tool.theta", []),
    ("config", HEAD + "ets: Rz(q1)\nconfigs:\n  far: [1e7]\n", "1e7", "configs.far[0]", []),
    ("integer", HEAD + "ets: Rz(q1) Tz(10^7)\n", "10^7", "value 1e+07 " + RANGE, []),
]


def _file_line_col(err: str) -> re.Match:
    lines = err.splitlines()
    assert len(lines) == 1, err
    m = ERROR_LINE.fullmatch(lines[0])
    assert m, lines[0]
    return m


@pytest.mark.parametrize("case", CASES, ids=lambda c: c[0])
def test_refused_through_the_cli(case, tmp_path, capsys):
    _, text, at, message, extra = case
    path = tmp_path / "model.yaml"
    path.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    t0 = time.perf_counter()
    code = main([str(path), "--out", str(out), *extra])
    took = time.perf_counter() - t0
    captured = capsys.readouterr()
    assert code == 2, captured.err
    assert captured.out == "" and "Traceback" not in captured.err
    m = _file_line_col(captured.err)
    line, col = position(text, at)
    assert (m["file"], int(m["line"]), int(m["col"])) == (str(path), line, col), m[0]
    assert message in m["msg"], m[0]
    assert not out.exists() or not any(out.iterdir())
    assert took < 5, f"refused after {took:.1f} s: expected before any derivation"


@pytest.mark.parametrize("case", CASES, ids=lambda c: c[0])
def test_refused_by_load_text(case):
    _, text, at, message, _ = case
    with pytest.raises(ModelError) as e:
        load_text(text, "m.yaml")
    assert (e.value.file, e.value.line, e.value.column) == ("m.yaml", *position(text, at))
    assert message in e.value.message


@pytest.mark.parametrize("text", [
    HEAD + "ets: Rz(q1) Tx(1e6) Tx(-1e6) Rx(1e6)\nqlim: [[-1e6, 1e6]]\n",
    HEAD + "ets: Rz(q1) Tx(1e3*1e3) Ty(2e300/1e300) Tz(1e-300) Tx(5e-324)\n",  # folded: fine
    HEAD + "parameters: {L: 1e6}\nets: Rz(q1) Tx(L/2) Tx(L)\nconfigs:\n  q: [-1e6]\n",
    dh("{d: 1e6, a: -1e6, alpha: 1e6, offset: 1e6, qlim: [-1e6, 1e6]}"),
])
def test_the_bound_itself_is_accepted(text):
    """1e6 is the bound, not beyond it; intermediates may be large if the value is not,
    and tiny or subnormal values are finite."""
    robot = load_text(text, "m.yaml")
    values = [robot.numeric(e.value) for e in robot.full_chain() if not e.is_joint]
    assert values and all(math.isfinite(v) and abs(v) <= MAX_MAGNITUDE for v in values)
    assert MAX_MAGNITUDE in [abs(v) for v in values] or "2e300" in text


def test_factor_command_line_is_bounded_too(capsys):
    assert main(["factor", "Rz(q1) Tx(1e308) Tx(1e308)"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("kingen: ETS:1:") and RANGE in err, err
    assert main(["factor", "Rz(q1) Tx(L)", "--yaml", "-p", "L=1e308"]) == 2
    err = capsys.readouterr().err
    assert "--param 'L=1e308'" in err and RANGE in err, err


# ---------------------------------------------------------------- printers

X = sp.Symbol("x", real=True)
PRINTERS = [CPrinter, CFloatPrinter, PythonPrinter, NumPyBatchPrinter]


@pytest.mark.parametrize("printer", PRINTERS, ids=lambda p: p.__name__)
@pytest.mark.parametrize("number", [sp.Float("1e400"), -sp.Float("1e400"),
                                    sp.Integer(10) ** 400, sp.Rational(10 ** 400, 3),
                                    sp.oo, -sp.oo, sp.zoo],
                         ids=["1e400", "-1e400", "10^400", "10^400/3", "oo", "-oo", "zoo"])
def test_printers_refuse_non_finite_numbers(printer, number):
    with pytest.raises(CodegenError, match="is not finite .* has no literal"):
        printer({X: "q[0]"}).doprint(number * X if number.is_finite is not False else number)


def test_float_printer_refuses_what_overflows_float_only():
    assert CPrinter({X: "q[0]"}).doprint(sp.Float(1e39) * X) == "1e+39*q[0]"
    with pytest.raises(CodegenError, match="not finite in float"):
        CFloatPrinter({X: "q[0]"}).doprint(sp.Float(1e39) * X)
    assert float32_literal(3.4028234663852886e38) == "3.4028235e+38F"  # FLT_MAX itself
    with pytest.raises(CodegenError):
        float32_literal(3.4028235677973366e38)  # rounds to inf in binary32
    for bad in (math.inf, -math.inf, math.nan):
        with pytest.raises(CodegenError):
            float_literal(bad)
    # NaN of the guards is deliberate, and spelled so that it compiles
    assert CPrinter({X: "q[0]"}).doprint(sp.nan) == "(double)NAN"
    assert PythonPrinter({X: "q[0]"}).doprint(sp.nan) == "math.nan"


def test_finite_in():
    assert finite_in(1.7976931348623157e308, "double")
    assert not finite_in(1.7976931348623157e308, "float")
    assert finite_in(-3.4028235e38, "float") and not finite_in(-3.5e38, "float")
    assert not finite_in(math.inf, "double") and not finite_in(math.nan, "double")


def test_codegen_error_is_an_internal_error_exit_70(tmp_path, capsys, monkeypatch):
    """Should a non-finite number ever get past the model checks, the CLI stops with
    an internal error before writing: exit 70, one line, no traceback."""
    path = tmp_path / "m.yaml"
    path.write_text(HEAD + "ets: Rz(q1) Tx(1)\n", encoding="utf-8")
    monkeypatch.setattr("kingen.codegen.printers.finite_in", lambda value, real: False)
    out = tmp_path / "out"
    assert main([str(path), "--lang", "c", "--out", str(out)]) == 70
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("kingen: error: internal error: the "
                                                   "constant"), err
    assert not out.exists()


# ---------------------------------------------------------------- whole-chain check

def _function(constant: sp.Expr) -> ir.Function:
    q = sp.Symbol("q1", real=True)
    return ir.build("fkine", "test", [(ir.Array("q", (1,)), [q])],
                    [(ir.Array("T", (2,)), [constant * sp.sin(q), sp.nan])])


def test_chain_constants_checked_in_each_precision():
    """A folded constant finite in double but not in float is refused only when float
    code is asked for; one beyond double always. The error names the model file."""
    robot = load_text(HEAD + "ets: Rz(q1)\n", "chain.yaml")
    emit.check_constants(robot, [_function(sp.Float("1e39"))], {"double"})
    with pytest.raises(ModelError, match=r"fold to 1e\+39 in fkine, which is not finite in "
                       r"float: expected") as e:
        emit.render(robot, [_function(sp.Float("1e39"))], backends.select(["c"], ("double",
                                                                                "float")))
    assert e.value.file == "chain.yaml" and str(e.value).startswith("chain.yaml: error:")
    with pytest.raises(ModelError, match="not finite in double"):
        emit.render(robot, [_function(sp.Float("1e400"))], backends.select(["python"]))
    with pytest.raises(ModelError, match="not finite in double"):
        emit.check_constants(robot, [_function(sp.oo)], {"double"})


# ---------------------------------------------------------------- fuzzer

FUZZ_MODELS = ["planar2r", "planar_rp", "leg", "cobra600", "puma560", "stanford"]
FUZZ_CASES = 200
FUZZ_SEED = 14
_NUMBER = re.compile(r"(?<![\w.])[0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?(?![0-9.])")
_SKIP = re.compile(r"\s*(#|kingen:|name:|description:|source:|manufacturer:|units:)")
_SPECIAL = ["5e-324", "4.9e-324", "1e-310", "2.2250738585072014e-308", "1e-300", "1e6",
            "-1e6", "1000000.0000001", "999999.9999", "1000001", "1e6*1e6", "1e300/1e299",
            "0", "1e308", "-1e308", "1.7976931348623157e308", "3.5e38", "1e-45", "1e-40",
            "1e38"]


def _draw(rng: random.Random) -> str:
    if rng.random() < 0.35:
        return rng.choice(_SPECIAL)
    sign = rng.choice(["", "-"])
    return f"{sign}{rng.uniform(1, 10):.3f}e{rng.randint(-300, 308)}"


def _mutate(text: str, rng: random.Random) -> tuple[str, list[str]]:
    """`text` with 1 to 3 of its numbers replaced by extreme values."""
    spots = [(m.start() + off, m.end() + off) for off, line in _lines(text)
             if not _SKIP.match(line) for m in _NUMBER.finditer(line)]
    chosen = sorted(rng.sample(spots, min(len(spots), rng.randint(1, 3))), reverse=True)
    drawn = []
    for a, b in chosen:
        value = _draw(rng)
        drawn.append(value)
        text = text[:a] + f"({value})" + text[b:]
    return text, drawn


def _lines(text: str):
    off = 0
    for line in text.splitlines(keepends=True):
        yield off, line
        off += len(line)


def _compile(c_files: dict[str, str], work: Path) -> None:
    """Each .c file to its own object, all in one gcc invocation (one translation unit
    each, as before: the driver's start-up is shared, not the compilation)."""
    for name, src in c_files.items():
        (work / name).write_text(src, encoding="utf-8")
    sources = sorted(name for name in c_files if name.endswith(".c"))
    run = subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-c", *sources], cwd=work,
                         capture_output=True, text=True)
    assert run.returncode == 0, f"{sources} do not compile:\n{run.stderr[:2000]}"
    assert all((work / (name[:-2] + ".o")).is_file() for name in sources)


def _import(name: str, source: str, work: Path, n: int):
    path = work / f"{name}.py"
    path.write_text(source, encoding="utf-8")
    spec = importlib.util.spec_from_file_location(f"fuzz_{work.name}_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    pose = np.asarray(module.fkine([0.1] * n), dtype=float)
    assert np.isfinite(pose).all(), pose
    sys.modules.pop(spec.name, None)


def test_fuzz_extreme_constants(tmp_path):
    """~200 mutated models (fixed seed): a located ModelError, or FK code that compiles
    with gcc -std=c99 -Wall -Werror (double and float) and whose Python imports and
    gives a finite pose. Only the FK is generated (the costly derivations are not what
    is fuzzed: their constants pass the same check in emit.render)."""
    if shutil.which("gcc") is None:
        pytest.fail("gcc is required (see README, Set up)")
    rng = random.Random(FUZZ_SEED)
    texts = {m: (ROOT / "models" / f"{m}.yaml").read_text(encoding="utf-8")
             for m in FUZZ_MODELS}
    tally = {"refused at a line": 0, "refused (folded constant)": 0, "generated": 0}
    for k in range(FUZZ_CASES):
        model = FUZZ_MODELS[k % len(FUZZ_MODELS)]
        text, drawn = _mutate(texts[model], rng)
        where = f"case {k} ({model}, values {drawn})"
        file = f"fuzz{k}.yaml"
        try:
            robot = load_text(text, file)
            fns = [fkine_function(robot)]
            files = emit.render(robot, fns, backends.select(["c", "python"],
                                                            ("double", "float")))
        except ModelError as e:
            assert e.file == file and (e.line is not None or "not finite in" in e.message), \
                f"{where}: {e}"
            assert "\n" not in str(e) and ": expected " in e.message, f"{where}: {e}"
            tally["refused at a line" if e.line else "refused (folded constant)"] += 1
            continue
        work = tmp_path / f"case{k}"
        work.mkdir()
        assert not any(re.search(r"(?<![\w.])(inf|nan|infF|nanF)(?![\w(])", v)
                       for v in files.values()), f"{where}: inf or nan literal"
        _compile({n: s for n, s in files.items() if n.endswith((".c", ".h"))}, work)
        _import(robot.name, files[f"{robot.name}.py"], work, robot.n)
        tally["generated"] += 1
    print(f"fuzz: {FUZZ_CASES} cases, {tally}")
    # the drawn range must exercise both outcomes, or the fuzzer tests nothing
    assert sum(tally.values()) == FUZZ_CASES
    assert tally["refused at a line"] >= FUZZ_CASES // 5, tally
    assert tally["generated"] >= FUZZ_CASES // 5, tally
