"""Reading URDF robot descriptions into `kingen.model` values.

The chain from a base link to a tip link becomes one ETS. Each joint on it contributes,
in URDF order, its origin — ``Tx(x) Ty(y) Tz(z) Rz(yaw) Ry(pitch) Rx(roll)`` (URDF's
roll-pitch-yaw is R = Rz(y)·Ry(p)·Rx(r)) — then its motion: ``Rz(q)`` / ``Tz(q)`` for an
axis along ±z (``-q`` for -z; likewise x and y), and for any other unit axis ``a``
``Rz(φ) Ry(θ) Rz(q) Ry(-θ) Rz(-φ)`` with ``Rz(φ) Ry(θ) ẑ = a``. Fixed joints contribute
their origin only; continuous joints are unlimited revolute joints.

Exactness: angles (rpy, and the axis angles θ and φ) within `SNAP_TOLERANCE` of a
multiple of π/12, or rpy written as one rounded to at least 4 decimal places (``1.5708``,
``3.14159``: `kingen.model.snap`), become that exact multiple, and direction cosines
within `SNAP_TOLERANCE` of 0 or ±1 become 0 or ±1, unless ``snap=False``. What was
snapped is listed in `Robot.snaps`.

Parsing uses the standard library's expat with every document type declaration refused
(so no entity expansion, internal or external, and no file is ever read but this one);
files over `MAX_URDF_BYTES` are refused before parsing. Every problem is one located
`ModelError` naming the file, line, column and element.
"""

from __future__ import annotations

import hashlib
import math
import re
import xml.parsers.expat as expat
from dataclasses import dataclass, field
from pathlib import Path

import sympy as sp

from .bounds import MAX_MAGNITUDE
from .errors import ModelError
from .expr import shorten
from .names import check_robot_name
from .snap import snap_angle, snap_cosine
from .values import ET, ETS, MAX_JOINTS, Robot, Snap, UrdfSource

MAX_URDF_BYTES = 4 * 1024 * 1024  # the largest URDF in example-robot-data is ~0.3 MiB
MAX_ELEMENTS = 200_000
MAX_DEPTH = 64
MOVABLE = {"revolute": "R", "continuous": "R", "prismatic": "P"}
KNOWN_TYPES = set(MOVABLE) | {"fixed", "floating", "planar"}
_NUMBER = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?\Z", re.ASCII)


@dataclass
class Element:
    """One XML element: its tag, attributes, children and where it starts (1-based)."""

    tag: str
    attrs: dict[str, str]
    line: int
    column: int
    children: list[Element] = field(default_factory=list)

    def find(self, tag: str) -> Element | None:
        return next((c for c in self.children if c.tag == tag), None)


@dataclass(frozen=True)
class UrdfJoint:
    """A URDF joint with its literal values (floats as written): origin xyz and rpy,
    unit axis, limits; `line` is where its element starts; `rpy_written` the rpy as the
    file writes them (their digits say how precisely, `kingen.model.snap`)."""

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float | None
    upper: float | None
    mimic: str | None
    line: int
    rpy_written: tuple[str, str, str] = ("0", "0", "0")


