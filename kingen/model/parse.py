"""Reading model files (YAML, format 1) and ETS strings into `kingen.model` values.

Every scalar is read as text from the YAML node tree and parsed by `kingen.expr`, so
values keep their exact form (`pi/2`, `-90deg`) and every error can name its line and
column — also inside multi-line (folded, literal or quoted) ETS strings.

Hostile input is bounded before any real work: files over `MAX_FILE_BYTES`, YAML nested
deeper than `MAX_YAML_DEPTH`, YAML aliases and tags, chains of more than `MAX_JOINTS`
joints and ETS strings of more than `MAX_TRANSFORMS` transforms are refused with a
message, as is every non-finite value. Every number (lengths, offsets, angles,
parameters, joint limits, configurations) must be finite with |x| <= 1e6, named constants
substituted (`kingen.model.bounds`). Every problem is one `ModelError`, which the CLI
prints as ``kingen: FILE:LINE[:COL]: error: MESSAGE`` (exit status 2).
"""

from __future__ import annotations

import hashlib
import importlib.resources
import re
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import sympy as sp
import yaml

from . import urdf
from .bounds import check_value
from .errors import ModelError
from .expr import ExprError, parse_value, shorten
from .names import STDLIB_MODULES, check_identifier, check_robot_name
from .snap import decimal_literal, snap_robot
from .values import ET, ETS, KINDS, MAX_JOINTS, PLANAR_KINDS, DHLink, Robot, UrdfSource

FORMAT_VERSION = 1
MAX_TRANSFORMS = 512  # elementary transforms in one ETS string (chain, base or tool)
MAX_FILE_BYTES = 128 * 1024
MAX_YAML_DEPTH = 16
MAX_YAML_ITEMS = 256  # entries in one YAML list or mapping
MAX_TEXT_CHARS = 2000
JOINT_NAME = re.compile(r"q[0-9]+\Z", re.ASCII)
TOP_KEYS = {"kingen", "name", "manufacturer", "description", "units", "source", "planar",
            "parameters", "ets", "dh", "base", "tool", "qlim", "configs", "urdf", "snap",
            "free_joint"}
URDF_KEYS = {"file", "sha256", "base", "tip", "joints"}
DH_KEYS = {"convention", "links"}
LINK_KEYS = {"theta", "d", "a", "alpha", "offset", "type", "flip", "qlim"}

_SEPARATORS = " \t\r\n.*·⊕"
_SPACES = " \t\r\n\x85\u2028\u2029\ufeff"
_BREAKS = "\r\n\x85\u2028\u2029"
_TRANSFORM = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)[ \t]*\(", re.ASCII)
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*", re.ASCII)
_JOINT_ARG = re.compile(r"[ \t\r\n]*(-?)[ \t\r\n]*q([0-9]+)[ \t\r\n]*", re.ASCII)
_ETS_EXAMPLE = "an ETS string such as `Rz(q1) Tx(L1) Rz(q2)`"

Resolver = Callable[[str, int], sp.Expr]


# ---------------------------------------------------------------- YAML with bounds

class _Refused(Exception):
    """A YAML construct kingen does not accept, at `mark`."""

    def __init__(self, message: str, mark: yaml.Mark):
        super().__init__(message)
        self.message = message
        self.mark = mark


class _Bounded:
    """A composer without aliases or tags, and with bounded nesting."""

    _depth = 0

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            raise _Refused("YAML aliases (*name) are not supported in model files: expected "
                           "the value written out", event.start_mark)
        tag = getattr(event, "tag", None)
        if tag is not None:
            tag = shorten(tag.replace("tag:yaml.org,2002:", "!!"))
            raise _Refused(f"YAML tags ({tag}) are not supported in model files: expected a "
                           "plain value", event.start_mark)
        if isinstance(index, int) and index >= MAX_YAML_ITEMS or (
                index is None and isinstance(parent, yaml.MappingNode)
                and len(parent.value) >= MAX_YAML_ITEMS):
            what = "a list" if isinstance(index, int) else "a mapping"
            raise _Refused(f"more than {MAX_YAML_ITEMS} entries in {what}: expected at most "
                           f"{MAX_YAML_ITEMS} (and at most {MAX_JOINTS} joints in a chain)",
                           event.start_mark)
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise _Refused(f"YAML nested more than {MAX_YAML_DEPTH} levels deep: "
                               "expected a model file", event.start_mark)
            return super().compose_node(parent, index)  # type: ignore[misc]
        finally:
            self._depth -= 1


class _Loader(_Bounded, yaml.SafeLoader):
    """SafeLoader, bounded: the reference reader, whose errors kingen reports."""


try:  # libyaml's parser under the same (Python) composer: 5x faster on a model file
    from yaml._yaml import CParser
except ImportError:  # PyYAML built without libyaml
    _CLoader = None
else:
    class _CLoader(_Bounded, yaml.composer.Composer, CParser,
                   yaml.constructor.SafeConstructor, yaml.resolver.Resolver):
        """libyaml's events, the bounded composer (see `_compose` for where)."""

        def __init__(self, stream):
            CParser.__init__(self, stream)
            yaml.composer.Composer.__init__(self)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)


