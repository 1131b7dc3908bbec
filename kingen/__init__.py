"""kingen: symbolic kinematics code generator for serial robot arms."""

from __future__ import annotations

from .errors import CheckError, KingenError, ModelError
from .model import ET, ETS, DHLink, Robot
from .parse import load, load_text, parse_ets

__version__ = "0.1.0"

__all__ = ["ET", "ETS", "DHLink", "Robot", "load", "load_text", "parse_ets", "KingenError",
           "ModelError", "CheckError", "__version__"]
