"""Reading model files (YAML, format 1) and ETS strings into `kingen.model` values.

Every scalar is read as text from the YAML node tree and parsed by `kingen.expr`, so
values keep their exact form (`pi/2`, `-90deg`) and every error can name its line.
"""

from __future__ import annotations

import hashlib
import keyword
import re
from collections.abc import Callable
from pathlib import Path

import sympy as sp
import yaml

from .errors import ModelError
from .expr import ExprError, parse_value
from .model import ET, ETS, KINDS, PLANAR_KINDS, DHLink, Robot

FORMAT_VERSION = 1
MAX_JOINTS = 64
MAX_FILE_BYTES = 1 << 20
IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
JOINT_NAME = re.compile(r"q\d+\Z")
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while _Bool _Complex _Imaginary main".split()
)
RESERVED = C_KEYWORDS | frozenset(keyword.kwlist) | {"math", "numpy", "np", "pi", "deg"}

TOP_KEYS = {"kingen", "name", "manufacturer", "description", "units", "source", "planar",
            "parameters", "ets", "dh", "base", "tool", "qlim", "configs"}
DH_KEYS = {"convention", "links"}
LINK_KEYS = {"theta", "d", "a", "alpha", "offset", "type", "flip", "qlim"}


class _Ctx:
    """Where we are: the file name, for error messages."""

    def __init__(self, file: str):
        self.file = file

    def error(self, node: yaml.Node | None, message: str, column: int | None = None):
        line = node.start_mark.line + 1 if node is not None else None
        col = None
        if node is not None and column is not None and isinstance(node, yaml.ScalarNode):
            col = node.start_mark.column + column + (1 if node.style in ("'", '"') else 0)
        return ModelError(message, self.file, line, col)


def check_identifier(text: str, what: str) -> str | None:
    """Why `text` is not usable as an identifier in generated C and Python (None: fine)."""
    if not IDENTIFIER.match(text):
        return f"{what} {text!r} is not a valid identifier: expected [A-Za-z_][A-Za-z0-9_]*"
    if text in RESERVED:
        return f"{what} {text!r} is a reserved word in C or Python"
    if len(text) > 63:
        return f"{what} {text!r} is longer than 63 characters"
    return None


# ---------------------------------------------------------------- YAML node helpers

def _mapping(ctx: _Ctx, node: yaml.Node, what: str, allowed: set[str]) -> dict[str, tuple]:
    if not isinstance(node, yaml.MappingNode):
        raise ctx.error(node, f"{what} must be a mapping (key: value)")
    out: dict[str, tuple] = {}
    for key, value in node.value:
        if not isinstance(key, yaml.ScalarNode):
            raise ctx.error(key, f"{what}: keys must be plain names")
        if key.value in out:
            raise ctx.error(key, f"{what}: duplicate key {key.value!r}")
        if key.value not in allowed:
            raise ctx.error(key, f"{what}: unknown key {key.value!r}; expected one of "
                            + ", ".join(sorted(allowed)))
        out[key.value] = (key, value)
    return out


def _scalar(ctx: _Ctx, node: yaml.Node, what: str) -> str:
    if not isinstance(node, yaml.ScalarNode):
        raise ctx.error(node, f"{what} must be a single value, not a list or mapping")
    return node.value


def _sequence(ctx: _Ctx, node: yaml.Node, what: str) -> list[yaml.Node]:
    if not isinstance(node, yaml.SequenceNode):
        raise ctx.error(node, f"{what} must be a list")
    return list(node.value)


def _bool(ctx: _Ctx, node: yaml.Node, what: str) -> bool:
    text = _scalar(ctx, node, what).lower()
    if text in ("true", "yes", "on"):
        return True
    if text in ("false", "no", "off"):
        return False
    raise ctx.error(node, f"{what} must be true or false, not {node.value!r}")


def _text(ctx: _Ctx, node: yaml.Node, what: str) -> str:
    value = _scalar(ctx, node, what)
    if len(value) > 2000:
        raise ctx.error(node, f"{what} is longer than 2000 characters")
    return value


