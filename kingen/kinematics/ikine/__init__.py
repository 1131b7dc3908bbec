"""Closed-form inverse kinematics, derived symbolically from the model's structure, one
module per IK class (`position`, `wrist`, `parallel`, `mid`, `inverted` for 6-joint arms
read from the tool back; SCARA and planar 3R in `derive`), with the
equation forms (`forms`), the chain algebra (`chain`) and the result (`solution`)."""

from __future__ import annotations

from .algebraic import algebraic_trig
from .derive import derive
from .solution import IKError, Solution, Step, branch_invariant, branch_mirror
from .wrist import flip_branch

__all__ = ["derive", "IKError", "Solution", "Step", "algebraic_trig", "branch_invariant",
           "branch_mirror", "flip_branch"]