def _line_col(text: str, index: int) -> tuple[int, int]:
    """1-based line and column of `text[index]`, counted as PyYAML counts them."""
    return _advance(text, 0, 0, 0, index)


def _advance(text: str, start: int, line: int, col: int, index: int) -> tuple[int, int]:
    for i in range(start, min(index, len(text))):
        ch = text[i]
        if ch in "\n\x85\u2028\u2029" or (ch == "\r" and text[i + 1:i + 2] != "\n"):
            line, col = line + 1, 0
        elif ch != "\ufeff":
            col += 1
    return line + 1, col + 1


def _has_empty_plain(root: yaml.Node | None) -> bool:
    """Whether the tree has an empty plain scalar (``key:`` with no value), whose mark
    libyaml puts a column or two from PyYAML's."""
    stack = [root] if root is not None else []
    while stack:
        node = stack.pop()
        if isinstance(node, yaml.ScalarNode):
            if node.value == "" and not node.style:
                return True
        elif isinstance(node, yaml.MappingNode):
            stack.extend(x for pair in node.value for x in pair)
        else:
            stack.extend(node.value)
    return False


def _compose(text: str, file: str) -> yaml.Node | None:
    # libyaml where its tree is PyYAML's, marks included (checked on 10,000 mutated model
    # files): not with a BOM (its indices skip it) or tabs (it accepts some PyYAML
    # refuses), nor with an empty value; any error is re-read by PyYAML, which reports it
    if _CLoader is not None and "\ufeff" not in text and "\t" not in text:
        try:
            root = yaml.compose(text, Loader=_CLoader)
        except (yaml.YAMLError, _Refused):
            pass
        else:
            if not _has_empty_plain(root):
                return root
    try:
        return yaml.compose(text, Loader=_Loader)
    except _Refused as e:
        raise ModelError(e.message, file, e.mark.line + 1, e.mark.column + 1) from None
    except yaml.MarkedYAMLError as e:
        mark, context = e.problem_mark, e.context
        problem = e.problem or e.context or "malformed YAML"
        msg = f"YAML syntax error: {problem}"
        cmark = e.context_mark
        if context and cmark is not None and mark is not None:
            if problem.startswith("but "):  # "expected a single document …, but found …"
                msg = f"YAML syntax error: {context}, {problem}"
            elif mark.index >= len(text.rstrip()):  # runs to the end: point at the opening
                msg, mark = f"YAML syntax error: {problem} ({context} here)", cmark
            elif cmark.line != mark.line:
                msg += f" ({context} at line {cmark.line + 1})"
        if "'\\t'" in problem:
            msg += ": expected spaces for indentation, not tabs"
        elif problem.startswith("mapping values are not allowed"):
            msg += ": expected one `key: value` per line (quote values that contain ': ')"
        elif context and "quoted scalar" in context:
            msg += ": expected the closing quote"
        elif "expected" not in msg:
            msg += ": expected well-formed YAML"
        line, col = (mark.line + 1, mark.column + 1) if mark is not None else (1, None)
        raise ModelError(" ".join(msg.split()), file, line, col) from None
    except yaml.reader.ReaderError as e:
        ch = e.character if isinstance(e.character, str) else chr(e.character)
        line, col = _line_col(text, e.position)
        raise ModelError(f"control character U+{ord(ch):04X} is not allowed in a model "
                         "file: expected printable text", file, line, col) from None
    except yaml.YAMLError as e:
        raise ModelError(f"YAML error: {' '.join(str(e).split())}", file, 1) from None


# ---------------------------------------------------------------- YAML node helpers

class _Ctx:
    """Where we are: the file name and its text, for error messages."""

    def __init__(self, file: str, text: str):
        self.file = file
        self.text = text

    def where(self, node: yaml.Node, offset: int | None = None) -> tuple[int, int]:
        """1-based line and column of `node`, or of character `offset` of its value."""
        mark = node.start_mark
        index = mark.index
        if offset is not None and isinstance(node, yaml.ScalarNode):
            index = self._source_index(node, offset)
        return _advance(self.text, mark.index, mark.line, mark.column, index)

    def _source_index(self, node: yaml.ScalarNode, offset: int) -> int:
        """Where character `offset` of the scalar's value is in the file.

        Folding (plain, `>`), indentation (`|`, `>`) and quoting change whitespace and
        escapes only, so the value's n-th non-blank character is the source's n-th
        non-blank content character.
        """
        value = node.value
        n = sum(1 for ch in value[:offset] if ch not in _SPACES)
        at_char = offset < len(value) and value[offset] not in _SPACES
        positions = self._content_positions(node)
        if at_char and n < len(positions):
            return positions[n]
        if 0 < n <= len(positions):
            return positions[n - 1] + 1
        return node.start_mark.index + (1 if node.style in ("'", '"') else 0)

    def _content_positions(self, node: yaml.ScalarNode) -> list[int]:
        text, style = self.text, node.style
        i, end = node.start_mark.index, min(node.end_mark.index, len(self.text))
        if style in ("|", ">"):
            while i < end and text[i] not in _BREAKS:  # the header: `>-`, `|2 # comment`
                i += 1
        elif style in ("'", '"'):
            i, end = i + 1, end - 1
        out: list[int] = []
        while i < end:
            ch = text[i]
            if style == "'" and ch == "'":  # '' is one quote
                out.append(i)
                i += 2
            elif style == '"' and ch == "\\":
                nxt = text[i + 1:i + 2]
                if nxt and nxt in _BREAKS or nxt in ("t", "\t", "n", "r", " ", "N", "L", "P"):
                    i += 2  # an escaped line break or an escape that decodes to a blank
                    continue
                out.append(i)
                i += {"x": 4, "u": 6, "U": 10}.get(nxt, 2)
            else:
                if ch not in _SPACES:
                    out.append(i)
                i += 1
        return out

    def error(self, node: yaml.Node | None, message: str,
              offset: int | None = None) -> ModelError:
        if node is None:
            return ModelError(message, self.file)
        line, col = self.where(node, offset)
        return ModelError(message, self.file, line, col)


