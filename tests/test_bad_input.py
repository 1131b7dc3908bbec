"""Bad model files: one clear error line, exit status 2, no traceback, no file written.

Every case is a small model written to a temporary folder and run through the real CLI
(`kingen.cli.main`). The expected position is computed from the text itself: `at` is a
piece of the text and the error must name the line (and, where `col` is set, the column)
of its last occurrence — never taken from kingen's own output.
"""

from __future__ import annotations

import io
import os
import re
import time
from dataclasses import dataclass

import pytest

from kingen.cli import main
from kingen.model.errors import ModelError
from kingen.model.parse import load_text

from helpers import ROOT

HEAD = "kingen: 1\nname: bad\n"
ERROR_LINE = re.compile(
    r"kingen: (?P<file>.+?):(?P<line>\d+)(?::(?P<col>\d+))?: error: (?P<msg>.+)")


@dataclass
class Case:
    id: str
    text: str | bytes
    at: str | None  # the offending text (last occurrence); None: line 1, no column
    expected: str  # a phrase of the message saying what is wrong or what was expected
    col: bool = False  # also check the column of `at`
    seconds: float = 5.0  # the whole run must be refused within this time
    line: int | None = None  # the expected line, where `at` cannot single it out


def position(text: str | bytes, at: str | None) -> tuple[int, int]:
    """1-based (line, column) of the last occurrence of `at` in `text`."""
    if at is None:
        return 1, 1
    if isinstance(text, bytes):
        raw = at.encode("latin-1") if isinstance(at, str) else at
        i = text.rindex(raw)
        return text.count(b"\n", 0, i) + 1, i - (text.rfind(b"\n", 0, i) + 1) + 1
    i = text.rindex(at)
    assert i >= 0
    return text.count("\n", 0, i) + 1, i - (text.rfind("\n", 0, i) + 1) + 1


def dh(*links: str, convention: str = "standard", head: str = HEAD) -> str:
    return head + f"dh:\n  convention: {convention}\n  links:\n" + "".join(
        f"    - {lk}\n" for lk in links)


MANY_JOINTS = HEAD + "ets: " + " ".join(f"Rz(q{j + 1})" for j in range(10_000)) + "\n"
MANY_LINKS = dh(*(["{a: 1}"] * 10_000))
MANY_CONSTANTS = HEAD + "ets: Rz(q1) " + "Tx(1) " * 20_000 + "\n"

