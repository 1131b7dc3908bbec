"""Test helpers: every way kingen evaluates a pose, and model loading."""

from __future__ import annotations

import hashlib
import math
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import sympy as sp

import kingen
from kingen.model import Robot, joint_symbol
from kingen.verify import check, harness, reference
from kingen.verify import fkine as vfkine
from kingen.verify.report import CheckReport

ROOT = Path(__file__).resolve().parent.parent
MODELS = sorted((ROOT / "models").glob("*.yaml"))
DATA = ROOT / "tests" / "data"  # copied from the project's shared/ (see data/oracle/README.md)
ORACLE = DATA / "oracle"

_cache: dict[str, dict[str, Callable[[np.ndarray], np.ndarray]]] = {}
_tmp = tempfile.TemporaryDirectory(prefix="kingen-tests-")


def symbolic_fkine(robot: Robot) -> Callable[[np.ndarray], np.ndarray]:
    """Evaluate the sympy T(q) (constants substituted) with lambdify, pose by pose."""
    q = [joint_symbol(j) for j in range(robot.n)]
    f = sp.lambdify(q, kingen.fkine_sym(robot).tolist(), modules="math")
    return lambda Q: np.array([f(*row) for row in np.atleast_2d(Q).tolist()], dtype=float)


def evaluators(robot: Robot) -> dict[str, Callable[[np.ndarray], np.ndarray]]:
    """name → (Q of shape (M, N) → poses (M, 4, 4) or (M, 3, 3)) for every path. Each
    path is built on its first call (the C and Python together, once per model): a test
    of the reference path alone generates and compiles nothing."""
    key = robot.sha256 + robot.name
    if key not in _cache:
        built: dict[str, object] = {}

        def gen() -> dict[str, object]:
            if "C" not in built:
                files = kingen.generate(robot, ["c", "python"])
                work = Path(_tmp.name) / key
                ffi, lib = harness.compile_c(files, robot.name, work / "c")
                (work / "py").mkdir(parents=True)
                built["C"] = harness.Built(robot, ffi, lib)
                built["py"] = harness.import_python(files, robot.name, work / "py")
            return built

        def symbolic(Q: np.ndarray) -> np.ndarray:
            if "symbolic" not in built:
                built["symbolic"] = symbolic_fkine(robot)
            return built["symbolic"](Q)

        _cache[key] = {
            "reference": lambda Q: reference.fkine(robot, Q),
            "symbolic": symbolic,
            "C": lambda Q: vfkine.c_fkine(gen()["C"], np.atleast_2d(Q)),
            "python": lambda Q: np.array([gen()["py"].fkine(list(q))
                                          for q in np.atleast_2d(Q)]),
            "python_batch": lambda Q: gen()["py"].fkine_batch(np.atleast_2d(Q)),
        }
    return _cache[key]


PATHS = ["reference", "symbolic", "C", "python", "python_batch"]

_float_reports: dict[tuple[str, str, str], CheckReport] = {}


def float_report(robot: Robot, files: dict[str, str]) -> CheckReport:
    """`check.check_float(robot, files, closed_form(robot))` with its defaults (1,000
    configurations, seed 1), computed once per process for the same robot and files:
    test_float and test_ikine_yaw_pitch check the same pitch4_mdh (one xdist group)."""
    text = hashlib.sha256("\0".join(f"{k}\0{v}" for k, v in sorted(files.items()))
                          .encode()).hexdigest()
    key = (robot.sha256, robot.name, text)
    if key not in _float_reports:
        _float_reports[key] = check.check_float(robot, files, kingen.closed_form(robot))
    return _float_reports[key]


def load_model(name: str) -> Robot:
    return kingen.load(ROOT / "models" / f"{name}.yaml")


def build_closed_form(robot: Robot, folder: Path) -> harness.Built:
    """The C and Python of a model with a closed-form IK, built in `folder` with its
    solution (the IK test files keep one per robot)."""
    return harness.build(robot, kingen.generate(robot, ["c", "python"]), folder,
                         kingen.closed_form(robot))


def dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """One standard DH link, written out here (independent of kingen): Rz Tz Tx Rx."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                     [0, sa, ca, d], [0, 0, 0, 1]])