@dataclass
class UrdfTree:
    """The links and joints of a URDF (its kinematic tree)."""

    name: str
    file: str
    sha256: str
    links: dict[str, int]  # name → line
    joints: list[UrdfJoint]

    def parent_joint(self) -> dict[str, UrdfJoint]:
        return {j.child: j for j in self.joints}

    def roots(self) -> list[str]:
        children = {j.child for j in self.joints}
        return [name for name in self.links if name not in children]

    def leaves(self, below: str) -> list[str]:
        """Links without child joints, in the subtree of `below` (file order)."""
        kids: dict[str, list[str]] = {}
        for j in self.joints:
            kids.setdefault(j.parent, []).append(j.child)
        out, todo = [], [below]
        while todo:
            link = todo.pop()
            if link in kids:
                todo.extend(reversed(kids[link]))
            else:
                out.append(link)
        order = list(self.links)
        return sorted(out, key=order.index)

    def chain(self, base: str | None, tip: str | None) -> tuple[str, str, list[UrdfJoint]]:
        """(base, tip, the joints from base to tip), defaults applied."""
        roots = self.roots()
        for what, link in (("--base", base), ("--tip", tip)):
            if link is not None and link not in self.links:
                raise ModelError(f"{what} {shorten(link)!r} is not a link of the URDF: "
                                 f"expected one of {_listing(list(self.links))}", self.file)
        if base is None:
            if tip is not None:
                parents = self.parent_joint()
                base = tip
                while base in parents:
                    base = parents[base].parent
            else:
                base = roots[0]
        if tip is None:
            leaves = self.leaves(base)
            if len(leaves) != 1:
                raise ModelError(f"the URDF has {len(leaves)} leaf links below {base!r} "
                                 f"({_listing(leaves)}): expected --tip LINK naming the end "
                                 "of the chain", self.file)
            tip = leaves[0]
        parents = self.parent_joint()
        path, link = [], tip
        while link != base:
            if link not in parents:
                raise ModelError(f"link {tip!r} is not below link {base!r} (its chain starts "
                                 f"at {link!r}): expected a tip in the subtree of the base, "
                                 "e.g. one of " + _listing(self.leaves(base)), self.file)
            path.append(parents[link])
            link = parents[link].parent
        path.reverse()
        return base, tip, path


def _listing(names: list[str], limit: int = 12) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f", … ({len(names)} in all)" if len(names) > limit else "") or "none"


# ---------------------------------------------------------------- XML

def parse_xml(data: bytes, file: str) -> Element:
    """The element tree of `data`, refusing DTDs (and so every entity declaration)."""
    parser = expat.ParserCreate()
    root: list[Element] = []
    stack: list[Element] = []
    count = 0

    def where() -> tuple[int, int]:
        return parser.CurrentLineNumber, parser.CurrentColumnNumber + 1

    def start(tag: str, attrs: dict[str, str]) -> None:
        nonlocal count
        count += 1
        line, col = where()
        if count > MAX_ELEMENTS or len(stack) >= MAX_DEPTH:
            raise ModelError(f"more than {MAX_ELEMENTS} elements or {MAX_DEPTH} levels of "
                             "nesting: expected a robot description", file, line, col)
        if tag.startswith("xacro:"):
            raise ModelError(f"<{tag}> is a xacro macro: expected a plain URDF (run `xacro "
                             "FILE.xacro > FILE.urdf` first)", file, line, col)
        el = Element(tag, attrs, line, col)
        (stack[-1].children if stack else root).append(el)
        stack.append(el)

    def end(tag: str) -> None:
        stack.pop()

    def doctype(*_args) -> None:
        raise ModelError("document type declarations (<!DOCTYPE …>) are not accepted, so no "
                         "entity is ever expanded: expected a URDF without one", file, *where())

    def entity(*_args) -> None:
        raise ModelError("entity declarations are not accepted: expected a URDF without "
                         "<!ENTITY …>", file, *where())

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity
    parser.ExternalEntityRefHandler = lambda *a: entity()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    try:
        parser.Parse(data, True)
    except expat.ExpatError as e:
        message = expat.ErrorString(e.code)
        raise ModelError(f"malformed XML: {message}: expected a well-formed URDF", file,
                         e.lineno, e.offset + 1) from None
    if not root:
        raise ModelError("no XML element: expected <robot name=\"…\">", file, 1)
    return root[0]


# ---------------------------------------------------------------- URDF semantics

def _numbers(file: str, el: Element, attr: str, count: int, default: tuple[float, ...],
             what: str) -> tuple[float, ...]:
    text = el.attrs.get(attr)
    if text is None:
        return default
    words = text.split()
    if len(words) != count:
        raise ModelError(f"{what}: <{el.tag} {attr}=\"{shorten(text)}\"> has {len(words)} "
                         f"values: expected {count} numbers", file, el.line, el.column)
    out = []
    for w in words:
        if not _NUMBER.match(w):
            raise ModelError(f"{what}: <{el.tag} {attr}> value {shorten(w)!r} is not a number: "
                             "expected a decimal number such as 0.5 or -1.5708", file,
                             el.line, el.column)
        v = float(w)
        if not math.isfinite(v) or abs(v) > MAX_MAGNITUDE:
            raise ModelError(f"{what}: <{el.tag} {attr}> value {shorten(w)!r} is not finite or "
                             f"out of range: expected a magnitude of at most {MAX_MAGNITUDE:g}",
                             file, el.line, el.column)
        out.append(v)
    return tuple(out)