CASES = [
    # --- YAML syntax
    Case("yaml-mapping-in-plain-scalar", HEAD + "ets: Rz(q1) Tx(1)\n  planar: true\n",
         ": true", "YAML syntax error: mapping values are not allowed"),
    Case("yaml-tab-indent", HEAD + "ets: Rz(q1)\n\tplanar: true\n", "\tplanar",
         "expected spaces for indentation, not tabs", col=True),
    Case("yaml-unclosed-flow-list", HEAD + "ets: Rz(q1)\nqlim: [[-1, 1]\n", "[[",
         "expected ',' or ']'", col=True),
    Case("yaml-unclosed-quote", "kingen: 1\nname: 'bad\nets: Rz(q1)\n", "'bad",
         "while scanning a quoted scalar", col=True),
    Case("yaml-two-documents", HEAD + "ets: Rz(q1)\n---\nkingen: 1\n", "---",
         "expected a single document"),
    Case("yaml-alias", HEAD + "ets: &chain Rz(q1)\ntool: *chain\n", "*chain",
         "YAML aliases (*name) are not supported", col=True),
    Case("yaml-python-tag", "kingen: 1\nname: !!python/object:os.system bad\nets: Rz(q1)\n",
         "!!python", "YAML tags (!!python/object:os.system) are not supported", col=True),
    Case("yaml-duplicate-key", HEAD + "ets: Rz(q1)\nets: Rz(q1) Rz(q2)\n", "ets: Rz(q1) Rz",
         "duplicate key 'ets': expected each key once"),
    # --- unknown keys, missing keys, format version
    Case("unknown-top-key", HEAD + "ets: Rz(q1)\ncolour: red\n", "colour",
         "unknown key 'colour': expected one of base, configs", col=True),
    Case("unknown-link-key", dh("{a: 1, alfa: 0}"), "alfa",
         "unknown key 'alfa': expected one of a, alpha", col=True),
    Case("unknown-tool-key", HEAD + "ets: Rz(q1)\ntool: {t: [1, 0, 0], rot: [0, 0, 0]}\n",
         "rot", "unknown key 'rot': expected one of rpy, t", col=True),
    Case("missing-version", "name: bad\nets: Rz(q1)\n", None,
         "missing required key `kingen`: expected `kingen: 1`"),
    Case("missing-name", "kingen: 1\nets: Rz(q1)\n", None,
         "missing required key `name`"),
    Case("missing-chain", HEAD + "description: nothing\n", None,
         "expected `ets:` (an ETS string) or `dh:` (a DH table)"),
    Case("both-ets-and-dh", HEAD + "ets: Rz(q1)\ndh: {convention: standard, links: [{}]}\n",
         "dh:", "both `ets:` and `dh:` given: expected exactly one of them"),
    Case("format-version-2", "kingen: 2\nname: bad\nets: Rz(q1)\n", "2",
         "unsupported model format '2': expected `kingen: 1`"),
    # --- parameters
    Case("missing-parameter", HEAD + "ets: Rz(q1) Tx(L1)\n", "L1",
         "unknown constant 'L1': expected a number, `pi` or a name defined under "
         "`parameters:`", col=True),
    Case("parameter-misspelt", HEAD + "parameters:\n  L1: 0.5\nets: Rz(q1) Tx(L2)\n", "L2",
         "(defined: L1)", col=True),
    Case("parameter-without-value", HEAD + "parameters:\n  L1:\nets: Rz(q1) Tx(L1)\n",
         "L1:", "empty value: expected a number"),
    Case("parameter-not-numeric", HEAD + "parameters:\n  L1: abc\nets: Rz(q1) Tx(L1)\n",
         "abc", "unknown name 'abc': expected a number", col=True),
    Case("parameter-garbage", HEAD + "parameters:\n  L1: 0.5 m\nets: Rz(q1) Tx(L1)\n", "m\n",
         "unexpected 'm' after the value: expected an operator", col=True),
    Case("parameter-unused", HEAD + "parameters:\n  L1: 1\n  L2: 2\nets: Rz(q1) Tx(L1)\n",
         "L2", "parameter 'L2' is never used", col=True),
    Case("parameter-name-keyword", HEAD + "parameters:\n  for: 1\nets: Rz(q1) Tx(for)\n",
         "for:", "reserved word in C or Python"),
    Case("parameter-name-joint", HEAD + "parameters:\n  q7: 1\nets: Rz(q1) Tx(q7)\n",
         "q7:", "clashes with a joint variable"),
    Case("parameter-name-inf", HEAD + "parameters:\n  Inf: 1\nets: Rz(q1) Tx(Inf)\n",
         "Inf:", "reserved for non-finite numbers: expected another name", col=True),
    Case("parameters-not-mapping", HEAD + "parameters: [1, 2]\nets: Rz(q1)\n", "[1, 2]",
         "parameters must be a mapping of name: value, not a list"),
    # --- ETS tokens and parentheses
    Case("unknown-ets-token", HEAD + "ets: Rz(q1) Qx(2)\n", "Qx",
         "unknown ETS transform 'Qx': expected one of Tx, Ty, Tz, Rx, Ry, Rz", col=True),
    Case("ets-lowercase", HEAD + "ets: Rz(q1) tx(2)\n", "tx", "did you mean Tx?", col=True),
    Case("ets-no-parentheses", HEAD + "ets: Rz q1\n", "Rz",
         "expected e.g. Rz(q1)", col=True),
    Case("ets-stray-text", HEAD + "ets: Rz(q1), Tx(1)\n", ",",
         "expected a transform such as Rz(q1)", col=True),
    Case("ets-planar-tz", HEAD + "planar: true\nets: Rz(q1) Tz(1)\n", "Tz",
         "expected Tx, Ty or Rz (the model is planar)", col=True),
    Case("ets-empty", HEAD + "ets: ''\n", "''", "ets is empty: expected an ETS string"),
    Case("ets-no-joint", HEAD + "ets: Tx(1) Rz(pi/2)\n", "Tx(1)",
         "no joint variable: expected at least one joint"),
    Case("unbalanced-open", HEAD + "ets: Rz(q1) Tx(0.5\n", "(0.5",
         "Tx( is never closed: expected `)`", col=True),
    Case("unbalanced-close", HEAD + "ets: Rz(q1) Tx(0.5))\n", ")\n",
         "')' without a matching '('", col=True),
    Case("unbalanced-in-value", HEAD + "parameters:\n  L1: (1 + 2\nets: Rz(q1) Tx(L1)\n",
         "(1 + 2", "'(' is never closed: expected `)`", col=True),
    Case("unbalanced-nested", HEAD + "ets: Rz(q1) Tx((0.5)\n", "((", "never closed",
         col=True),
    # --- joint variables
    Case("joints-out-of-order", HEAD + "ets: Rz(q2) Rz(q1)\n", "q2",
         "q2 is out of order: expected q1", col=True),
    Case("joints-skipped", HEAD + "ets: Rz(q1) Tx(1) Rz(q3)\n", "q3",
         "q3 is out of order: expected q2", col=True),
    Case("joints-repeated", HEAD + "ets: Rz(q1) Tx(1) Rz(q1)\n", "q1",
         "q1 is repeated: expected q2", col=True),
    Case("joint-q0", HEAD + "ets: Rz(q0)\n", "q0", "expected q1", col=True),
    Case("joint-leading-zero", HEAD + "ets: Rz(q01)\n", "q01", "expected q1", col=True),
    Case("joint-huge-number", HEAD + "ets: Rz(q" + "9" * 5000 + ")\n", "q999",
         "is out of order: expected q1", col=True),
    Case("joint-in-expression", HEAD + "ets: Rz(q1 + pi/2)\n", "q1",
         "must stand alone in its transform", col=True),
    Case("joint-in-tool", HEAD + "ets: Rz(q1)\ntool: Tx(q2)\n", "q2",
         "expected constants only (base and tool are fixed)", col=True),
    Case("joint-in-constant", HEAD + "ets: Rz(q1)\nbase: {t: [q1, 0, 0]}\n", "q1, 0",
         "joint variable q1 cannot appear here: expected a constant", col=True),
    Case("joints-out-of-order-multiline", HEAD + "ets: >\n  Rz(q1) Tx(1)\n  Rz(q3)\n", "q3",
         "q3 is out of order: expected q2", col=True),
    # --- non-finite numbers
    Case("inf", HEAD + "ets: Rz(q1) Tx(inf)\n", "inf", "not finite: expected a finite number",
         col=True),
    Case("nan", HEAD + "ets: Rz(q1) Tx(nan)\n", "nan", "not finite", col=True),
    Case("yaml-inf", HEAD + "parameters:\n  L1: -.inf\nets: Rz(q1) Tx(L1)\n", "-.inf",
         "'-.inf' is not finite", col=True),
    Case("1e999", HEAD + "ets: Rz(q1) Tx(1e999)\n", "1e999",
         "out of the range of a double: expected a finite number", col=True),
    Case("1-over-0", HEAD + "ets: Rz(q1) Tx(1/0)\n", "/0",
         "division by zero: expected a non-zero divisor", col=True),
    Case("overflow-product", HEAD + "ets: Rz(q1) Tx(1e300*1e300)\n", "*1e300",
         "not finite (overflows a double)", col=True),
    Case("tower-of-powers", HEAD + "ets: Rz(q1) Tx(10^10^10^10)\n", "10^10",
         "out of the range of a double", seconds=2.0),
    Case("complex-power", HEAD + "ets: Rz(q1) Tx((-8)^(1/3))\n", "(-8)",
         "not a real number"),
    Case("underflow", HEAD + "ets: Rz(q1) Tx(1e-400)\n", "1e-400", "underflows a double",
         col=True),
    Case("non-finite-dh", dh("{a: 1e999}"), "1e999", "dh.links[0].a", col=True),
    Case("non-finite-qlim", HEAD + "ets: Rz(q1)\nqlim: [[-inf, 1]]\n", "-inf", "not finite"),
    Case("non-finite-config", HEAD + "ets: Rz(q1)\nconfigs:\n  qz: [1/0]\n", "/0",
         "division by zero", col=True),
    Case("non-finite-rpy", HEAD + "ets: Rz(q1)\ntool: {rpy: [0, nan, 0]}\n", "nan",
         "not finite", col=True),
    Case("non-finite-after-substitution",
         HEAD + "parameters:\n  L1: 1e6\nets: Rz(q1) Tx(L1^60)\n", "L1^60",
         "with its parameters substituted is not finite"),
    # --- names
    Case("name-with-dash", "kingen: 1\nname: 2dof-arm\nets: Rz(q1)\n", "2dof",
         "not a valid identifier: expected letters, digits and _", col=True),
    Case("name-with-space", "kingen: 1\nname: my robot\nets: Rz(q1)\n", "my robot",
         "not a valid identifier"),
    Case("name-c-keyword", "kingen: 1\nname: while\nets: Rz(q1)\n", "while",
         "reserved word in C or Python", col=True),
    Case("name-c-type", "kingen: 1\nname: double\nets: Rz(q1)\n", "double",
         "reserved word in C or Python"),
    Case("name-python-keyword", "kingen: 1\nname: lambda\nets: Rz(q1)\n", "lambda",
         "reserved word in C or Python"),
    Case("name-non-ascii", "kingen: 1\nname: roboté\nets: Rz(q1)\n", "roboté",
         "not a valid identifier"),
    Case("name-injection", "kingen: 1\nname: 'x\"); system(\"echo pwned'\nets: Rz(q1)\n",
         "'x", "not a valid identifier"),
    Case("name-too-long", "kingen: 1\nname: " + "a" * 80 + "\nets: Rz(q1)\n", "aaa",
         "longer than 63 characters"),
    Case("name-list", "kingen: 1\nname: [a, b]\nets: Rz(q1)\n", "[a, b]",
         "name must be an identifier, not a list", col=True),
    Case("config-name-keyword", HEAD + "ets: Rz(q1)\nconfigs:\n  if: [0]\n", "if:",
         "configuration name 'if' is a reserved word"),
    # --- DH entries
    Case("dh-bad-type", dh("{a: 1, type: X}"), "X", "type must be R or P, not 'X'",
         col=True),
    Case("dh-joint-in-wrong-field", dh("{theta: q1, a: 1}", "{theta: q1, a: 1}"), "q1, a",
         "expected q2 (or leave it out)", col=True),
    Case("dh-prismatic-theta-joint", dh("{theta: q1, type: P}"), "q1",
         "joint variable q1 cannot appear here", col=True),
    Case("dh-prismatic-d-wrong", dh("{d: 0.5, type: P}"), "0.5",
         "joint variable of a prismatic link: expected q1", col=True),
    Case("dh-bad-convention", dh("{a: 1}", convention="craig"), "craig",
         "must be standard or modified, not 'craig'", col=True),
    Case("dh-no-links", HEAD + "dh:\n  convention: standard\n", "dh:",
         "dh has no `links`: expected"),
    Case("dh-empty-links", HEAD + "dh:\n  convention: standard\n  links: []\n", "links",
         "dh.links is empty: expected one entry per link"),
    Case("dh-link-is-list", dh("[0, 0, 1, 0]"), "[0, 0", "must be a mapping such as"),
    Case("dh-not-mapping", HEAD + "dh: standard\n", "standard",
         "dh must be a mapping with `convention:` and `links:`"),
    Case("dh-flip-not-bool", dh("{a: 1, flip: 2}"), "2}", "flip must be true or false",
         col=True),
    Case("dh-planar-alpha", dh("{a: 1, alpha: pi/2}", head=HEAD + "planar: true\n"), "{a: 1",
         "is not a planar link: expected alpha = 0, d = 0 and type R"),
    Case("dh-top-level-qlim", dh("{a: 1}") + "qlim: [[-1, 1]]\n", "qlim",
         "expected qlim inside each entry of dh.links"),
    Case("dh-bad-value", dh("{a: 1, offset: ninety}"), "ninety",
         "dh.links[0].offset: unknown constant 'ninety'", col=True),
    # --- wrong list lengths
    Case("qlim-too-few", HEAD + "ets: Rz(q1) Rz(q2)\nqlim:\n  - [-1, 1]\n", "qlim",
         "qlim has 1 entries for 2 joints: expected 2 [lower, upper] pairs"),
    Case("qlim-triple", HEAD + "ets: Rz(q1)\nqlim:\n  - [-1, 0, 1]\n", "[-1, 0",
         "has 3 values: expected a pair [lower, upper]", col=True),
    Case("qlim-reversed", HEAD + "ets: Rz(q1)\nqlim: [[1, -1]]\n", "[1, -1]",
         "expected [lower, upper] with lower < upper", col=True),
    Case("qlim-link-single", dh("{a: 1, qlim: [1]}"), "[1]",
         "has 1 values: expected a pair [lower, upper]", col=True),
    Case("config-too-short", HEAD + "ets: Rz(q1) Rz(q2)\nconfigs:\n  qz: [0]\n", "qz",
         "configs.qz has 1 values for 2 joints: expected 2", col=True),
    Case("config-too-long", dh("{a: 1}") + "configs:\n  qr: [0, 1]\n", "qr",
         "has 2 values for 1 joints: expected 1"),
    Case("tool-t-two-values", HEAD + "ets: Rz(q1)\ntool: {t: [1, 2]}\n", "t:",
         "tool.t has 2 values: expected 3 numbers [x, y, z]", col=True),
    Case("base-rpy-two-values", HEAD + "ets: Rz(q1)\nbase: {rpy: [0, 1]}\n", "rpy",
         "base.rpy has 2 values: expected 3 angles [roll, pitch, yaw]"),
    Case("planar-tool-three-values",
         HEAD + "planar: true\nets: Rz(q1)\ntool: {t: [1, 2, 3]}\n", "t:",
         "expected 2 numbers [x, y]"),
    # --- bad types
    Case("list-for-number", HEAD + "parameters:\n  L1: [1, 2]\nets: Rz(q1) Tx(L1)\n",
         "[1, 2]", "parameter L1 must be a number, not a list", col=True),
    Case("mapping-for-number", HEAD + "ets: Rz(q1)\nconfigs:\n  qz: [{a: 1}]\n", "{a: 1}",
         "configs.qz[0] must be a number, not a mapping", col=True),
    Case("list-for-ets", HEAD + "ets: [Rz(q1)]\n", "[Rz",
         "ets must be an ETS string such as", col=True),
    Case("scalar-for-qlim", HEAD + "ets: Rz(q1)\nqlim: 3\n", "3",
         "qlim must be a list of [lower, upper] pairs, not a single value", col=True),
    Case("list-for-description", HEAD + "ets: Rz(q1)\ndescription: [a]\n", "[a]",
         "description must be text, not a list"),
    Case("bad-boolean", HEAD + "planar: maybe\nets: Rz(q1)\n", "maybe",
         "planar must be true or false, not 'maybe'", col=True),
    Case("configs-not-mapping", HEAD + "ets: Rz(q1)\nconfigs: [0]\n", "[0]",
         "configs must be a mapping of name: [q1, q2, …], not a list"),
    Case("config-scalar", HEAD + "ets: Rz(q1)\nconfigs:\n  qz: 0\n", "0\n",
         "configs.qz must be a list of 1 joint values, not a single value"),
    Case("model-is-list", "- kingen: 1\n- name: bad\n", "- kingen",
         "the model must be a mapping of keys"),
    Case("model-is-scalar", "just some text\n", "just", "the model must be a mapping"),
    Case("tool-wrong-type", HEAD + "ets: Rz(q1)\ntool: [1, 2, 3]\n", "[1, 2, 3]",
         "tool must be an ETS string of constants or {t: [x, y, z], rpy:"),
    # --- empty and undecodable files
    Case("empty-file", "", None, "model file is empty: expected a mapping"),
    Case("comments-only", "# nothing here\n\n# still nothing\n", None, "model file is empty"),
    Case("non-utf8", b"kingen: 1\nname: bad\ndescription: caf\xe9\nets: Rz(q1)\n", "\xe9",
         "not UTF-8 text: byte 0xe9 cannot be decoded: expected UTF-8", col=True),
    Case("utf16", "kingen: 1\nname: bad\nets: Rz(q1)\n".encode("utf-16"), None,
         "model file is UTF-16 text: expected UTF-8"),
    Case("nul-byte", HEAD + "ets: Rz(q1)\ndescription: a\x00b\n", "\x00",
         "control character U+0000 is not allowed", col=True),
    Case("fullwidth-digit", HEAD + "ets: Rz(q1) Tx(１)\n", "１",
         "unexpected character '１'", col=True),
    # --- huge inputs: refused quickly
    Case("10000-joints", MANY_JOINTS, "q17)", "more than 16 joints", col=True, seconds=2.0),
    # links start on line 6 (2 head lines, dh:, convention:, links:); the 257th is refused
    Case("10000-dh-links", MANY_LINKS, None, "more than 256 entries in a list", seconds=2.0,
         line=6 + 256),
    Case("17-dh-links", dh(*(["{a: 1}"] * 17)), "{a: 1}\n", "dh.links has 17 links",
         seconds=2.0),
    Case("20000-transforms", MANY_CONSTANTS, "Tx(1) " * (20_000 - 511),
         "more than 512 elementary transforms", seconds=2.0),
    Case("huge-file", HEAD + "ets: Rz(q1)\ndescription: " + "x" * 200_000 + "\n", None,
         "model file is larger than", seconds=2.0),
    Case("huge-text", HEAD + "ets: Rz(q1)\ndescription: " + "x" * 5000 + "\n", "xxx",
         "longer than 2000 characters"),
    Case("deep-yaml", HEAD + "ets: Rz(q1)\nconfigs: " + "[" * 50_000 + "\n",
         "[" * (50_000 - 15), "nested more than 16 levels", col=True, seconds=2.0),
    Case("long-expression", HEAD + "ets: Rz(q1) Tx(" + "1+" * 1000 + "1)\n", "1+1",
         "value longer than 400 characters", seconds=2.0),
    Case("deep-expression", HEAD + "ets: Rz(q1) Tx(" + "(" * 100 + "1" + ")" * 100 + ")\n",
         "(" * 68 + "1", "nested more than 32 levels", col=True),
]


