"""kingen: symbolic kinematics code generator for serial robot arms.

Layers, each importing only from those before it: `model` (parsing, value classes,
errors, writers) → `kinematics` (the maths, sympy) → `codegen` (IR, lowering, one
backend per language and number type) → `verify` (numpy reference, harness, checks) →
`api` (derive, verify, generate) → `cli`.
"""

from __future__ import annotations

from .api import (
                  build_cext,
                  closed_form,
                  convert,
                  factor,
                  fkine_all,
                  fkine_sym,
                  generate,
                  ikine_sym,
                  jacob0_sym,
                  solve_ik,
)
from .kinematics.ikine import IKError
from .model.errors import CheckError, KingenError, ModelError
from .model.parse import load, load_text, parse_ets
from .model.values import ET, ETS, DHLink, Robot
from .version import __version__

__all__ = ["ET", "ETS", "DHLink", "Robot", "load", "load_text", "parse_ets", "KingenError",
           "ModelError", "CheckError", "IKError", "__version__", "generate", "solve_ik",
           "build_cext", "closed_form", "fkine_all", "fkine_sym", "jacob0_sym", "ikine_sym",
           "factor", "convert"]