def _limit(file: str, el: Element, attr: str, what: str) -> float | None:
    if attr not in el.attrs:
        return None
    return _numbers(file, el, attr, 1, (), what)[0]


def _name(file: str, el: Element, what: str) -> str:
    name = el.attrs.get("name")
    if name is None or not name.strip():
        raise ModelError(f"<{el.tag}> without a name: expected <{el.tag} name=\"…\"> ({what})",
                         file, el.line, el.column)
    return name


def _link_ref(file: str, el: Element, tag: str, jname: str) -> str:
    ref = el.find(tag)
    if ref is None or not ref.attrs.get("link"):
        raise ModelError(f"joint {jname!r} has no <{tag} link=\"…\">: expected its {tag} link",
                         file, el.line, el.column)
    return ref.attrs["link"]


def read_tree(data: bytes, file: str) -> UrdfTree:
    """The links and joints of URDF text `data` (errors name `file`)."""
    robot = parse_xml(data, file)
    if robot.tag != "robot":
        raise ModelError(f"the root element is <{shorten(robot.tag)}>: expected <robot "
                         "name=\"…\"> (a URDF)", file, robot.line, robot.column)
    links: dict[str, int] = {}
    joints: list[UrdfJoint] = []
    seen_joints: dict[str, int] = {}
    children: dict[str, str] = {}
    for el in robot.children:
        if el.tag == "link":
            name = _name(file, el, "a link")
            if name in links:
                raise ModelError(f"duplicate link name {shorten(name)!r} (first at line "
                                 f"{links[name]}): expected each link once", file, el.line,
                                 el.column)
            links[name] = el.line
        elif el.tag == "joint":
            joints.append(_joint(file, el, seen_joints))
    for j in joints:
        el_line = j.line
        for what, link in (("parent", j.parent), ("child", j.child)):
            if link not in links:
                raise ModelError(f"joint {j.name!r}: {what} link {shorten(link)!r} is not "
                                 "defined: expected a <link name=\"…\"> of that name", file,
                                 el_line)
        if j.child in children:
            raise ModelError(f"link {j.child!r} is the child of two joints ({children[j.child]!r}"
                             f" and {j.name!r}): expected a tree, each link with at most one "
                             "parent joint", file, el_line)
        children[j.child] = j.name
    if not links:
        raise ModelError("the URDF has no <link>: expected a robot description with links "
                         "and joints", file, robot.line, robot.column)
    tree = UrdfTree(robot.attrs.get("name", ""), file, hashlib.sha256(data).hexdigest(), links,
                    joints)
    # a cycle: following parents from some link never reaches a root
    parents = tree.parent_joint()
    for start in links:
        link, steps = start, 0
        while link in parents:
            link, steps = parents[link].parent, steps + 1
            if steps > len(joints):
                j = parents[start]
                raise ModelError(f"the joints form a cycle through link {start!r}: expected "
                                 "a tree", file, j.line)
    roots = tree.roots()
    if len(roots) != 1:
        lines = sorted(links[r] for r in roots)
        raise ModelError(f"the URDF's links form {len(roots)} separate trees (root links "
                         f"{_listing(roots)}): expected one tree, every link but the root "
                         "the child of a joint", file, lines[1] if len(lines) > 1 else None)
    return tree