def run(argv: list[str], capsys) -> tuple[int, str, str, float]:
    t0 = time.perf_counter()
    code = main(argv)
    dt = time.perf_counter() - t0
    captured = capsys.readouterr()
    return code, captured.out, captured.err, dt


def assert_one_error(err: str, path, line: int, col: int | None, expected: str) -> str:
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    m = ERROR_LINE.fullmatch(lines[0])
    assert m, lines[0]
    assert m["file"] == str(path), lines[0]
    assert int(m["line"]) == line, lines[0]
    if col is not None:
        assert m["col"] is not None and int(m["col"]) == col, lines[0]
    assert expected in m["msg"], lines[0]
    return m["msg"]


def write(tmp_path, text: str | bytes):
    path = tmp_path / "model.yaml"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8", newline="")
    return path


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_model(case: Case, tmp_path, capsys):
    path = write(tmp_path, case.text)
    out = tmp_path / "out"
    code, stdout, err, dt = run([str(path), "--out", str(out)], capsys)
    assert code == 2, err
    assert stdout == ""
    line, col = position(case.text, case.at)
    assert_one_error(err, path, case.line or line, col if case.col else None, case.expected)
    assert not out.exists() or not any(out.iterdir())
    assert dt < case.seconds, f"took {dt:.2f} s"