def _kind(node: yaml.Node) -> str:
    return {yaml.SequenceNode: "a list", yaml.MappingNode: "a mapping"}.get(
        type(node), "a single value")


def _mapping(ctx: _Ctx, node: yaml.Node, what: str, allowed: set[str],
             expected: str = "a mapping (key: value)") -> dict[str, tuple]:
    if not isinstance(node, yaml.MappingNode):
        raise ctx.error(node, f"{what} must be {expected}, not {_kind(node)}")
    out: dict[str, tuple] = {}
    for key, value in node.value:
        if not isinstance(key, yaml.ScalarNode):
            raise ctx.error(key, f"{what}: keys must be plain names, not {_kind(key)}")
        if key.value in out:
            raise ctx.error(key, f"{what}: duplicate key {shorten(key.value)!r}: expected "
                            "each key once")
        if key.value not in allowed:
            raise ctx.error(key, f"{what}: unknown key {shorten(key.value)!r}: expected one "
                            "of " + ", ".join(sorted(allowed)))
        out[key.value] = (key, value)
    return out


def _scalar(ctx: _Ctx, node: yaml.Node, what: str, expected: str = "a single value") -> str:
    if not isinstance(node, yaml.ScalarNode):
        raise ctx.error(node, f"{what} must be {expected}, not {_kind(node)}")
    return node.value


def _sequence(ctx: _Ctx, node: yaml.Node, what: str, expected: str = "a list") -> list:
    if not isinstance(node, yaml.SequenceNode):
        got = "nothing" if isinstance(node, yaml.ScalarNode) and node.value == "" else \
            _kind(node)
        raise ctx.error(node, f"{what} must be {expected}, not {got}")
    return list(node.value)


def free_joint_error(structure: str, planar: bool, ks: list[int], what: str) -> str | None:
    """Why the 1-based joints `ks` cannot be the free joints of an arm of `structure`
    (None if they can): one revolute joint of a spatial 7-joint arm, or two distinct
    joints of a spatial 8-joint arm (the 6-joint chain left is solved in closed form)."""
    n = len(structure)
    if n not in (7, 8) or planar:
        return (f"{what} is for spatial 7-joint arms (one free joint) and 8-joint arms "
                f"(two); this model has {n} joints{' (planar)' if planar else ''}")
    if len(ks) != n - 6 or len(set(ks)) != len(ks):
        count = "one joint" if n == 7 else "two distinct joints"
        article = "an" if n == 8 else "a"
        return (f"{what} of {article} {n}-joint arm names {count}, not "
                f"{', '.join(map(str, ks))}")
    if n == 7 and structure[ks[0] - 1] != "R":
        return f"{what} {ks[0]} is prismatic: expected a revolute joint"
    return None


def _bool(ctx: _Ctx, node: yaml.Node, what: str) -> bool:
    text = _scalar(ctx, node, what, "true or false").lower()
    if text in ("true", "yes", "on"):
        return True
    if text in ("false", "no", "off"):
        return False
    raise ctx.error(node, f"{what} must be true or false, not {shorten(node.value)!r}")


def _text(ctx: _Ctx, node: yaml.Node, what: str) -> str:
    value = _scalar(ctx, node, what, "text")
    if len(value) > MAX_TEXT_CHARS:
        raise ctx.error(node, f"{what} is longer than {MAX_TEXT_CHARS} characters: expected "
                        "a short text")
    return value


def _no_names(name: str, col: int) -> sp.Expr:
    if JOINT_NAME.match(name):
        raise ExprError(f"joint variable {name} cannot appear here: expected a constant "
                        "(a number or `pi`)", col)
    raise ExprError(f"unknown name {shorten(name)!r}: expected a number, `pi` or `Ndeg`", col)


def _value(ctx: _Ctx, node: yaml.Node, what: str, resolve: Resolver | None = None,
           values: dict[sp.Symbol, sp.Expr] | None = None) -> sp.Expr:
    text = _scalar(ctx, node, what, "a number")
    try:
        return check_value(parse_value(text, resolve or _no_names), values, 1)
    except ExprError as e:
        raise ctx.error(node, f"{what}: {e}", e.column - 1) from None


