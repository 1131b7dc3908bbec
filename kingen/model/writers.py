"""Writers of model files: a kingen DH model file (YAML) and roboticstoolbox-python source.

Both take a DH table (`DHTable`: links, base, tool, convention; `kingen.kinematics.factor`'s
`Factorisation` is one) and write values in the model-file grammar where it can spell
them (numbers, names, pi, + - * / ^), else as numbers with the exact form in a comment.
"""

from __future__ import annotations

import functools
import os
import re
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

import sympy as sp

try:
    import fcntl
except ImportError:  # not POSIX: no lock
    fcntl = None  # type: ignore[assignment]

from .errors import ModelError
from .expr import MAX_EXPR_CHARS
from .parse import check_robot_name
from .values import ETS, DHLink, Robot


class DHTable(Protocol):
    """What the writers read: ``source(q) = base · A_1 ⋯ A_N · tool`` in `convention`."""

    links: tuple[DHLink, ...]
    base: ETS
    tool: ETS
    convention: str
    source: ETS

    @property
    def planar(self) -> bool: ...

    @property
    def n(self) -> int: ...

    def symbols(self) -> set[sp.Symbol]: ...


def dh_yaml(table: DHTable, name: str = "factored", parameters: dict | None = None, *,
            description: str = "", manufacturer: str = "", units: str = "",
            source: str = "", qlim: Sequence[tuple[float, float] | None] = (),
            configs: dict | None = None) -> str:
    """A kingen DH model file (format 1) that `kingen.load_text` reads back.

    Every named constant the factorisation uses needs a value in `parameters`; values
    the model grammar cannot spell (atan2, sqrt of sums, numeric fallbacks) are
    written as numbers, with the exact form in a comment."""
    if (why := check_robot_name(name)) is not None:
        raise ModelError(why)
    values = {as_symbol(k): sp.sympify(v) for k, v in (parameters or {}).items()}
    used = sorted(table.symbols(), key=natural_key)
    missing = [s.name for s in used if s not in values]
    if missing:
        raise ModelError("a DH model file needs values for " + ", ".join(missing)
                         + " (give them with --param NAME=VALUE, or factor a model file)")
    env = {s: float(values[s].evalf(30)) for s in used}
    named: set[sp.Symbol] = set()  # the constants the file spells out

    def val(x) -> tuple[str, str]:
        x = sp.sympify(x)
        text = _grammar(x)
        if text is not None and len(text) <= MAX_EXPR_CHARS:
            named.update(x.free_symbols)
            return text, ""
        return repr(float(x.xreplace(values).evalf(30))), f"{x}"

    lines = [f"# {name}: {table.convention} DH model written by `kingen factor` from "
             f"the ETS", f"#   {table.source}"]
    lines += ["kingen: 1", f"name: {name}"]
    for key, text in (("manufacturer", manufacturer), ("description", description),
                      ("units", units), ("source", source)):
        if text:
            lines.append(f"{key}: {_yaml_str(text)}")
    if table.planar:
        lines.append("planar: true")
    body: list[str] = ["dh:", f"  convention: {table.convention}", "  links:"]
    for j, lk in enumerate(table.links):
        fields: list[tuple[str, object]] = []
        if lk.is_revolute:
            fields += [("theta", None), ("d", lk.d)]
        else:
            fields += [("type", "P"), ("theta", lk.theta), ("d", None)]
        fields += [("a", lk.a), ("alpha", lk.alpha)]
        if lk.offset != 0:
            fields.append(("offset", lk.offset))
        items, notes = [], []
        for key, v in fields:
            if v is None:
                items.append(f"{key}: q{j + 1}")
            elif isinstance(v, str):
                items.append(f"{key}: {v}")
            else:
                text, exact = val(v)
                items.append(f"{key}: {_yaml_plain(text)}")
                if exact:
                    notes.append(f"{key} = {exact}")
        if lk.flip:
            items.append("flip: true")
        if qlim and qlim[j] is not None:
            lo, hi = qlim[j]
            items.append(f"qlim: [{lo!r}, {hi!r}]")
        line = f"    - {{{', '.join(items)}}}"
        if notes:
            line += "  # " + "; ".join(notes)
        body.append(line)
    for key, ets in (("base", table.base), ("tool", table.tool)):
        if len(ets):
            parts, notes = [], []
            for e in ets:
                text, exact = val(e.value)
                parts.append(f"{e.kind}({text})")
                if exact:
                    notes.append(f"{e.kind}({exact})")
            line = f'{key}: "{" ".join(parts)}"'
            if notes:
                line += "  # exact: " + " ".join(notes)
            body.append(line)
    # only the constants the file spells out (values written as numbers use none)
    written = [s for s in used if s in named]
    if written:
        lines.append("parameters:")
        for s in written:
            text = _grammar(values[s])
            lines.append(f"  {s.name}: {_yaml_plain(text) if text else repr(env[s])}")
    lines += body
    if configs:
        lines.append("configs:")
        for cname, qs in configs.items():
            texts = []
            for v in qs:
                text = _grammar(sp.sympify(v))
                texts.append(_yaml_plain(text) if text else repr(float(v)))
            lines.append(f"  {cname}: [{', '.join(texts)}]")
    return "\n".join(lines) + "\n"