def test_every_message_says_what_was_expected(tmp_path, capsys):
    """Consistency: each message says what is wrong and what was expected — `…: expected
    …`, or `X must be Y, not Z` — in one short line."""
    for case in CASES:
        path = write(tmp_path, case.text)
        main([str(path), "--out", str(tmp_path / "out")])
        msg = ERROR_LINE.fullmatch(capsys.readouterr().err.strip())["msg"]
        assert len(msg) < 250, msg
        assert re.search(r": expected | must be .+, not |without a matching", msg), msg


@pytest.mark.parametrize("case", [c for c in CASES if c.id in {
    "yaml-tab-indent", "unknown-top-key", "missing-parameter", "unbalanced-open",
    "joints-repeated", "1-over-0", "name-c-keyword", "dh-bad-type", "non-utf8",
    "empty-file", "10000-joints"}], ids=lambda c: c.id)
def test_show_gives_the_same_error(case: Case, tmp_path, capsys):
    path = write(tmp_path, case.text)
    code, _, err_generate, _ = run([str(path), "--out", str(tmp_path / "out")], capsys)
    code_show, stdout, err_show, _ = run(["show", str(path)], capsys)
    assert code == code_show == 2
    assert stdout == ""
    assert err_show == err_generate
    line, col = position(case.text, case.at)
    assert_one_error(err_show, path, line, col if case.col else None, case.expected)


