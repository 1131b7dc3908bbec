"""The library's workflow: derive, verify and generate, the steps `kingen MODEL` runs.

This is the only place that joins the layers: the maths (`kinematics`) is derived,
checked numerically (`verify`) and lowered to code (`codegen`). The CLI calls it, and so
can notebooks and programs.
"""

from __future__ import annotations

import signal
import threading
from collections import OrderedDict
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np
import sympy as sp

from .codegen import backends, emit, lower
from .kinematics import fkine, jacobian
from .kinematics.ikine import IKError, Solution, derive
from .model.errors import LimitError
from .model.values import ETS, Robot
from .verify import harness
from .verify import ikine as verify_ikine
from .verify.factor import convert, factor

_derived: dict[str, Solution | IKError] = {}


def solve_ik(robot: Robot) -> Solution:
    """The closed-form IK of `robot`, derived and verified on random reachable targets
    (memoised by the model's content, `Robot.fingerprint`: a derivation takes a second
    or two). Raises `IKError` outside
    the closed-form classes, saying why."""
    key = robot.fingerprint()
    if key not in _derived:
        try:
            sol = derive(robot)
            verify_ikine.verify_solution(sol)
            _derived[key] = sol
        except IKError as e:
            _derived[key] = e
    got = _derived[key]
    if isinstance(got, IKError):
        raise got
    # the same maths under another name or file: the steps, with this robot
    return got if got.robot is robot else replace(got, robot=robot)


def ik_failure(robot: Robot) -> str:
    """Why `robot` has no closed-form IK ('' if it has one)."""
    try:
        solve_ik(robot)
    except IKError as e:
        return e.message
    return ""


def closed_form(robot: Robot) -> Solution | None:
    """`solve_ik`, or None for a robot outside the closed-form classes."""
    try:
        return solve_ik(robot)
    except IKError:
        return None


@contextmanager
def time_limit(seconds: float | None, what: str = "the work", file: str | None = None
               ) -> Iterator[None]:
    """Stop the work inside with a `LimitError` once it has used `seconds` of this
    process's CPU time (SIGPROF). Symbolic work on a valid model can grow steeply with
    its size; this bounds it. No limit for None or 0, or outside the main thread (where
    signals cannot be delivered)."""
    if not seconds or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum, frame):
        signal.setitimer(signal.ITIMER_PROF, 0)
        raise LimitError(f"{what} used more than its CPU-time limit of {seconds:g} s: "
                         "expected a smaller model (fewer joints or constant transforms) "
                         "or a larger --time-limit", file)

    previous = signal.signal(signal.SIGPROF, expire)
    signal.setitimer(signal.ITIMER_PROF, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, previous)


def generate(robot: Robot, langs: Sequence[str] = backends.LANGUAGES,
             reals: Sequence[str] = ("double",), batch: bool = False) -> dict[str, str]:
    """Every file for `langs` (C once per entry of `reals`), as name → text, nothing
    written: FK, Jacobians, manipulability, the closed-form IK where a class applies and
    the numerical IK. `batch` adds `<name>_batch.h/.c` (needs the double C): array
    versions of fkine, jacob0, ikine and ikine_num that gcc vectorises."""
    return emit.render(robot, _lowered(robot), backends.select(langs, reals, batch))


_lowered_cache: OrderedDict[str, list] = OrderedDict()
_LOWERED_KEEP = 64  # least recently used first out (a lowering is ~1 MB of IR)


def _lowered(robot: Robot) -> list:
    """`lower.functions` of the robot, memoised by its maths (`Robot.fingerprint`), as
    `solve_ik` is: the IR holds no name, and rendering reads it without changing it, so
    every language and number type renders from one lowering."""
    key = robot.fingerprint()
    if key in _lowered_cache:
        _lowered_cache.move_to_end(key)
    else:
        # evict the least recently used (clearing all at once re-lowered the models a
        # long-running process, e.g. a test worker, keeps coming back to)
        while len(_lowered_cache) >= _LOWERED_KEEP:
            _lowered_cache.popitem(last=False)
        _lowered_cache[key] = lower.functions(robot, closed_form(robot))
    return list(_lowered_cache[key])


def build_cext(robot: Robot, outdir: str | Path = "build",
               files: dict[str, str] | None = None) -> Path:
    """Build the compiled Python module of `robot` (`kingen MODEL --lang cext`): the
    package `<name>_cext/` in `outdir` (import it with `outdir` on sys.path), whose
    fkine_batch, jacob0_batch, ikine_batch and ikine_num_batch take and return numpy
    arrays as the generated Python's do. `files`: `generate(robot, ["cext"])`, if at hand."""
    files = generate(robot, ["cext"]) if files is None else files
    return harness.build_package(files, robot.name, Path(outdir))


def fkine_all(robot: Robot, q=None) -> np.ndarray | list[sp.Matrix]:
    """The frames along the chain: the base, for each joint the frame just before its
    motion (its axis is the joint's x, y or z axis), and the tool — (N + 2, 4, 4) numpy
    poses at `q` (N,), or (M, N + 2, 4, 4) for q of shape (M, N); with no `q`, the same
    frames as sympy matrices of the joint symbols `robot.q`."""
    if q is not None:
        return robot.fkine_all(q)
    chain = robot.full_chain()
    cuts = [len(robot.base)] + [k for k, e in enumerate(chain) if e.is_joint] + [len(chain)]
    consts = fkine.numeric_constants(robot)
    return [fkine.chain_product(ETS(chain.ets[:k], chain.planar), consts) for k in cuts]


def fkine_sym(robot: Robot, symbolic: bool = False) -> sp.Matrix:
    """Closed-form pose T(q) = base · links · tool as a sympy Matrix; `symbolic=True`
    keeps named constants as symbols."""
    return fkine.fkine_sym(robot, symbolic=symbolic)


def jacob0_sym(robot: Robot, symbolic: bool = False) -> sp.Matrix:
    """World-frame Jacobian J(q) (6xN, rows vx vy vz wx wy wz; planar 3xN: vx vy wz),
    base and tool included, as a sympy Matrix."""
    return jacobian.jacob0_sym(robot, symbolic=symbolic)


def ikine_sym(robot: Robot) -> Solution:
    """The closed-form IK as ordered solution steps: ``.steps``, ``.describe()``,
    ``.latex()``; raises `IKError` outside its classes."""
    return solve_ik(robot)


__all__ = ["solve_ik", "closed_form", "generate", "build_cext", "time_limit", "fkine_all",
           "fkine_sym", "jacob0_sym", "ikine_sym", "factor", "convert"]
