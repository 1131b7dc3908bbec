"""The one intermediate form every emitter prints.

A `Function` is an ordered list of named assignments (`Assign`, temporaries found by
`sympy.cse` over *all* outputs of the function at once) followed by the writes of its
output arrays. `Branch` holds alternative assignment lists for solvers that need them.
Emitters never see sympy structure beyond single expressions.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import sympy as sp

# The guarded functions are sympy functions of the maths layer; the IR and the printers
# know them by these names.
from ..kinematics.guards import (  # noqa: F401 - re-exported for the lowering passes
    acos_clamped,
    clamp_unit,
    div_or,
    guard_math,
    residue_or,
    sqrt_clamped,
    wrap_angle,
)


@dataclass(frozen=True)
class Assign:
    """``name = expr``; `name` is a temporary (a sympy Symbol)."""

    name: sp.Symbol
    expr: sp.Expr


@dataclass(frozen=True)
class Branch:
    """``if cond: then else: otherwise`` over assignments (for solvers)."""

    cond: sp.Expr
    then: tuple[Assign | Branch, ...]
    otherwise: tuple[Assign | Branch, ...] = ()


@dataclass(frozen=True)
class Array:
    """A function argument: a flat array of `size` doubles, `shape` for documentation."""

    name: str
    shape: tuple[int, ...]
    doc: str = ""

    @property
    def size(self) -> int:
        n = 1
        for s in self.shape:
            n *= s
        return n


@dataclass
class Function:
    """A generated function: inputs, outputs, body and the output writes."""

    name: str
    doc: str
    inputs: tuple[Array, ...]
    outputs: tuple[Array, ...]
    symbols: dict[sp.Symbol, tuple[str, int]]  # input symbol -> (array, flat index)
    body: list[Assign | Branch] = field(default_factory=list)
    writes: list[tuple[str, int, sp.Expr]] = field(default_factory=list)
    # How the templates print it: "expr" is straight-line code writing the outputs;
    # other kinds (templates/<lang>/kinds/<kind>.*.j2) wrap the body, using `extra`.
    kind: str = "expr"
    extra: dict = field(default_factory=dict)

    def _exprs(self) -> list[sp.Expr]:
        return [a.expr for a in self.body if isinstance(a, Assign)] + [w[2] for w in
                                                                      self.writes]

    def _counted(self, what: str, count):
        """`count(exprs)` memoised until the body or the writes change (every backend
        banner and the choice between equal forms ask for it; count_ops walks trees)."""
        key = (what, len(self.body), len(self.writes), id(self.body), id(self.writes))
        memo = self.__dict__.setdefault("_memo", {})
        if key not in memo:
            memo[key] = count(self._exprs())
        return memo[key]

    def operation_count(self) -> int:
        """Arithmetic operations and function calls (sympy's count_ops) of body + writes."""
        return self._counted("ops", lambda exprs: int(sum(sp.count_ops(e) for e in exprs)))

    def function_calls(self) -> dict[str, int]:
        """How many calls to each math function the body makes (e.g. sin, cos)."""
        def count(exprs: list[sp.Expr]) -> dict[str, int]:
            calls: dict[str, int] = {}
            for e in exprs:
                for f in e.atoms(sp.Function):
                    calls[f.func.__name__] = calls.get(f.func.__name__, 0) + 1
            return dict(sorted(calls.items()))
        return dict(self._counted("calls", count))


def _toposort(assigns: list[Assign], known: set[sp.Symbol]) -> list[Assign]:
    """Order assignments so each comes after what it uses; stable otherwise.

    Each step takes the first (lowest-index) assignment whose uses are all defined:
    Kahn's algorithm with the ready ones in a heap by index, O(n log n + uses) instead
    of a rescan of the pending list per step.
    """
    index = {a.name: i for i, a in enumerate(assigns)}
    missing = [0] * len(assigns)
    users: list[list[int]] = [[] for _ in assigns]
    for i, a in enumerate(assigns):
        for s in a.expr.free_symbols:
            j = index.get(s)
            if j is not None and s not in known:
                missing[i] += 1
                users[j].append(i)
    ready = [i for i, m in enumerate(missing) if m == 0]
    heapq.heapify(ready)
    ordered: list[Assign] = []
    while ready:
        i = heapq.heappop(ready)
        ordered.append(assigns[i])
        for u in users[i]:
            missing[u] -= 1
            if missing[u] == 0:
                heapq.heappush(ready, u)
    if len(ordered) < len(assigns):
        done = {a.name for a in ordered}
        raise ValueError("circular definitions: " + ", ".join(
            str(a.name) for a in assigns if a.name not in done))
    return ordered


def _live(assigns: list[Assign], results: list[sp.Expr]) -> list[Assign]:
    """Drop assignments no output depends on (dead code warns in C)."""
    need: set[sp.Symbol] = set()
    for e in results:
        need |= e.free_symbols
    keep: list[Assign] = []
    for a in reversed(assigns):
        if a.name in need:
            keep.append(a)
            need |= a.expr.free_symbols
    return keep[::-1]


def build(name: str, doc: str, inputs: list[tuple[Array, list[sp.Symbol]]],
          outputs: list[tuple[Array, list[sp.Expr]]],
          definitions: list[tuple[sp.Symbol, sp.Expr]] = (),  # type: ignore[assignment]
          temp_prefix: str = "x") -> Function:
    """Common-subexpression elimination over all outputs → a `Function`.

    `definitions` are named intermediates (e.g. ``c_2_3 = c2*c3 - s2*s3``) that the
    outputs refer to by symbol; they take part in the CSE and keep their names.
    """
    symbols = {s: (arr.name, i) for arr, syms in inputs for i, s in enumerate(syms)}
    defs = list(definitions)
    flat = [sp.sympify(e) for _, e in defs] + [sp.sympify(e) for _, exprs in outputs
                                               for e in exprs]
    temps = sp.numbered_symbols(temp_prefix, real=True)
    replacements, reduced = sp.cse(flat, symbols=temps, order="none")
    assigns = [Assign(s, e) for s, e in replacements]
    assigns += [Assign(sym, reduced[i]) for i, (sym, _) in enumerate(defs)]
    ordered = _live(_toposort(assigns, set(symbols)), list(reduced[len(defs):]))
    # Renumber temporaries in the order they are computed, for readable output.
    fresh = sp.numbered_symbols(temp_prefix, real=True)
    temporaries = {s for s, _ in replacements}
    rename = {a.name: next(fresh) for a in ordered if a.name in temporaries}
    body = [Assign(rename.get(a.name, a.name), a.expr.xreplace(rename)) for a in ordered]
    fn = Function(name, doc, tuple(a for a, _ in inputs), tuple(a for a, _ in outputs),
                  symbols, body)
    k = len(defs)
    for arr, exprs in outputs:
        for i in range(len(exprs)):
            fn.writes.append((arr.name, i, reduced[k].xreplace(rename)))
            k += 1
    return fn