def test_missing_file(tmp_path, capsys):
    path = tmp_path / "nope.yaml"
    code, _, err, _ = run([str(path), "--out", str(tmp_path / "out")], capsys)
    assert code == 2
    assert err.strip() == f"kingen: {path}: error: cannot read model file: No such file or " \
                          "directory"
    assert not (tmp_path / "out").exists()


GOOD = """\
kingen: 1
name: goodbot
planar: true
parameters:
  L1: 0.5
ets: Rz(q1) Tx(L1)
"""
BAD_SAME_NAME = GOOD.replace("Tx(L1)", "Tx(L1) Tz(1)")


def snapshot(folder) -> dict[str, tuple[bytes, int]]:
    return {p.name: (p.read_bytes(), os.stat(p).st_mtime_ns) for p in folder.iterdir()}


def check_untouched(tmp_path, capsys, out):
    before = snapshot(out)
    assert before
    time.sleep(0.01)
    bad = write(tmp_path, BAD_SAME_NAME)
    for argv in ([str(bad), "--out", str(out)], [str(bad), "--out", str(out), "--lang", "c"],
                 [str(bad), "--out", str(out), "--check"]):
        code, _, err, _ = run(argv, capsys)
        assert code == 2
        line, col = position(BAD_SAME_NAME, "Tz(1)")
        assert_one_error(err, bad, line, col, "Tz is not a planar transform")
        assert snapshot(out) == before