def _written(node: yaml.Node) -> str | None:
    """The scalar `node` as written if it is one decimal number (for snapping by its
    digits, `kingen.model.snap`), else None."""
    return decimal_literal(node.value) if isinstance(node, yaml.ScalarNode) else None


def _number(ctx: _Ctx, node: yaml.Node, what: str) -> float:
    return float(_value(ctx, node, what))


# ---------------------------------------------------------------- ETS strings

def parse_ets(text: str, *, planar: bool = False, resolve: Resolver | None = None,
              allow_joints: bool = True, where: tuple[str | None, int | None] = (None, None),
              col0: int = 0, locate: Callable[[int], tuple[int, int]] | None = None,
              values: dict[sp.Symbol, sp.Expr] | None = None) -> ETS:
    """Parse an ETS string such as ``"Tz(L1) Rz(q1) Ry(-90deg)"``.

    Joint variables ``q1 … qN`` must each appear once, in order; ``-qN`` is a flipped
    joint. `resolve(name, column)` maps named constants to sympy expressions, and
    `values` (symbol → value) lets constants be checked for finiteness. Errors name
    ``where = (file, line)`` with column `col0` + the offset in `text`, or — given
    `locate(offset) -> (line, column)` — the position `locate` finds.
    """
    file, line = where

    def fail(message: str, offset: int) -> ModelError:
        if locate is not None:
            ln, col = locate(offset)
            return ModelError(message, file, ln, col)
        return ModelError(message, file, line, col0 + offset + 1)

    def lookup(name: str, col: int) -> sp.Expr:
        if JOINT_NAME.match(name):
            raise ExprError(f"joint variable {name} must stand alone in its transform, e.g. "
                            f"Rz({name}) or Rz(-{name}): expected constants in a transform "
                            "of their own", col)
        if resolve is None:
            raise ExprError(f"unknown constant {shorten(name)!r}: give its value under "
                            "`parameters:`", col)
        return resolve(name, col)

    kinds = PLANAR_KINDS if planar else KINDS
    elements: list[ET] = []
    pos, njoints = 0, 0
    while True:
        while pos < len(text) and text[pos] in _SEPARATORS:
            pos += 1
        if pos >= len(text):
            break
        if len(elements) >= MAX_TRANSFORMS:
            raise fail(f"more than {MAX_TRANSFORMS} elementary transforms: expected at most "
                       f"{MAX_TRANSFORMS} in one ETS string", pos)
        m = _TRANSFORM.match(text, pos)
        if not m:
            if text[pos] == ")":
                raise fail("unbalanced parenthesis: ')' without a matching '('", pos)
            word = _WORD.match(text, pos)
            if word and word.group(0) in KINDS:
                raise fail(f"{word.group(0)} must be followed by its argument in "
                           f"parentheses: expected e.g. {word.group(0)}(q1)", pos)
            bad = re.compile(r"[^ \t\r\n]+").match(text, pos)
            tok = shorten(bad.group(0) if bad else text[pos], 20)
            raise fail(f"unexpected {tok!r} in ETS: expected a transform such as Rz(q1) "
                       f"or Tx(L1)", pos)
        kind = m.group(1)
        if kind not in kinds:
            if planar and kind in KINDS:
                raise fail(f"{kind} is not a planar transform: expected Tx, Ty or Rz (the "
                           "model is planar)", pos)
            hint = f" (did you mean {kind.capitalize()}?)" if kind.capitalize() in kinds else ""
            raise fail(f"unknown ETS transform {shorten(kind, 20)!r}: expected one of "
                       f"{', '.join(kinds)}{hint}", pos)
        depth, end = 1, m.end()
        while end < len(text) and depth:
            depth += {"(": 1, ")": -1}.get(text[end], 0)
            end += 1
        if depth:
            raise fail(f"unbalanced parenthesis: {kind}( is never closed: expected `)`",
                       m.end() - 1)
        arg = text[m.end():end - 1]
        jm = _JOINT_ARG.fullmatch(arg)
        if jm:
            qpos = m.end() + arg.index("q")
            if not allow_joints:
                raise fail(f"joint variable in {kind}({arg.strip()}): expected constants "
                           "only (base and tool are fixed)", qpos)
            digits, expected = jm.group(2), njoints + 1
            if digits != str(expected):
                if len(digits) < 7 and digits[0] != "0" and int(digits) <= njoints:
                    problem = "repeated"
                elif digits[0] == "0":
                    problem = "not a valid joint number"
                else:
                    problem = "out of order"
                raise fail(f"joint variable q{shorten(digits, 12)} is {problem}: expected "
                           f"q{expected} (joints are numbered q1, q2, … in order)", qpos)
            if njoints >= MAX_JOINTS:
                raise fail(f"more than {MAX_JOINTS} joints: expected at most {MAX_JOINTS} "
                           "(kingen refuses longer chains)", qpos)
            elements.append(ET(kind, joint=njoints, flip=bool(jm.group(1))))
            njoints += 1
        else:
            shown = f"{kind}({shorten(arg.strip(), 30)})"
            try:
                value = parse_value(arg, lookup)
            except ExprError as e:
                raise fail(f"{shown}: {e}", m.end() + e.column - 1) from None
            try:
                check_value(value, values, 1)
            except ExprError as e:
                raise fail(f"{shown}: {e}", m.end() + len(arg) - len(arg.lstrip())) from None
            elements.append(ET(kind, value, written=decimal_literal(arg)))
        pos = end
    return ETS(tuple(elements), planar)


