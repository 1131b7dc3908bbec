"""The model layer: the expression and model-file parsers, the value classes, errors,
the joint sampler and the writers of model files."""

from __future__ import annotations

from .values import ET, ETS, KINDS, PLANAR_KINDS, DHLink, Robot, joint_symbol

__all__ = ["ET", "ETS", "KINDS", "PLANAR_KINDS", "DHLink", "Robot", "joint_symbol"]