def _joint(file: str, el: Element, seen: dict[str, int]) -> UrdfJoint:
    name = _name(file, el, "a joint")
    if name in seen:
        raise ModelError(f"duplicate joint name {shorten(name)!r} (first at line {seen[name]}):"
                         " expected each joint once", file, el.line, el.column)
    seen[name] = el.line
    jtype = el.attrs.get("type")
    if jtype not in KNOWN_TYPES:
        raise ModelError(f"joint {shorten(name)!r} has type {shorten(str(jtype))!r}: expected "
                         "revolute, continuous, prismatic or fixed", file, el.line, el.column)
    what = f"joint {shorten(name)!r}"
    origin = el.find("origin")
    xyz = rpy = (0.0, 0.0, 0.0)
    rpy_written = ("0", "0", "0")
    if origin is not None:
        xyz = _numbers(file, origin, "xyz", 3, xyz, what)
        rpy = _numbers(file, origin, "rpy", 3, rpy, what)
        if "rpy" in origin.attrs:  # _numbers checked: three numbers
            rpy_written = tuple(origin.attrs["rpy"].split())  # type: ignore[assignment]
    axis_el = el.find("axis")
    axis = (1.0, 0.0, 0.0)  # the URDF default
    if axis_el is not None:
        axis = _numbers(file, axis_el, "xyz", 3, axis, what)
        norm = math.sqrt(sum(a * a for a in axis))
        if jtype in MOVABLE and norm < 1e-12:
            raise ModelError(f"{what}: <axis xyz=\"{axis_el.attrs.get('xyz')}\"> is zero: "
                             "expected a unit vector", file, axis_el.line, axis_el.column)
        if norm >= 1e-12:
            axis = tuple(a / norm for a in axis)
    lower = upper = None
    lim = el.find("limit")
    if lim is not None and jtype in ("revolute", "prismatic"):
        lower = _limit(file, lim, "lower", what)
        upper = _limit(file, lim, "upper", what)
    mimic = el.find("mimic")
    return UrdfJoint(name, jtype, _link_ref(file, el, "parent", name),
                     _link_ref(file, el, "child", name), xyz, rpy, axis, lower, upper,
                     mimic.attrs.get("joint", "?") if mimic is not None else None, el.line,
                     rpy_written)


# ---------------------------------------------------------------- to an ETS

def _length(v: float) -> sp.Expr:
    return sp.Float(v) if v else sp.S.Zero


class _Builder:
    """Collects the ETS of a chain and the list of snapped values."""

    def __init__(self, snap: bool):
        self.snap = snap
        self.ets: list[ET] = []
        self.snaps: list[Snap] = []

    def angle(self, kind: str, v: float, where: str, written: str | None = None) -> sp.Expr:
        exact = snap_angle(v, written=written) if self.snap and v else None
        value = exact if exact is not None else _length(v)
        if exact is not None:
            self.snaps.append(Snap(where, written or repr(v), sp.sstr(exact)))
        if value != 0:
            self.ets.append(ET(kind, value))
        return value

    def joint(self, j: UrdfJoint, index: int) -> None:
        for axis, v in zip("xyz", j.xyz, strict=True):
            if v:
                self.ets.append(ET("T" + axis, _length(v)))
        roll, pitch, yaw = j.rpy
        wr, wp, wy = j.rpy_written
        for kind, v, word, w in (("Rz", yaw, "yaw", wy), ("Ry", pitch, "pitch", wp),
                                 ("Rx", roll, "roll", wr)):
            self.angle(kind, v, f"joint {j.name}: origin rpy {word}", w)
        if j.type not in MOVABLE:
            return
        motion = "R" if MOVABLE[j.type] == "R" else "T"
        axis = tuple(snap_cosine(a) for a in j.axis) if self.snap else j.axis
        if axis != j.axis:
            self.snaps.append(Snap(f"joint {j.name}: axis", " ".join(map(repr, j.axis)),
                                   " ".join(f"{a:g}" for a in axis)))
        nonzero = [i for i, a in enumerate(axis) if a != 0]
        if len(nonzero) == 1 and abs(axis[nonzero[0]]) == 1:
            i = nonzero[0]
            self.ets.append(ET(motion + "xyz"[i], joint=index, flip=axis[i] < 0))
            return
        # any other axis a: Rz(φ) Ry(θ) ẑ = a, so the motion is about z in that frame
        ax, ay, az = axis
        theta = math.acos(max(-1.0, min(1.0, az)))
        phi = math.atan2(ay, ax)
        where = f"joint {j.name}: axis angle"
        phi_v = self.angle("Rz", phi, where + " φ")
        theta_v = self.angle("Ry", theta, where + " θ")
        self.ets.append(ET(motion + "z", joint=index))
        if theta_v != 0:
            self.ets.append(ET("Ry", -theta_v))
        if phi_v != 0:
            self.ets.append(ET("Rz", -phi_v))