def test_failed_run_leaves_generated_output_untouched(tmp_path, capsys):
    good = tmp_path / "good.yaml"
    good.write_text(GOOD, encoding="utf-8")
    out = tmp_path / "out"
    code, stdout, err, _ = run([str(good), "--out", str(out)], capsys)
    assert code == 0, err
    assert {p.name for p in out.iterdir()} >= {"goodbot.h", "goodbot.c", "goodbot.py"}
    check_untouched(tmp_path, capsys, out)


def test_failed_run_leaves_any_existing_files_untouched(tmp_path, capsys):
    """The same without depending on code generation: whatever is in the folder stays."""
    out = tmp_path / "out"
    out.mkdir()
    for name in ("goodbot.h", "goodbot.c", "goodbot.py", "notes.txt"):
        (out / name).write_text(f"/* {name}: must survive */\n", encoding="utf-8")
    check_untouched(tmp_path, capsys, out)


def test_empty_model_path_is_a_usage_error(capsys):
    """Regression: `kingen ""` printed `kingen: : error: … Is a directory`."""
    for argv in ([""], ["show", ""], ["ik", " "]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "no model given" in err and "directory" not in err


def test_model_from_standard_input(tmp_path, capsys, monkeypatch):
    """`-` reads the model from standard input; errors name <stdin> and the line."""
    text = (ROOT / "models" / "planar2r.yaml").read_text(encoding="utf-8")
    monkeypatch.setattr("sys.stdin", io.StringIO(text))
    assert main(["-", "--lang", "c", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "planar2r.c").is_file() and (tmp_path / "planar2r.h").is_file()
    capsys.readouterr()
    monkeypatch.setattr("sys.stdin", io.StringIO(text.replace("name: planar2r", "name: 2r")))
    assert main(["show", "-"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("kingen: <stdin>:") and "not a valid identifier" in err


@pytest.mark.parametrize("name", ["errno", "typing", "numbers", "random"])
def test_standard_library_names_are_refused(name, capsys):
    """Regression: a robot named after a standard-library module gave a Python module
    that shadows it (`import errno` got the robot and numpy failed to import)."""
    text = (ROOT / "models" / "planar2r.yaml").read_text(encoding="utf-8")
    line = next(k for k, ln in enumerate(text.splitlines(), 1) if ln.startswith("name:"))
    with pytest.raises(ModelError, match="standard-library module") as e:
        load_text(text.replace("name: planar2r", f"name: {name}"), "m.yaml")
    assert e.value.line == line