def _ets_node(ctx: _Ctx, node: yaml.Node, what: str, planar: bool, resolve: Resolver,
              values: dict[sp.Symbol, sp.Expr], allow_joints: bool) -> ETS:
    text = _scalar(ctx, node, what, _ETS_EXAMPLE)
    return parse_ets(text, planar=planar, resolve=resolve, allow_joints=allow_joints,
                     where=(ctx.file, None), locate=lambda k: ctx.where(node, k),
                     values=values)


# ---------------------------------------------------------------- model files

def _pose(ctx: _Ctx, node: yaml.Node, what: str, planar: bool, resolve: Resolver,
          values: dict[sp.Symbol, sp.Expr]) -> ETS:
    """A base or tool: an ETS string of constants, or {t: [...], rpy: [...]} / {t, theta}."""
    n = 2 if planar else 3
    form = "{t: [x, y], theta: angle}" if planar else "{t: [x, y, z], rpy: [roll, pitch, yaw]}"
    if isinstance(node, yaml.ScalarNode):
        return _ets_node(ctx, node, what, planar, resolve, values, allow_joints=False)
    keys = {"t", "theta"} if planar else {"t", "rpy"}
    m = _mapping(ctx, node, what, keys, f"an ETS string of constants or {form}")
    out: list[ET] = []
    if "t" in m:
        tkey, tnode = m["t"]
        items = _sequence(ctx, tnode, f"{what}.t", f"a list of {n} numbers")
        if len(items) != n:
            raise ctx.error(tkey, f"{what}.t has {len(items)} values: expected {n} numbers "
                            f"[{', '.join('xyz'[:n])}]")
        for axis, item in zip("xyz", items, strict=False):
            v = _value(ctx, item, f"{what}.t", resolve, values)
            if v != 0:
                out.append(ET("T" + axis, v))
    if planar and "theta" in m:
        v = _value(ctx, m["theta"][1], f"{what}.theta", resolve, values)
        if v != 0:
            out.append(ET("Rz", v, written=_written(m["theta"][1])))
    if not planar and "rpy" in m:
        rkey, rnode = m["rpy"]
        items = _sequence(ctx, rnode, f"{what}.rpy", "a list of 3 angles")
        if len(items) != 3:
            raise ctx.error(rkey, f"{what}.rpy has {len(items)} values: expected 3 angles "
                            "[roll, pitch, yaw]")
        roll, pitch, yaw = (_value(ctx, i, f"{what}.rpy", resolve, values) for i in items)
        texts = [_written(i) for i in items]
        # R = Rz(yaw) Ry(pitch) Rx(roll), the usual roll-pitch-yaw (ZYX) convention.
        out += [ET(k, v, written=w) for k, v, w in (("Rz", yaw, texts[2]),
                                                     ("Ry", pitch, texts[1]),
                                                     ("Rx", roll, texts[0])) if v != 0]
    return ETS(tuple(out), planar)


def _limits(ctx: _Ctx, node: yaml.Node, what: str) -> tuple[float, float]:
    items = _sequence(ctx, node, what, "a pair [lower, upper]")
    if len(items) != 2:
        raise ctx.error(node, f"{what} has {len(items)} values: expected a pair "
                        "[lower, upper]")
    lo, hi = (_number(ctx, i, what) for i in items)
    if not lo < hi:
        raise ctx.error(node, f"{what}: lower limit {lo:g} is not below upper limit {hi:g}: "
                        "expected [lower, upper] with lower < upper")
    return lo, hi