def robot_name(tree: UrdfTree, name: str | None) -> str:
    """`name`, or the URDF's robot name made an identifier (`ur5-robot` → `ur5_robot`)."""
    if name is not None:
        if (why := check_robot_name(name, "--name")) is not None:
            raise ModelError(why, tree.file)
        return name
    text = re.sub(r"[^A-Za-z0-9_]", "_", tree.name.strip()) or "robot"
    if text[0].isdigit():
        text = "r" + text
    if (why := check_robot_name(text, "the URDF's robot name")) is not None:
        raise ModelError(f"{why}, or give one with --name", tree.file)
    return text


def to_robot(tree: UrdfTree, base: str | None = None, tip: str | None = None,
             name: str | None = None, snap: bool = True) -> Robot:
    """The chain of `tree` from `base` to `tip` as a kingen ETS model."""
    base, tip, path = tree.chain(base, tip)
    movable = [j for j in path if j.type in MOVABLE]
    for j in path:
        if j.type in ("floating", "planar"):
            raise ModelError(f"joint {j.name!r} is a {j.type} joint: expected revolute, "
                             "continuous, prismatic or fixed joints between the base and the "
                             "tip", tree.file, j.line)
        if j.mimic is not None and j.type in MOVABLE:
            raise ModelError(f"joint {j.name!r} mimics joint {j.mimic!r}: mimic joints are not "
                             "supported in a chain: expected independent joints (choose "
                             "another --tip)", tree.file, j.line)
    if not movable:
        raise ModelError(f"no movable joint between {base!r} and {tip!r}: expected a chain "
                         "with at least one revolute, continuous or prismatic joint",
                         tree.file)
    if len(movable) > MAX_JOINTS:
        raise ModelError(f"{len(movable)} joints between {base!r} and {tip!r}: expected at "
                         f"most {MAX_JOINTS} (kingen refuses longer chains)", tree.file)
    b = _Builder(snap)
    for j in path:
        b.joint(j, sum(1 for k in b.ets if k.is_joint))
    limits = [(j.lower, j.upper) if j.type != "continuous" and j.lower is not None
              and j.upper is not None and j.lower < j.upper else None for j in movable]
    qlim = tuple(limits) if any(lim is not None for lim in limits) else ()
    rname = robot_name(tree, name)
    source = UrdfSource(Path(tree.file).name, tree.sha256, base, tip,
                        tuple(j.name for j in movable), tuple(path), snap)
    return Robot(name=rname, chain=ETS(tuple(b.ets)), base=ETS(()), tool=ETS(()),
                 qlim=qlim, description=f"{tree.name or rname} from its URDF, {base} to {tip}",
                 source=f"URDF {Path(tree.file).name}", path=tree.file, sha256=tree.sha256,
                 urdf=source, snaps=tuple(b.snaps))


def read_urdf_file(path: str | Path) -> UrdfTree:
    """Read and parse the URDF at `path` (bounded by `MAX_URDF_BYTES`)."""
    file = str(path)
    if file.endswith(".xacro"):
        raise ModelError("a xacro file: expected a plain URDF (run `xacro FILE.xacro > "
                         "FILE.urdf` first)", file)
    try:
        with Path(path).open("rb") as fh:
            data = fh.read(MAX_URDF_BYTES + 1)
    except OSError as e:
        raise ModelError(f"cannot read URDF: {e.strerror or e}", file) from None
    if len(data) > MAX_URDF_BYTES:
        raise ModelError(f"URDF is larger than {MAX_URDF_BYTES // (1024 * 1024)} MiB: expected "
                         "a robot description", file, 1)
    return read_tree(data, file)


def load_urdf(path: str | Path, base: str | None = None, tip: str | None = None,
              name: str | None = None, snap: bool = True) -> Robot:
    """The chain `base` → `tip` of the URDF at `path` as a kingen model."""
    return to_robot(read_urdf_file(path), base, tip, name, snap)


def is_urdf(path: str | Path, head: bytes | None = None) -> bool:
    """Whether `path` names a URDF (by its suffix, or an XML start)."""
    p = str(path).lower()
    if p.endswith((".urdf", ".xacro")):
        return True
    return head is not None and head.lstrip()[:1] == b"<"
