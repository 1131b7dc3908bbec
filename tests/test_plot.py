"""Pictures (kingen.plot, `kingen plot`), headless: the skeleton goes through the frames
kingen.fkine_all gives, checked on the rendered pixels."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import kingen
from kingen import cli, plot, traj
from kingen.verify import reference

ORANGE = np.array([255, 127, 14])  # matplotlib's tab:orange, the joint markers


def test_skeleton_is_the_chain_of_frames():
    robot = kingen.load("puma560")
    q = [0.1, 0.7, 2.8, 0.3, 0.5, 0.2]
    points, axes = plot.skeleton(robot, q)
    assert points.shape == (8, 3) and axes.shape == (6, 3)
    assert np.allclose(points[-1], reference.fkine(robot, q)[0][:3, 3], atol=1e-12)
    assert np.allclose(np.linalg.norm(axes, axis=1), 1)
    # a DH model's joint axes are the z axes of frames 0 … 5
    F = kingen.fkine_all(robot, q)
    assert np.allclose(axes, F[1:7, :3, 2])


@pytest.mark.parametrize("name", ["puma560", "stanford", "planar3r", "ur5"])
def test_robot_fkine_all(name):
    """robot.fkine_all: its last frame is the DH (or ETS) reference pose, for one q and a
    batch; its symbolic frames, and kingen.fkine_all's factored ones, take the same
    values."""
    robot = kingen.load(name)
    rng = np.random.default_rng(3)
    lo, hi = np.array(robot.joint_limits()).T
    Q = rng.uniform(lo, hi, (20, robot.n))
    Q[::4, 0] = np.pi / 2  # aligned cases mixed in
    F = robot.fkine_all(Q)
    assert F.shape == (20, robot.n + 2) + robot.pose_shape
    assert np.abs(F[:, -1] - reference.fkine(robot, Q)).max() < 1e-13
    assert np.array_equal(robot.fkine_all(Q[3]), F[3])
    plain, factored = robot.fkine_all(), kingen.fkine_all(robot)
    assert len(plain) == len(factored) == robot.n + 2
    for k in (0, 5):
        env = dict(zip(robot.q, Q[k], strict=True))
        for P, G, want in zip(plain, factored, F[k], strict=True):
            for M in (P, G):
                got = np.array(M.subs(env).evalf(), dtype=float)
                assert np.abs(got - want).max() < 1e-12
    with pytest.raises(ValueError, match=f"expected q of shape \\({robot.n},\\)"):
        robot.fkine_all(np.zeros(robot.n + 1))
    assert all(isinstance(M, sp.Matrix) for M in plain)


def test_planar_joints_are_drawn_where_the_fk_puts_them():
    """Render the planar 2R, project the FK joint points to pixels, and find the joint
    markers' colour there."""
    robot = kingen.load("planar2r")
    q = [0.4, -0.9]
    ax = plot.plot(robot, q)
    fig = ax.figure
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    height = rgba.shape[0]
    F = kingen.fkine_all(robot, q)
    joints = F[1:-1, :2, 2]  # the frame of each joint: its origin
    for x, y in ax.transData.transform(joints):
        row, col = int(round(height - y)), int(round(x))
        patch = rgba[row - 1:row + 2, col - 1:col + 2, :3].reshape(-1, 3).astype(int)
        assert np.abs(patch - ORANGE).sum(axis=1).min() < 60, (x, y)
    # and not somewhere else: a point off the arm is background
    x, y = ax.transData.transform([[-0.4, -0.4]])[0]
    assert np.all(rgba[int(round(height - y)), int(round(x)), :3] == 255)


def test_qplot_and_png(tmp_path):
    tr = traj.jtraj([0, 0], [1, -1], 50)
    ax = plot.qplot(tr.t, tr.q)
    assert len(ax.get_lines()) == 2
    assert np.allclose(ax.get_lines()[1].get_ydata(), tr.q[:, 1])
    path = tmp_path / "q.png"
    plot.save(ax, str(path))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 5000


def test_cli_plot(tmp_path, capsys):
    out = tmp_path / "arm.png"
    assert cli.main(["plot", "puma560", "--config", "qn", "-o", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG" and out.stat().st_size > 10_000
    assert cli.main(["plot", "puma560", "--config", "nope", "-o", str(out)]) == 2
    assert "--config 'nope': no such configuration (the model has: qz, qr, qs, qn)" in \
        capsys.readouterr().err
    assert cli.main(["plot", "planar2r", "--q", "1,2,3", "-o", str(out)]) == 2
    assert "--q has 3 values: expected 2" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["leg", "cobra600", "ur5"])
def test_other_models_plot(tmp_path, name):
    robot = kingen.load(name)
    ax = plot.plot(robot, np.full(robot.n, 0.3))
    plot.save(ax, str(tmp_path / "a.png"))
    assert (tmp_path / "a.png").stat().st_size > 5000