def load_text(text: str, file: str = "<string>", *, snap: bool = True) -> Robot:
    """Load a model from YAML (or URDF) text; errors name `file`, the line and the
    column. Decimal angles are read as exact (`kingen.model.snap`) unless `snap` is
    false or the model says `snap: false`."""
    if text.lstrip()[:1] == "<":
        return urdf.to_robot(urdf.read_tree(text.encode("utf-8"), file), snap=snap)
    if len(text) > MAX_FILE_BYTES or len(text.encode("utf-8", "replace")) > MAX_FILE_BYTES:
        raise ModelError(f"model file is larger than {MAX_FILE_BYTES // 1024} KiB: expected "
                         "a model file (a few KiB)", file, 1)
    ctx = _Ctx(file, text)
    root = _compose(text, file)
    if root is None:
        raise ModelError("model file is empty: expected a mapping with `kingen: 1`, `name` "
                         "and `ets:` or `dh:`", file, 1)
    top = _mapping(ctx, root, "the model", TOP_KEYS,
                   "a mapping of keys (`kingen: 1`, `name: …`, `ets:` or `dh:`, …)")
    root_line = root.start_mark.line + 1
    hints = {"kingen": "`kingen: 1` (the format version)", "name": "`name: <identifier>`"}

    def need(key: str) -> yaml.Node:
        if key not in top:
            raise ModelError(f"missing required key `{key}`: expected {hints[key]}", file,
                             root_line)
        return top[key][1]

    version_node = need("kingen")
    version = _scalar(ctx, version_node, "kingen", f"the format version {FORMAT_VERSION}")
    if version != str(FORMAT_VERSION):
        raise ctx.error(version_node, f"unsupported model format {shorten(version)!r}: "
                        f"expected `kingen: {FORMAT_VERSION}`")
    name_node = need("name")
    name = _scalar(ctx, name_node, "name", "an identifier")
    if (why := check_robot_name(name)) is not None:
        raise ctx.error(name_node, why)
    planar = _bool(ctx, top["planar"][1], "planar") if "planar" in top else False
    meta = {k: _text(ctx, top[k][1], k) for k in ("manufacturer", "description", "units",
                                                  "source") if k in top}

    parameters: dict[sp.Symbol, sp.Expr] = {}
    key_nodes: dict[str, yaml.Node] = {}
    if "parameters" in top:
        pnode = top["parameters"][1]
        if not isinstance(pnode, yaml.MappingNode):
            raise ctx.error(pnode, f"parameters must be a mapping of name: value, not "
                            f"{_kind(pnode)}")
        for key, value in pnode.value:
            pname = _scalar(ctx, key, "parameter name", "a name")
            if (why := check_identifier(pname, "parameter name")) is not None:
                raise ctx.error(key, why)
            if JOINT_NAME.match(pname):
                raise ctx.error(key, f"parameter name {pname!r} clashes with a joint "
                                "variable: expected another name")
            if pname.lower() in ("inf", "infinity", "nan"):
                raise ctx.error(key, f"parameter name {pname!r} is reserved for non-finite "
                                "numbers: expected another name")
            if pname in key_nodes:
                raise ctx.error(key, f"parameters: duplicate key {pname!r}: expected each "
                                "parameter once")
            key_nodes[pname] = key
            parameters[sp.Symbol(pname, real=True)] = _value(ctx, value,
                                                             f"parameter {pname}")
    by_name = {s.name: s for s in parameters}
    used: set[str] = set()

    def resolve(pname: str, col: int) -> sp.Expr:
        if pname not in by_name:
            if JOINT_NAME.match(pname):
                raise ExprError(f"joint variable {pname} cannot appear here: expected a "
                                "constant", col)
            known = ", ".join(sorted(by_name)[:10]) + (", …" if len(by_name) > 10 else "")
            raise ExprError(f"unknown constant {shorten(pname)!r}: expected a number, `pi` "
                            f"or a name defined under `parameters:` (defined: "
                            f"{known or 'none'})", col)
        used.add(pname)
        return by_name[pname]

    if "ets" in top and "dh" in top:
        later = max(top["ets"][0], top["dh"][0], key=lambda k: k.start_mark.index)
        raise ctx.error(later, "both `ets:` and `dh:` given: expected exactly one of them")
    if "ets" not in top and "dh" not in top:
        raise ModelError("missing the kinematic chain: expected `ets:` (an ETS string) or "
                         "`dh:` (a DH table)", file, root_line)
    links: tuple[DHLink, ...] = ()
    convention = "ets"
    qlim: tuple[tuple[float, float] | None, ...] = ()
    if "ets" in top:
        enode = top["ets"][1]
        text_ets = _scalar(ctx, enode, "ets", _ETS_EXAMPLE)
        if not text_ets.strip():
            raise ctx.error(enode, f"ets is empty: expected {_ETS_EXAMPLE}")
        chain = _ets_node(ctx, enode, "ets", planar, resolve, parameters, allow_joints=True)
        if chain.n == 0:
            raise ctx.error(enode, "the ETS has no joint variable: expected at least one "
                            "joint, q1, q2, …")
        if "qlim" in top:
            qkey, qnode = top["qlim"]
            items = _sequence(ctx, qnode, "qlim", "a list of [lower, upper] pairs")
            if len(items) != chain.n:
                raise ctx.error(qkey, f"qlim has {len(items)} entries for {chain.n} joints: "
                                f"expected {chain.n} [lower, upper] pairs")
            # null (or ~): an unlimited joint, e.g. a URDF's continuous joint
            qlim = tuple(None if isinstance(i, yaml.ScalarNode) and i.value in ("null", "~")
                         else _limits(ctx, i, f"qlim[{k}]") for k, i in enumerate(items))
    else:
        if "qlim" in top:
            raise ctx.error(top["qlim"][0], "qlim: a DH model gives `qlim` per link: expected "
                            "qlim inside each entry of dh.links")
        dhkey, dhnode = top["dh"]
        dh = _mapping(ctx, dhnode, "dh", DH_KEYS,
                      "a mapping with `convention:` and `links:`")
        for k in ("convention", "links"):
            if k not in dh:
                raise ctx.error(dhkey, f"dh has no `{k}`: expected `convention: standard | "
                                "modified` and `links:`")
        convention = _scalar(ctx, dh["convention"][1], "dh.convention", "standard or modified")
        if convention not in ("standard", "modified"):
            raise ctx.error(dh["convention"][1], f"dh.convention must be standard or "
                            f"modified, not {shorten(convention)!r}")
        lkey, lnode = dh["links"]
        link_nodes = _sequence(ctx, lnode, "dh.links", "a list with one entry per link")
        if not link_nodes:
            raise ctx.error(lkey, "dh.links is empty: expected one entry per link")
        if len(link_nodes) > MAX_JOINTS:
            raise ctx.error(link_nodes[MAX_JOINTS], f"dh.links has {len(link_nodes)} links: "
                            f"expected at most {MAX_JOINTS} (kingen refuses longer chains)")
        parsed = [_dh_link(ctx, node, j, resolve, parameters, planar)
                  for j, node in enumerate(link_nodes)]
        links = tuple(lk for lk, _ in parsed)
        chain = ETS(tuple(e for j, lk in enumerate(links) for e in lk.ets(j, convention)),
                    planar)
        # a link without qlim is an unlimited joint (as in roboticstoolbox models)
        if any(lim is not None for _, lim in parsed):
            qlim = tuple(lim for _, lim in parsed)
    base = _pose(ctx, top["base"][1], "base", planar, resolve, parameters) \
        if "base" in top else ETS((), planar)
    tool = _pose(ctx, top["tool"][1], "tool", planar, resolve, parameters) \
        if "tool" in top else ETS((), planar)

    configs: dict[str, tuple[sp.Expr, ...]] = {}
    if "configs" in top:
        cnode = top["configs"][1]
        if not isinstance(cnode, yaml.MappingNode):
            raise ctx.error(cnode, f"configs must be a mapping of name: [q1, q2, …], not "
                            f"{_kind(cnode)}")
        for key, value in cnode.value:
            cname = _scalar(ctx, key, "configuration name", "a name")
            if (why := check_identifier(cname, "configuration name")) is not None:
                raise ctx.error(key, why)
            if cname in configs:
                raise ctx.error(key, f"configs: duplicate key {cname!r}: expected each "
                                "configuration once")
            items = _sequence(ctx, value, f"configs.{cname}",
                              f"a list of {chain.n} joint values")
            if len(items) != chain.n:
                raise ctx.error(key, f"configs.{cname} has {len(items)} values for "
                                f"{chain.n} joints: expected {chain.n}")
            configs[cname] = tuple(_value(ctx, v, f"configs.{cname}[{k}]")
                                   for k, v in enumerate(items))

    free_joint = None
    if "free_joint" in top:  # 1-based in the file, like the CLI's --free-joint
        fnode = top["free_joint"][1]
        expected = f"a joint number 1 … {chain.n}, or a list of two"
        nodes = (_sequence(ctx, fnode, "free_joint", expected)
                 if isinstance(fnode, yaml.SequenceNode) else [fnode])
        ks = []
        for node in nodes:
            raw = _scalar(ctx, node, "free_joint", expected)
            if not re.fullmatch(r"[0-9]+", raw) or not 1 <= int(raw) <= chain.n:
                raise ctx.error(node, f"free_joint must be a joint number 1 … {chain.n}, "
                                f"not {shorten(raw)!r}")
            ks.append(int(raw))
        why = free_joint_error(chain.structure, planar, ks, "free_joint")
        if why is not None:
            raise ctx.error(fnode, why)
        free_joint = tuple(sorted(k - 1 for k in ks))
    source = _urdf_source(ctx, top["urdf"][1], chain.n) if "urdf" in top else None
    if "snap" in top:
        snap = snap and _bool(ctx, top["snap"][1], "snap")
        if source is not None:
            source = replace(source, snap=snap)

    unused = [p for p in key_nodes if p not in used]
    if unused:
        raise ctx.error(key_nodes[unused[0]], f"parameter {unused[0]!r} is never used in the "
                        "model: expected every parameter to appear in the chain, base or tool")
    robot = Robot(name=name, chain=chain, base=base, tool=tool, convention=convention,
                  links=links, parameters=parameters, qlim=qlim, configs=configs,
                  manufacturer=meta.get("manufacturer", ""),
                  description=meta.get("description", ""), units=meta.get("units", "m"),
                  source=meta.get("source", ""), path=file,
                  sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(), urdf=source,
                  free_joint=free_joint)
    return snap_robot(robot) if snap else robot


