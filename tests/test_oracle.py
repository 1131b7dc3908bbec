"""Poses from tests/data/oracle (roboticstoolbox-python, an independent toolbox).

Each oracle DH table (offsets, flips, base, tool, limits) is written out as a kingen
model file and loaded through the normal parser; every named configuration and every
sample pose must come out to 1e-12 through every evaluation path. The committed models
that were written from an oracle file are checked against it too."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import kingen

from helpers import ORACLE, evaluators, load_model

ORACLE_FILES = sorted(ORACLE.glob("*.json"))
TOL = 1e-12

# committed model → oracle file it was written from
COMMITTED = {"puma560_pedestal": "Puma560", "stanford": "Stanford", "irb140": "IRB140",
             "panda": "Panda", "cobra600": "Cobra600", "baxter_left": "Baxter_left",
             "hyper3d": "Hyper3d", "planar2r": "Planar2", "planar3r": "Planar3",
             "hyper": "Hyper"}


def _num(x: float) -> str:
    return repr(float(x))


def _pose_yaml(M) -> str:
    """A 4x4 matrix as {t, rpy} with R = Rz(yaw) Ry(pitch) Rx(roll)."""
    M = np.asarray(M, dtype=float)
    R = M[:3, :3]
    yaw = math.atan2(R[1, 0], R[0, 0])
    pitch = math.atan2(-R[2, 0], math.hypot(R[2, 1], R[2, 2]))
    roll = math.atan2(R[2, 1], R[2, 2])
    t = ", ".join(_num(v) for v in M[:3, 3])
    return f"{{t: [{t}], rpy: [{_num(roll)}, {_num(pitch)}, {_num(yaw)}]}}"


def oracle_model_text(data: dict) -> str:
    """The oracle robot as a kingen DH model file."""
    lines = ["kingen: 1", f"name: oracle_{data['model'].lower()}",
             f"description: {data['description']} (oracle)", "dh:",
             f"  convention: {data['convention']}", "  links:"]
    for j, lk in enumerate(data["links"]):
        fields = [f"type: {lk['type']}", f"a: {_num(lk['a'])}", f"alpha: {_num(lk['alpha'])}",
                  f"offset: {_num(lk['offset'])}", f"flip: {str(lk['flip']).lower()}"]
        if lk["type"] == "R":
            fields += [f"theta: q{j + 1}", f"d: {_num(lk['d'])}"]
        else:
            fields += [f"theta: {_num(lk['theta'])}", f"d: q{j + 1}"]
        qlim = lk["qlim"] if lk["qlim"] is not None else (
            [-math.pi, math.pi] if lk["type"] == "R" else [0, 1])
        fields.append(f"qlim: [{_num(qlim[0])}, {_num(qlim[1])}]")
        lines.append("    - {" + ", ".join(fields) + "}")
    lines.append(f"base: {_pose_yaml(data['base'])}")
    lines.append(f"tool: {_pose_yaml(data['tool'])}")
    return "\n".join(lines) + "\n"


def _cases(data):
    Q = [c["q"] for c in data["configs"].values()] + data["samples"]["q"]
    T = [c["T"] for c in data["configs"].values()] + data["samples"]["T"]
    return np.array(Q, dtype=float), np.array(T, dtype=float)


@pytest.mark.parametrize("file", ORACLE_FILES, ids=lambda p: p.stem)
def test_oracle_poses(file, path):
    data = json.loads(file.read_text())
    robot = kingen.load_text(oracle_model_text(data), f"{file.stem}.yaml")
    Q, T = _cases(data)
    assert len(Q) >= 51
    got = evaluators(robot)[path](Q)
    np.testing.assert_allclose(got, T, rtol=0, atol=TOL)


@pytest.mark.parametrize("model", sorted(COMMITTED))
def test_committed_models_match_oracle(model, path):
    data = json.loads((ORACLE / f"{COMMITTED[model]}.json").read_text())
    robot = load_model(model)
    Q, T = _cases(data)
    got = evaluators(robot)[path](Q)
    if robot.planar:  # the oracle poses are SE(3) embeddings of the planar ones
        T = T[:, [0, 1, 3]][:, :, [0, 1, 3]]
    np.testing.assert_allclose(got, T, rtol=0, atol=TOL)


def test_oracle_limits_carried_over():
    data = json.loads((ORACLE / "Puma560.json").read_text())
    robot = load_model("puma560_pedestal")
    want = [tuple(lk["qlim"]) for lk in data["links"]]
    np.testing.assert_allclose(robot.joint_limits(), want, atol=1e-15)