def rtb_python(table: DHTable, name: str = "robot", parameters: dict | None = None) -> str:
    """Python source that builds this robot as a roboticstoolbox-python `DHRobot`."""
    values = {as_symbol(k): sp.sympify(v) for k, v in (parameters or {}).items()}
    used = sorted(table.symbols(), key=natural_key)
    for s in used:
        if not s.name.isidentifier() or s.name in PY_RESERVED:
            raise ModelError(f"constant {s.name!r} is not usable as a Python name")
    std = table.convention == "standard"
    rev, pri = ("RevoluteDH", "PrismaticDH") if std else ("RevoluteMDH", "PrismaticMDH")
    out = [f'"""{name}: roboticstoolbox-python model written by `kingen factor`.',
           "", f"ETS:  {table.source}", f"{'DH:  ' if std else 'MDH: '} {table}"]
    if table.planar:
        out.append("(planar chain: the DHRobot moves in its xy-plane)")
    out += ['"""', "", "import math", "",
            "from roboticstoolbox import DHRobot, " + ", ".join(sorted({rev, pri})),
            "from spatialmath import SE3", "", ""]
    args = []
    for s in used:
        if s in values:
            args.append(f"{s.name}={_py(values[s])}")
        else:
            args.append(s.name)
    if any("=" not in a for a in args):  # no defaults after a missing value
        args = [a.split("=")[0] for a in args]
    out.append(f"def make_robot({', '.join(args)}):")
    out.append(f'    """The {name} robot; joint values q1 … q{table.n} as in the ETS."""')
    out.append("    links = [")
    for lk in table.links:
        kw = [f"theta={_py(lk.theta)}"] if not lk.is_revolute else [f"d={_py(lk.d)}"]
        kw += [f"a={_py(lk.a)}", f"alpha={_py(lk.alpha)}"]
        if lk.offset != 0:
            kw.append(f"offset={_py(lk.offset)}")
        if lk.flip:
            kw.append("flip=True")
        out.append(f"        {rev if lk.is_revolute else pri}({', '.join(kw)}),")
    out.append("    ]")
    out.append(f"    base = {_se3(table.base)}")
    out.append(f"    tool = {_se3(table.tool)}")
    out.append(f"    return DHRobot(links, name={name!r}, base=base, tool=tool)")
    out.append("")
    out.append("")
    if all("=" in a for a in args) or not args:
        out.append("robot = make_robot()")
    else:
        out.append("# robot = make_robot(" + ", ".join(f"{s.name}=..." for s in used) + ")")
    return "\n".join(out) + "\n"


