"""C99 batch backend (`--batch`): `<name>_batch.h/.c`, array versions of fkine, jacob0 and
the closed-form ikine that gcc vectorises with libmvec, and a loop over ikine_num.

Each function runs a blocked kernel over `BLOCK` configurations at a time: the block's
inputs are transposed into local ``[size][BLOCK]`` arrays, the joints' sines and cosines
are computed in their own ``#pragma omp simd`` loops (one for sin, one for cos, so gcc
does not fuse them into a scalar ``sincos``), then the same expressions as the scalar
function run in an omp-simd loop over the block, and the results are transposed back.
Indexing ``q[6*i + k]`` inside the loop is not vectorised by gcc 12 ("no vectype"); the
blocked form is. A remainder of fewer than `BLOCK` configurations runs the same kernel on
a zero-padded copy, so every configuration takes the same path. The invalid-input rules
are the scalar functions' (a NaN or Inf joint: every output NaN; an invalid target: NaN
rows, count 0), applied after the kernel with the scalar file's tests.

On gcc for x86-64 glibc the math functions the kernels call are declared
``__attribute__((const, simd("notinbranch")))``, so that the vectoriser calls libmvec's
variants (``_ZGVdN4v_sin`` with AVX2); other compilers see plain C99 loops.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import sympy as sp

from ...kinematics.guards import POLY4_STEP, POLY4_TANGENT
from ...model.values import Robot
from .. import ir
from ..printers import CPrinter, float_literal
from ..render import context, environment
from .base import Backend

BLOCK = 8  # configurations per kernel call: two AVX2 vectors, one AVX-512 vector
BATCH_FUNCTIONS = ("fkine", "jacob0", "ikine")
# libm functions with a libmvec vector variant, and the glibc version that added it.
MVEC = {"sin": 22, "cos": 22, "exp": 22, "log": 22, "pow": 22, "acos": 35, "asin": 35,
        "atan": 35, "atan2": 35, "tan": 35}
_ARITY = {"atan2": 2, "pow": 2}


class CBatchPrinter(CPrinter):
    """C99 over `double` for a kernel lane: sin/cos of an input joint read the block's
    precomputed values; atan2 is libm's (libmvec has a vector variant; the scalar file's
    `kg_atan2` branches per lane)."""

    ATAN2 = "atan2"

    def __init__(self, names: dict[sp.Symbol, str], trig: dict[tuple[str, sp.Symbol], str]):
        super().__init__(names)
        self._trig = trig

    def _print_sin(self, expr) -> str:
        return self._trig.get(("sin", expr.args[0])) or super()._print_Function(expr)

    def _print_cos(self, expr) -> str:
        return self._trig.get(("cos", expr.args[0])) or super()._print_Function(expr)


@dataclass
class Kernel:
    """One batch function, printed for the templates."""

    fn: ir.Function
    n_in: int  # doubles per item of input
    n_out: int  # doubles per item of output
    trig: list[tuple[int, str, str]]  # (slot, "sin"|"cos", input element)
    body: list[tuple[str, str]]
    writes: list[tuple[int, str]]


def _trig_calls(fn: ir.Function) -> list[tuple[str, sp.Symbol]]:
    """sin/cos of an input symbol in `fn`, by input index then sin before cos."""
    exprs = [a.expr for a in fn.body if isinstance(a, ir.Assign)] + [e for _, _, e in fn.writes]
    found: set[tuple[str, sp.Symbol]] = set()
    for e in exprs:
        for f in e.atoms(sp.sin, sp.cos):
            if f.args[0] in fn.symbols:
                found.add((type(f).__name__, f.args[0]))
    return sorted(found, key=lambda t: (fn.symbols[t[1]][1], t[0] != "sin"))


def kernel(fn: ir.Function) -> Kernel:
    """`fn` printed as the body of an omp-simd loop over lane `kg_l` of a block."""
    names = {s: f"kg_in[{i}][kg_l]" for s, (_, i) in fn.symbols.items()}
    calls = _trig_calls(fn)
    trig = {c: f"kg_tr[{k}][kg_l]" for k, c in enumerate(calls)}
    printer = CBatchPrinter(names, trig)
    body = [(a.name.name, printer.doprint(a.expr)) for a in fn.body if isinstance(a, ir.Assign)]
    writes = [(i, printer.doprint(e)) for _, i, e in fn.writes]
    size = {a.name: a.size for a in fn.outputs}
    offsets, total = {}, 0
    for a in fn.outputs:
        offsets[a.name] = total
        total += size[a.name]
    return Kernel(fn, fn.inputs[0].size, total,
                  [(slot, f, f"kg_in[{fn.symbols[s][1]}][kg_l]") for slot, (f, s) in
                   enumerate(calls)], body,
                  [(offsets[arr] + i, text) for (arr, i, _), (_, text) in
                   zip(fn.writes, writes, strict=True)])


def vector_functions(kernels: list[Kernel]) -> list[tuple[str, int, int]]:
    """(name, arity, glibc minor version) of every libm function the kernels call that
    libmvec has a vector variant of."""
    text = "\n".join(rhs for k in kernels for _, rhs in k.body + k.writes)
    used = {f for _, f, _ in (t for k in kernels for t in k.trig)}
    used |= {m for m in re.findall(r"\b([a-z0-9]+)\(", text) if m in MVEC}
    return [(f, _ARITY.get(f, 1), MVEC[f]) for f in sorted(used)]


@dataclass(frozen=True)
class CBatchBackend(Backend):
    """`<name>_batch.h/.c` over double: needs `<name>.h/.c` (double) beside it."""

    lang: str = "c"
    real: str = "double"

    def file_names(self, robot: Robot) -> list[str]:
        return [f"{robot.name}_batch.h", f"{robot.name}_batch.c"]

    def render(self, robot: Robot, fns: list[ir.Function]) -> dict[str, str]:
        kernels = [kernel(f) for f in fns if f.name in BATCH_FUNCTIONS]
        ikine_num = [f for f in fns if f.kind == "ikine_num"]
        ikine = [k for k in kernels if k.fn.name == "ikine"]
        env = environment(float_literal)
        ctx = context(robot, fns, "c") | {
            "kernels": kernels, "block": BLOCK, "vector_functions": vector_functions(kernels),
            "ikine": ikine[0] if ikine else None, "ikine_num": bool(ikine_num),
            "pose_size": robot.pose_shape[0] * robot.pose_shape[1], "real": "double",
            # the quartic's root finder (axes 3-5 meeting), as the scalar double file has it
            "kg_poly4": any(f"{CBatchPrinter.POLY4}_root(" in rhs for k in kernels
                            for _, rhs in k.body),
            "fs": "", "nan": "(double)NAN", "tangent": POLY4_TANGENT,
            "step_tol": POLY4_STEP,
        }
        header, source = self.file_names(robot)
        return {header: env.get_template("c/batch.h.j2").render(ctx),
                source: env.get_template("c/batch.c.j2").render(ctx)}


C_BATCH = CBatchBackend()
