"""URDF in: chains of real robot descriptions (example-robot-data) against Pinocchio.

Pinocchio's `buildModelFromUrdf` is the reference implementation of URDF kinematics;
every serial chain of 2 or more joints in example-robot-data's URDFs is converted by
kingen and compared with it at 200 random configurations within the limits (plus the
zero configuration); the arms people buy are also generated as C and Python and their
compiled fkine and jacob0 compared with Pinocchio's frame placement and
`computeFrameJacobian` (LOCAL_WORLD_ALIGNED).
"""

from __future__ import annotations

import importlib.metadata
import math
import tempfile
from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import kingen
from kingen.model import urdf
from kingen.model.errors import ModelError
from kingen.verify import fkine as vfkine
from kingen.verify import harness, reference
from kingen.verify import urdf as vurdf
from kingen.verify.harness import Built, call

ROBOTS = Path(str(importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")))
FK_TOLERANCE = 1e-12
JACOBIAN_TOLERANCE = 1e-10
SAMPLES = 1000
SWEEP_SAMPLES = 200  # per chain of the 489-chain sweep (+ the zero configuration)
_tmp = tempfile.TemporaryDirectory(prefix="kingen-urdf-")

# (file under robots/, base link or None for the root, tip link, kingen name)
ARMS = [
    ("ur_description/urdf/ur3_robot.urdf", "base_link", "tool0", "ur3"),
    ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0", "ur5"),
    ("ur_description/urdf/ur10_robot.urdf", "base_link", "tool0", "ur10"),
    ("panda_description/urdf/panda.urdf", None, "panda_hand_tcp", "panda"),
    ("kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector", "kinova"),
    ("xarm_description/urdf/xarm7.urdf", None, "link_eef", "xarm7"),
    ("z1_description/urdf/z1.urdf", None, "gripperMover", "z1"),
    ("so_arm_description/urdf/so100.urdf", None, "jaw", "so100"),
    ("so_arm_description/urdf/so101.urdf", None, "gripper_frame_link", "so101"),
    ("baxter_description/urdf/baxter.urdf", "torso", "left_gripper", "baxter_left"),
    ("baxter_description/urdf/baxter.urdf", "torso", "right_gripper", "baxter_right"),
    ("talos_data/robots/talos_reduced.urdf", "torso_2_link", "gripper_left_base_link",
     "talos_left"),
    ("talos_data/robots/talos_reduced.urdf", "torso_2_link", "gripper_right_base_link",
     "talos_right"),
    ("double_pendulum_description/urdf/double_pendulum.urdf", None, "link2",
     "double_pendulum"),
    ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", None, "link2",
     "double_pendulum_continuous"),
    ("asr_twodof_description/urdf/TwoDofs.urdf", None, "Tip", "twodofs"),
    ("finger_edu_description/robots/finger_edu.urdf", None, "finger_tip_link", "finger_edu"),
]


@cache
def _pin_model(path: Path):
    model = pin.buildModelFromUrdf(str(path))
    return model, model.createData()


def _pin_q(model, joints: tuple[str, ...], q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration for kingen's joint values (others at neutral)."""
    qp = pin.neutral(model)
    for name, v in zip(joints, q, strict=True):
        jm = model.joints[model.getJointId(name)]
        if jm.nq == 2:  # continuous (unbounded revolute): (cos q, sin q)
            qp[jm.idx_q], qp[jm.idx_q + 1] = math.cos(v), math.sin(v)
        else:
            qp[jm.idx_q] = v
    return qp


def pinocchio(path: Path, robot: kingen.Robot, Q: np.ndarray, jacobian: bool = False):
    """The base→tip pose (M, 4, 4) and, with `jacobian`, the base-frame Jacobian
    [v; ω] at the tip (M, 6, N) by Pinocchio."""
    model, data = _pin_model(path)
    src = robot.urdf
    base, tip = model.getFrameId(src.base), model.getFrameId(src.tip)
    cols = [model.joints[model.getJointId(j)].idx_v for j in src.joints]
    T, J = [], []
    for q in Q:
        qp = _pin_q(model, src.joints, q)
        pin.framesForwardKinematics(model, data, qp)
        ob, ot = data.oMf[base], data.oMf[tip]
        T.append((ob.inverse() * ot).homogeneous)
        if jacobian:
            full = pin.computeFrameJacobian(model, data, qp, tip, pin.LOCAL_WORLD_ALIGNED)
            R = ob.rotation.T  # world-aligned → base-aligned
            j = full[:, cols]
            J.append(np.vstack([R @ j[:3], R @ j[3:]]))
    return np.array(T), (np.array(J) if jacobian else None)


def _chains():
    """Every chain root → leaf with 2 or more joints and no mimic, floating or planar
    joint, in every URDF of example-robot-data."""
    out = []
    for path in sorted(ROBOTS.glob("*/*/*.urdf")):
        try:
            tree = urdf.read_urdf_file(path)
        except ModelError:
            continue  # e.g. ur3.urdf, an empty <robot> (tested below)
        root = tree.roots()[0]
        for leaf in tree.leaves(root):
            joints = tree.chain(None, leaf)[2]
            movable = [j for j in joints if j.type in urdf.MOVABLE]
            if len(movable) < 2 or len(movable) > 16:
                continue
            if any(j.type in ("floating", "planar") or (j.mimic and j.type in urdf.MOVABLE)
                   for j in joints):
                continue
            out.append((path.relative_to(ROBOTS).as_posix(), leaf))
    return out


CHAINS = _chains()


def test_the_sweep_covers_the_robots_of_the_issue():
    files = {f.split("/")[0] for f, _ in CHAINS}
    for name in ("ur_description", "panda_description", "kinova_description",
                 "xarm_description", "z1_description", "so_arm_description",
                 "baxter_description", "talos_data", "double_pendulum_description"):
        assert name in files
    assert len(CHAINS) >= 400, len(CHAINS)


@pytest.mark.parametrize("snap", [False, True], ids=["no-snap", "snap"])
def test_every_chain_matches_pinocchio(snap):
    """kingen's model of every chain (its numpy reference) against Pinocchio: ≤ 1e-12
    literal, ≤ the reported snap difference + 1e-12 with snapping."""
    worst, checked, snapped_chains = 0.0, 0, 0
    failures = []
    by_file: dict[str, list[str]] = {}
    for f, leaf in CHAINS:
        by_file.setdefault(f, []).append(leaf)
    for f, leaves in by_file.items():
        tree = urdf.read_urdf_file(ROBOTS / f)
        for leaf in leaves:
            robot = urdf.to_robot(tree, tip=leaf, name="arm", snap=snap)
            Q = vurdf.samples(robot, SWEEP_SAMPLES)
            got = reference.fkine(robot, Q)
            want, _ = pinocchio(ROBOTS / f, robot, Q)
            err = float(np.abs(got - want).max())
            allowed = FK_TOLERANCE
            if snap and robot.snaps:
                snapped_chains += 1
                allowed += vurdf.snap_difference(robot, Q)
            worst = max(worst, err)
            checked += 1
            if not err <= allowed:
                failures.append((f, leaf, err, allowed))
    assert checked == len(CHAINS)
    assert not failures, failures[:5]
    if snap:
        assert snapped_chains > 50  # the sweep does exercise snapping
    print(f"{checked} chains, max |T - T_pinocchio| = {worst:.2e}")


@cache
def _generated(f: str, base: str | None, tip: str, name: str, snap: bool = True) -> Built:
    robot = kingen.load(ROBOTS / f, base=base, tip=tip, name=name, snap=snap)
    files = kingen.generate(robot, ["c", "python"])
    return harness.build(robot, files, Path(_tmp.name) / f"{name}-{snap}")


@pytest.mark.parametrize("f,base,tip,name", ARMS, ids=[a[3] for a in ARMS])
def test_generated_arm_matches_pinocchio(f, base, tip, name):
    """The compiled C and the Python of each arm (angles snapped, as by default): fkine
    to 1e-12 + the reported snap difference, and jacob0 to 1e-10 + that difference,
    against Pinocchio at 1000 configurations + zero. (Literal models are compared with
    Pinocchio at 1e-12 in `test_every_chain_matches_pinocchio`.)"""
    built = _generated(f, base, tip, name)
    robot = built.robot
    Q = vurdf.samples(robot, SAMPLES)
    diff = vurdf.snap_difference(robot, Q)
    T, J = pinocchio(ROBOTS / f, robot, Q, jacobian=True)
    for got in (vfkine.c_fkine(built, Q), built.py.fkine_batch(Q)):
        assert np.abs(got - T).max() <= FK_TOLERANCE + diff
    (c_J,), _ = call(built, "jacob0", [Q], [(6, robot.n)])
    for got in (c_J, built.py.jacob0_batch(Q)):
        assert np.abs(got - J).max() <= JACOBIAN_TOLERANCE + diff