PY_RESERVED = frozenset({"math", "SE3", "DHRobot", "RevoluteDH", "PrismaticDH", "RevoluteMDH",
                          "PrismaticMDH", "links", "make_robot", "robot"})


def urdf_yaml(robot: Robot, version: str = "") -> str:
    """A kingen ETS model file for a chain read from a URDF (`robot.urdf` set), which
    `kingen.load` reads back to the same model: one line of `ets` per URDF joint (its
    origin, then its motion), decimals written as the shortest round-trip repr."""
    src = robot.urdf
    if src is None:
        raise ModelError(f"{robot.name} was not read from a URDF")

    def value(x: sp.Expr) -> str:
        text = _grammar(sp.sympify(x))
        if text is None:  # the ETS of a URDF holds numbers and multiples of pi only
            raise ModelError(f"cannot write the constant {x} in a model file")
        return text

    def et(e) -> str:
        return str(e) if e.is_joint else f"{e.kind}({value(e.value)})"

    rows, row = [], []
    for e in robot.chain:
        row.append(et(e))
        if e.is_joint:
            rows.append(" ".join(row))
            row = []
    if row:  # the tip's fixed frames
        rows[-1] += " " + " ".join(row)
    by = f"`kingen import` (kingen {version})" if version else "`kingen import`"
    lines = [f"# Imported from {src.file} by {by}: the chain from link {src.base} to link "
             f"{src.tip}.",
             "# Each line of `ets` is one URDF joint: its origin (translation, then "
             "R = Rz(yaw) Ry(pitch) Rx(roll))",
             "# and its motion. Edit freely; `kingen MODEL.yaml` reads it as any model.",
             "kingen: 1", f"name: {robot.name}"]
    for key, text in (("description", robot.description), ("source", robot.source)):
        if text:
            lines.append(f"{key}: {_yaml_str(text)}")
    if not src.snap:
        lines.append("snap: false  # imported with --no-snap: decimal angles stay literal")
    lines += ["urdf:", f"  file: {_yaml_str(src.file)}", f"  sha256: {src.sha256}",
              f"  base: {_yaml_str(src.base)}", f"  tip: {_yaml_str(src.tip)}",
              "  joints: [" + ", ".join(_yaml_str(j) for j in src.joints) + "]",
              "ets: |"]
    lines += [f"  {r}" for r in rows]
    if robot.qlim:
        lines.append("qlim:")
        for lim, jname in zip(robot.qlim, src.joints, strict=True):
            pair = "null" if lim is None else f"[{lim[0]!r}, {lim[1]!r}]"
            lines.append(f"  - {pair}  # {jname}" + (" (continuous)" if lim is None else ""))
    return "\n".join(lines) + "\n"


def natural_key(s: sp.Symbol):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", s.name)]


def as_symbol(k) -> sp.Symbol:
    return k if isinstance(k, sp.Symbol) else sp.Symbol(str(k), real=True)


def _py(x) -> str:
    """Python source for a value: floats as repr, multiples of π as math.pi/k."""
    x = sp.sympify(x)
    if x == 0:
        return "0"
    if x.is_Float:
        return repr(float(x))
    if x.is_Rational:
        return str(x.p) if x.q == 1 else f"{x.p}/{x.q}"
    c = x.as_coefficient(sp.pi)
    if c is not None and c.is_Rational:
        num = "math.pi" if c.p == 1 else "-math.pi" if c.p == -1 else f"{c.p}*math.pi"
        return num if c.q == 1 else f"{num}/{c.q}"
    return sp.pycode(x)


def _se3(ets: ETS) -> str:
    if not len(ets):
        return "SE3()"
    return " * ".join(f"SE3.{e.kind}({_py(e.value)})" for e in ets)