def _urdf_source(ctx: _Ctx, node: yaml.Node, n: int) -> UrdfSource:
    """The `urdf:` provenance of an imported model: file, sha256, base, tip, joints."""
    m = _mapping(ctx, node, "urdf", URDF_KEYS,
                 "a mapping with file, sha256, base, tip and joints (as `kingen import` "
                 "writes it)")
    for k in sorted(URDF_KEYS):
        if k not in m:
            raise ctx.error(node, f"urdf has no `{k}`: expected file, sha256, base, tip and "
                            "joints")
    fields = {k: _text(ctx, m[k][1], f"urdf.{k}") for k in ("file", "sha256", "base", "tip")}
    if not re.fullmatch(r"[0-9a-f]{64}", fields["sha256"]):
        raise ctx.error(m["sha256"][1], "urdf.sha256 must be 64 hexadecimal digits (the "
                        "SHA-256 of the URDF file)")
    jkey, jnode = m["joints"]
    items = _sequence(ctx, jnode, "urdf.joints", "a list of joint names")
    if len(items) != n:
        raise ctx.error(jkey, f"urdf.joints has {len(items)} names for {n} joints: expected "
                        f"{n}")
    joints = tuple(_text(ctx, i, "urdf.joints") for i in items)
    return UrdfSource(fields["file"], fields["sha256"], fields["base"], fields["tip"], joints)