def _value(ctx: _Ctx, node: yaml.Node, what: str,
           resolve: Callable[[str, int], sp.Expr] | None = None) -> sp.Expr:
    text = _scalar(ctx, node, what)

    def no_names(name: str, col: int) -> sp.Expr:
        raise ExprError(f"unknown name {name!r}: expected a number, `pi` or `Ndeg`", col)

    try:
        return parse_value(text, resolve or no_names)
    except ExprError as e:
        raise ctx.error(node, f"{what}: {e} in {text!r}", e.column - 1) from None


def _number(ctx: _Ctx, node: yaml.Node, what: str) -> float:
    value = _value(ctx, node, what)
    return float(value)


# ---------------------------------------------------------------- ETS strings

_SEPARATORS = " \t\r\n.*·⊕"


def parse_ets(text: str, *, planar: bool = False,
              resolve: Callable[[str, int], sp.Expr] | None = None,
              allow_joints: bool = True, where: tuple[str | None, int | None] = (None, None),
              col0: int = 0) -> ETS:
    """Parse an ETS string such as ``"Tz(L1) Rz(q1) Ry(-90deg)"``.

    Joint variables ``q1 … qN`` must each appear once, in order; ``-qN`` is a flipped
    joint. `resolve(name, column)` maps named constants to sympy expressions.
    """
    file, line = where

    def fail(message: str, col: int) -> ModelError:
        return ModelError(message, file, line, col0 + col if line is not None else col)

    def no_names(name: str, col: int) -> sp.Expr:
        raise ExprError(f"unknown constant {name!r}: give its value under `parameters:`", col)

    resolve = resolve or no_names
    kinds = PLANAR_KINDS if planar else KINDS
    elements: list[ET] = []
    pos, njoints = 0, 0
    while True:
        while pos < len(text) and text[pos] in _SEPARATORS:
            pos += 1
        if pos >= len(text):
            break
        m = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)\s*\(").match(text, pos)
        if not m:
            bad = re.compile(r"\S+").match(text, pos)
            tok = bad.group(0) if bad else text[pos]
            raise fail(f"unexpected {tok!r} in ETS: expected a transform such as Rz(q1) "
                       f"or Tx(L1)", pos + 1)
        kind = m.group(1)
        if kind not in kinds:
            if planar and kind in KINDS:
                raise fail(f"{kind} is not a planar transform: a planar ETS has only "
                           "Tx, Ty, Rz", pos + 1)
            raise fail(f"unknown ETS transform {kind!r}: expected one of {', '.join(kinds)}",
                       pos + 1)
        depth, end = 1, m.end()
        while end < len(text) and depth:
            depth += {"(": 1, ")": -1}.get(text[end], 0)
            end += 1
        if depth:
            raise fail(f"unbalanced parenthesis: {kind}( is never closed", m.end())
        arg = text[m.end():end - 1]
        jm = re.fullmatch(r"\s*(-?)\s*q(\d+)\s*", arg)
        if jm:
            if not allow_joints:
                raise fail(f"joint variable in {kind}({arg}): base and tool must be constant",
                           m.end() + 1)
            index = int(jm.group(2))
            if index != njoints + 1:
                expected = f"q{njoints + 1}"
                problem = "repeated" if index <= njoints else "out of order"
                raise fail(f"joint variable q{index} is {problem}: expected {expected} "
                           "(joints are numbered q1, q2, … in order)", m.end() + 1)
            elements.append(ET(kind, joint=njoints, flip=bool(jm.group(1))))
            njoints += 1
            if njoints > MAX_JOINTS:
                raise fail(f"more than {MAX_JOINTS} joints: kingen refuses chains this long",
                           m.end() + 1)
        else:
            try:
                value = parse_value(arg, resolve)
            except ExprError as e:
                raise fail(f"{kind}({arg}): {e}", m.end() + e.column) from None
            if value.free_symbols and any(JOINT_NAME.match(s.name) for s in value.free_symbols):
                raise fail(f"{kind}({arg}): a joint variable must stand alone", m.end() + 1)
            elements.append(ET(kind, value))
        pos = end
    return ETS(tuple(elements), planar)


# ---------------------------------------------------------------- model files

def _pose(ctx: _Ctx, node: yaml.Node, what: str, planar: bool,
          resolve: Callable[[str, int], sp.Expr]) -> ETS:
    """A base or tool: an ETS string of constants, or {t: [...], rpy: [...]} / {t, theta}."""
    if isinstance(node, yaml.ScalarNode):
        col = 1 if node.style in ("'", '"') else 0
        return parse_ets(node.value, planar=planar, resolve=resolve, allow_joints=False,
                         where=(ctx.file, node.start_mark.line + 1),
                         col0=node.start_mark.column + col)
    keys = {"t", "theta"} if planar else {"t", "rpy"}
    m = _mapping(ctx, node, what, keys)
    out: list[ET] = []
    if "t" in m:
        tnode = m["t"][1]
        items = _sequence(ctx, tnode, f"{what}.t")
        if len(items) != (2 if planar else 3):
            raise ctx.error(tnode, f"{what}.t must have {2 if planar else 3} numbers")
        for axis, item in zip("xyz", items, strict=False):
            v = _value(ctx, item, f"{what}.t", resolve)
            if v != 0:
                out.append(ET("T" + axis, v))
    if planar and "theta" in m:
        v = _value(ctx, m["theta"][1], f"{what}.theta", resolve)
        if v != 0:
            out.append(ET("Rz", v))
    if not planar and "rpy" in m:
        rnode = m["rpy"][1]
        items = _sequence(ctx, rnode, f"{what}.rpy")
        if len(items) != 3:
            raise ctx.error(rnode, f"{what}.rpy must have 3 angles [roll, pitch, yaw]")
        roll, pitch, yaw = (_value(ctx, i, f"{what}.rpy", resolve) for i in items)
        # R = Rz(yaw) Ry(pitch) Rx(roll), the usual roll-pitch-yaw (ZYX) convention.
        out += [ET(k, v) for k, v in (("Rz", yaw), ("Ry", pitch), ("Rx", roll)) if v != 0]
    return ETS(tuple(out), planar)


def _limits(ctx: _Ctx, node: yaml.Node, what: str) -> tuple[float, float]:
    items = _sequence(ctx, node, what)
    if len(items) != 2:
        raise ctx.error(node, f"{what} must be [lower, upper]")
    lo, hi = (_number(ctx, i, what) for i in items)
    if not lo < hi:
        raise ctx.error(node, f"{what}: lower limit {lo} is not below upper limit {hi}")
    return lo, hi


def load_text(text: str, file: str = "<string>") -> Robot:
    """Load a model from YAML text; errors name `file` and the line."""
    ctx = _Ctx(file)
    if len(text.encode("utf-8", "replace")) > MAX_FILE_BYTES:
        raise ModelError("model file is larger than 1 MiB", file)
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        msg = f"YAML syntax error: {e.problem or e.context}"
        raise ModelError(msg, file, mark.line + 1 if mark else None,
                         mark.column + 1 if mark else None) from None
    except yaml.YAMLError as e:
        raise ModelError(f"YAML error: {e}", file) from None
    if root is None:
        raise ModelError("model file is empty: expected a mapping with `kingen: 1`, `name` "
                         "and `ets` or `dh`", file)
    top = _mapping(ctx, root, "model", TOP_KEYS)

    def need(key: str) -> yaml.Node:
        if key not in top:
            raise ModelError(f"missing required key `{key}`", file, root.start_mark.line + 1)
        return top[key][1]

    version_node = need("kingen")
    if _scalar(ctx, version_node, "kingen") != str(FORMAT_VERSION):
        raise ctx.error(version_node, f"unsupported model format {version_node.value!r}: "
                        f"this kingen reads format {FORMAT_VERSION}")
    name_node = need("name")
    name = _scalar(ctx, name_node, "name")
    if (why := check_identifier(name, "name")) is not None:
        raise ctx.error(name_node, why)
    planar = _bool(ctx, top["planar"][1], "planar") if "planar" in top else False
    meta = {k: _text(ctx, top[k][1], k) for k in ("manufacturer", "description", "units",
                                                  "source") if k in top}

    parameters: dict[sp.Symbol, sp.Expr] = {}
    if "parameters" in top:
        pnode = top["parameters"][1]
        if not isinstance(pnode, yaml.MappingNode):
            raise ctx.error(pnode, "parameters must be a mapping of name: value")
        seen: set[str] = set()
        for key, value in pnode.value:
            pname = _scalar(ctx, key, "parameter name")
            if (why := check_identifier(pname, "parameter name")) is not None:
                raise ctx.error(key, why)
            if JOINT_NAME.match(pname):
                raise ctx.error(key, f"parameter name {pname!r} clashes with a joint variable")
            if pname in seen:
                raise ctx.error(key, f"parameters: duplicate key {pname!r}")
            seen.add(pname)
            parameters[sp.Symbol(pname, real=True)] = _value(ctx, value, f"parameter {pname}")
    by_name = {s.name: s for s in parameters}
    used: set[str] = set()

    def resolve(pname: str, col: int) -> sp.Expr:
        if pname not in by_name:
            known = ", ".join(sorted(by_name)) or "none"
            raise ExprError(f"unknown constant {pname!r}: expected a parameter "
                            f"(defined: {known}), a number or `pi`", col)
        used.add(pname)
        return by_name[pname]

    if ("ets" in top) == ("dh" in top):
        raise ModelError("a model needs exactly one of `ets:` or `dh:`", file,
                         root.start_mark.line + 1)
    links: tuple[DHLink, ...] = ()
    convention = "ets"
    if "ets" in top:
        enode = top["ets"][1]
        text_ets = _scalar(ctx, enode, "ets")
        col = 1 if enode.style in ("'", '"') else 0
        chain = parse_ets(text_ets, planar=planar, resolve=resolve,
                          where=(file, enode.start_mark.line + 1),
                          col0=enode.start_mark.column + col)
        if chain.n == 0:
            raise ctx.error(enode, "the ETS has no joint variable: expected q1, q2, …")
        qlim: tuple[tuple[float, float], ...] = ()
        if "qlim" in top:
            qnode = top["qlim"][1]
            items = _sequence(ctx, qnode, "qlim")
            if len(items) != chain.n:
                raise ctx.error(qnode, f"qlim has {len(items)} entries for {chain.n} joints")
            qlim = tuple(_limits(ctx, i, f"qlim[{k}]") for k, i in enumerate(items))
    else:
        if "qlim" in top:
            raise ctx.error(top["qlim"][0], "qlim: for a DH model give `qlim` per link")
        dh = _mapping(ctx, top["dh"][1], "dh", DH_KEYS)
        if "convention" not in dh or "links" not in dh:
            raise ctx.error(top["dh"][1], "dh needs `convention: standard | modified` "
                            "and `links:`")
        convention = _scalar(ctx, dh["convention"][1], "dh.convention")
        if convention not in ("standard", "modified"):
            raise ctx.error(dh["convention"][1], f"dh.convention must be standard or "
                            f"modified, not {convention!r}")
        link_nodes = _sequence(ctx, dh["links"][1], "dh.links")
        if not link_nodes:
            raise ctx.error(dh["links"][1], "dh.links is empty: expected one entry per link")
        if len(link_nodes) > MAX_JOINTS:
            raise ctx.error(dh["links"][1], f"more than {MAX_JOINTS} links: kingen refuses "
                            "chains this long")
        links = tuple(_dh_link(ctx, node, j, resolve, planar) for j, node in
                      enumerate(link_nodes))
        chain = ETS(tuple(e for j, lk in enumerate(links) for e in lk.ets(j, convention)),
                    planar)
        qlim = ()
        if all(lk.qlim for lk in links):
            qlim = tuple(lk.qlim for lk in links)  # type: ignore[misc]
        elif any(lk.qlim for lk in links):
            raise ctx.error(dh["links"][1], "qlim is given for some links but not all")
    base = _pose(ctx, top["base"][1], "base", planar, resolve) if "base" in top else \
        ETS((), planar)
    tool = _pose(ctx, top["tool"][1], "tool", planar, resolve) if "tool" in top else \
        ETS((), planar)

    configs: dict[str, tuple[sp.Expr, ...]] = {}
    if "configs" in top:
        cnode = top["configs"][1]
        if not isinstance(cnode, yaml.MappingNode):
            raise ctx.error(cnode, "configs must be a mapping of name: [q1, q2, …]")
        for key, value in cnode.value:
            cname = _scalar(ctx, key, "configuration name")
            if (why := check_identifier(cname, "configuration name")) is not None:
                raise ctx.error(key, why)
            if cname in configs:
                raise ctx.error(key, f"configs: duplicate key {cname!r}")
            items = _sequence(ctx, value, f"configs.{cname}")
            if len(items) != chain.n:
                raise ctx.error(value, f"configs.{cname} has {len(items)} values for "
                                f"{chain.n} joints")
            configs[cname] = tuple(_value(ctx, i, f"configs.{cname}") for i in items)

    unused = set(by_name) - used
    if unused:
        pname = sorted(unused)[0]
        key = next(k for k, _ in top["parameters"][1].value if k.value == pname)
        raise ctx.error(key, f"parameter {pname!r} is never used in the model")
    return Robot(name=name, chain=chain, base=base, tool=tool, convention=convention,
                 links=links, parameters=parameters, qlim=qlim, configs=configs,
                 manufacturer=meta.get("manufacturer", ""),
                 description=meta.get("description", ""), units=meta.get("units", "m"),
                 source=meta.get("source", ""), path=file,
                 sha256=hashlib.sha256(text.encode("utf-8")).hexdigest())


def _dh_link(ctx: _Ctx, node: yaml.Node, j: int, resolve: Callable[[str, int], sp.Expr],
             planar: bool) -> DHLink:
    what = f"dh.links[{j}]"
    m = _mapping(ctx, node, what, LINK_KEYS)
    sigma = _scalar(ctx, m["type"][1], f"{what}.type") if "type" in m else "R"
    if sigma not in ("R", "P"):
        raise ctx.error(m["type"][1], f"{what}.type must be R or P, not {sigma!r}")
    joint_field = "theta" if sigma == "R" else "d"
    vals: dict[str, sp.Expr] = {}
    for f in ("theta", "d", "a", "alpha", "offset"):
        if f not in m:
            vals[f] = sp.S.Zero
            continue
        vnode = m[f][1]
        if f == joint_field:
            text = _scalar(ctx, vnode, f"{what}.{f}").strip()
            if text != f"q{j + 1}":
                raise ctx.error(vnode, f"{what}.{f} is the joint variable of a {sigma} link: "
                                f"expected q{j + 1} (or leave it out), not {text!r}; put a "
                                "constant shift in `offset`")
            vals[f] = sp.S.Zero
            continue
        vals[f] = _value(ctx, vnode, f"{what}.{f}", resolve)
    flip = _bool(ctx, m["flip"][1], f"{what}.flip") if "flip" in m else False
    qlim = _limits(ctx, m["qlim"][1], f"{what}.qlim") if "qlim" in m else None
    if planar and (vals["alpha"] != 0 or vals["d"] != 0 or sigma == "P"):
        raise ctx.error(node, f"{what}: a planar DH link needs alpha = 0, d = 0 and a "
                        "revolute joint")
    return DHLink(theta=vals["theta"], d=vals["d"], a=vals["a"], alpha=vals["alpha"],
                  sigma=sigma, offset=vals["offset"], flip=flip, qlim=qlim)


def load(path: str | Path) -> Robot:
    """Load and validate a model file."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as e:
        raise ModelError(f"cannot read model file: {e.strerror}", str(path)) from None
    if len(raw) > MAX_FILE_BYTES:
        raise ModelError("model file is larger than 1 MiB", str(path))
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ModelError(f"model file is not UTF-8 text (byte {e.start})", str(path)) from None
    return load_text(text, str(path))


__all__ = ["load", "load_text", "parse_ets", "check_identifier"]