def _yaml_str(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _yaml_plain(text: str) -> str:
    """Flow-mapping-safe YAML scalar for an expression."""
    if re.fullmatch(r"[A-Za-z0-9_.+\-*/^() ]+", text) and not text.startswith(("- ", "*")):
        return text
    return _yaml_str(text)


@functools.lru_cache(maxsize=8192)
def _grammar(x: sp.Expr) -> str | None:
    """`x` in the model-file value grammar (numbers, names, pi, + - * / ^), or None
    (cached: a factorisation repeats its constants, and sympy's term ordering is slow)."""
    if x.is_Integer:
        return str(int(x))
    if x.is_Rational:
        return f"{x.p}/{x.q}"
    if x.is_Float:
        return repr(float(x))
    if x is sp.pi:
        return "pi"
    if x.is_Symbol:
        return x.name
    if x.is_Add:
        parts = []
        for t in x.as_ordered_terms():
            s = _grammar(t)
            if s is None:
                return None
            parts.append(s)
        out = parts[0]
        for s in parts[1:]:
            out += f" - {s[1:]}" if s.startswith("-") else f" + {s}"
        return out
    if x.is_Mul:
        c, rest = x.as_coeff_Mul()
        r = _grammar_factor(rest)
        if r is None:
            return None
        if c == 1:
            return r
        if c == -1:
            return "-" + r
        if c.is_Rational and not c.is_Integer:
            num = "" if c.p == 1 else "-" if c.p == -1 else f"{c.p}*"
            return f"{num}{r}/{c.q}"
        cs = _grammar(c)
        return f"{cs}*{r}"
    if x.is_Pow:
        b, e = _grammar_atom(x.base), _grammar_atom(x.exp)
        return None if b is None or e is None else f"{b}^{e}"
    return None


def _grammar_factor(x: sp.Expr) -> str | None:
    if x.is_Mul:
        parts = [_grammar_atom(f) for f in x.args]
        return None if any(p is None for p in parts) else "*".join(parts)  # type: ignore
    return _grammar_atom(x)


def _grammar_atom(x: sp.Expr) -> str | None:
    s = _grammar(x)
    if s is None:
        return None
    if x.is_Add or (x.is_Rational and not x.is_Integer) or s.startswith("-") or x.is_Pow:
        return f"({s})"
    return s


LOCK_TIMEOUT = 30.0  # seconds write_atomic waits for another writer into the same folder


def write_atomic(path: str, text: str) -> None:
    """Write `text` to `path` atomically: a temporary file ``.NAME.XXXXXXXX.tmp`` in the
    same folder, then a rename; nothing is left behind on failure, and such temporary
    files a killed run left are removed. Writers into one folder take turns (an flock
    on the folder, waiting up to `LOCK_TIMEOUT` seconds)."""
    target = Path(path)
    folder = target.parent
    try:
        lock = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as e:
        raise ModelError(f"cannot write {path}: {e.strerror}") from None
    try:
        _flock_within(lock, LOCK_TIMEOUT, path)
        stale = re.compile(re.escape(f".{target.name}.") + r"[a-z0-9_]{8}\.tmp")
        for entry in os.scandir(folder):
            if stale.fullmatch(entry.name) and entry.is_file(follow_symlinks=False):
                try:
                    os.unlink(entry.path)
                except FileNotFoundError:
                    pass
        _write_renamed(path, target, text)
    except OSError as e:
        raise ModelError(f"cannot write {path}: {e.strerror}") from None
    finally:
        os.close(lock)  # releases the lock


def _flock_within(fd: int, timeout: float, path: str) -> None:
    deadline = time.monotonic() + timeout
    while fcntl is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            if time.monotonic() >= deadline:
                raise ModelError(f"cannot write {path}: another kingen has been writing "
                                 f"into its folder for {timeout:g} s") from None
            time.sleep(0.01)


def _write_renamed(path: str, target: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp",
                               dir=str(target.parent))
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