def _dh_link(ctx: _Ctx, node: yaml.Node, j: int, resolve: Resolver,
             values: dict[sp.Symbol, sp.Expr], planar: bool
             ) -> tuple[DHLink, tuple[float, float] | None]:
    """One link of a DH table, and its joint limits (None: unlimited)."""
    what = f"dh.links[{j}]"
    m = _mapping(ctx, node, what, LINK_KEYS,
                 "a mapping such as {theta: q1, d: 0, a: 0.5, alpha: pi/2}")
    sigma = _scalar(ctx, m["type"][1], f"{what}.type", "R or P") if "type" in m else "R"
    if sigma not in ("R", "P"):
        raise ctx.error(m["type"][1], f"{what}.type must be R or P, not {shorten(sigma)!r}")
    joint_field = "theta" if sigma == "R" else "d"
    vals: dict[str, sp.Expr] = {}
    written: list[tuple[str, str]] = []
    for f in ("theta", "d", "a", "alpha", "offset"):
        if f not in m:
            vals[f] = sp.S.Zero
            continue
        vnode = m[f][1]
        if f == joint_field:
            text = _scalar(ctx, vnode, f"{what}.{f}", f"q{j + 1}").strip()
            if text != f"q{j + 1}":
                joint = "revolute" if sigma == "R" else "prismatic"
                raise ctx.error(vnode, f"{what}.{f} is the joint variable of a {joint} link: "
                                f"expected q{j + 1} (or leave it out), not "
                                f"{shorten(text)!r}; put a constant shift in `offset` and a "
                                "reversed joint in `flip: true`")
            vals[f] = sp.S.Zero
            continue
        vals[f] = _value(ctx, vnode, f"{what}.{f}", resolve, values)
        if (w := _written(vnode)) is not None:
            written.append((f, w))
    flip = _bool(ctx, m["flip"][1], f"{what}.flip") if "flip" in m else False
    qlim = _limits(ctx, m["qlim"][1], f"{what}.qlim") if "qlim" in m else None
    if planar and (vals["alpha"] != 0 or vals["d"] != 0 or sigma == "P"):
        raise ctx.error(node, f"{what} is not a planar link: expected alpha = 0, d = 0 and "
                        "type R in a planar model")
    return DHLink(theta=vals["theta"], d=vals["d"], a=vals["a"], alpha=vals["alpha"],
                  sigma=sigma, offset=vals["offset"], flip=flip, written=tuple(written)), qlim


def shipped_models() -> list[str]:
    """The names of the models kingen ships (`kingen.load(name)` finds them)."""
    root = importlib.resources.files("kingen.models")
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def shipped_model(name: str) -> Path | None:
    """The path of the shipped model `name`, or None."""
    root = importlib.resources.files("kingen.models")
    p = root / f"{name}.yaml"
    return Path(str(p)) if p.is_file() else None


def load(path: str | Path, base: str | None = None, tip: str | None = None,
         name: str | None = None, snap: bool = True) -> Robot:
    """Load and validate a model file — or a model kingen ships, by name (`"puma560"`,
    see `shipped_models`): YAML, or a URDF (``.urdf``) whose chain runs from
    link `base` (default: the root) to `tip` (default: the one leaf), named `name`
    (default: the URDF's robot name). Decimal angles are read as exact unless `snap`
    is false (see `kingen.model.snap`)."""
    file = str(path)
    if not Path(path).exists() and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", file):
        shipped = shipped_model(file)  # a name: one of the models kingen ships
        if shipped is not None:
            return load(shipped, base, tip, name, snap)
    if urdf.is_urdf(file):
        return urdf.load_urdf(path, base, tip, name, snap)
    given = [f"--{k}" for k, v in (("base", base), ("tip", tip), ("name", name)) if v]
    if given:
        raise ModelError(f"{', '.join(given)} select a chain of a URDF: expected a .urdf file "
                         "(a YAML model names its chain itself)", file)
    try:
        with Path(path).open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise ModelError(f"cannot read model file: {e.strerror or e}", file) from None
    if len(raw) > MAX_FILE_BYTES:
        raise ModelError(f"model file is larger than {MAX_FILE_BYTES // 1024} KiB: expected "
                         "a model file (a few KiB)", file, 1)
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise ModelError("model file is UTF-16 text: expected UTF-8", file, 1, 1)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw.count(b"\n", 0, e.start) + 1
        col = e.start - (raw.rfind(b"\n", 0, e.start) + 1) + 1
        raise ModelError(f"model file is not UTF-8 text: byte 0x{raw[e.start]:02x} cannot be "
                         "decoded: expected UTF-8", file, line, col) from None
    return load_text(text, file, snap=snap)


__all__ = ["load", "load_text", "parse_ets", "check_identifier", "check_robot_name",
           "STDLIB_MODULES", "MAX_JOINTS",
           "MAX_TRANSFORMS", "MAX_FILE_BYTES"]
