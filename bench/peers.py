"""Peer benchmark (issue 13, item 7): kingen's generated code against roboticstoolbox-python,
Pinocchio, EAIK and ik-geo on one arm, the Puma 560 on its pedestal, in one run.

    python bench/peers.py                 # plain-text tables
    python bench/peers.py --markdown      # the same as markdown (docs/benchmarks.md)
    python bench/peers.py --quick         # small counts: a smoke run of every row

Peers come from the optional extra `bench` (`pip install -e '.[bench]'`); a peer that is
not installed is skipped with a printed note. Every implementation is built from the same
DH table, models/puma560_pedestal.yaml (the oracle's Puma, tests/data/oracle/Puma560.json,
checked against it first), and is fed the same inputs:

- FK: the same configurations (uniform within the joint limits). Before any timing, every
  FK (kingen's C, compiled module and numpy, and each peer's) is compared with kingen's
  numpy reference and must agree to 1e-12 (max abs element), else it is not timed.
- Closed-form IK: the same reachable poses (reference FK of random q); every solution a
  solver returns is checked by `pose_error` below and counted valid at ≤ 1e-10.
- Numerical IK: the same targets and the same starts q0 (restarts follow each solver's
  own generator); success is `pose_error(reference FK of the returned q, target) ≤ 1e-10`
  for every solver, whatever the solver itself reports. roboticstoolbox's `tol` bounds
  E = ½‖e‖² (its default 1e-6 accepts ‖e‖ ≈ 1.4e-3), so it runs with tol = ½·(1e-10)².

Inputs are converted to each library's native form before the clock starts (numpy rows,
cffi pointers, ik-geo's transposed rotation). Times are interleaved: each round runs
every implementation once on the whole input set, in a rotated order, and the ratio
kingen/peer is the median over rounds of the per-round ratios (this 2-core machine is
shared: compare ratios, not absolute times).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import importlib.metadata
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import kingen  # noqa: E402
from kingen.verify import harness, ikine_num, reference  # noqa: E402

MODEL = ROOT / "models" / "puma560_pedestal.yaml"
ORACLE = ROOT / "tests" / "data" / "oracle" / "Puma560.json"
FK_AGREE = 1e-12  # max abs element difference from the numpy reference
SUCCESS = 1e-10  # the common test: ‖[Δt; rotation angle]‖
RTB_TOL = 0.5 * SUCCESS**2  # rtb's tol bounds E = ½‖e‖²
SEED = 13
FAST_ROUNDS = 5  # FK and closed-form IK take `rounds` × this many rounds

PEERS = {  # distribution name -> what is used from it
    "roboticstoolbox-python": "roboticstoolbox: DHRobot.fkine, ETS.eval (C++), ETS.ik_LM (C++), "
                              "ETS.ikine_LM",
    "pin": "Pinocchio: forwardKinematics + updateFramePlacement",
    "eaik": "EAIK: DhRobot.IK, IK_batched (closed form, all solutions)",
    "ik-geo": "ik-geo: Robot.spherical_two_parallel(H, P).get_ik (closed form)",
}


@dataclass
class Counts:
    fk: int  # configurations for FK per call
    batch: int  # configurations per FK batch
    ik: int  # poses for the closed-form IK
    num: int  # targets for the numerical IK
    num_py: int  # targets for the pure-Python rtb ikine_LM (slow)
    rounds: int


FULL = Counts(fk=5000, batch=100_000, ik=5000, num=1000, num_py=100, rounds=9)
QUICK = Counts(fk=300, batch=5000, ik=300, num=40, num_py=10, rounds=3)


@dataclass
class Row:
    """One implementation of one task: time per item, and what its output checked to."""

    task: str
    impl: str
    run: Callable[[], object] | None  # processes `items` inputs once
    items: int
    check: str = ""
    kingen: bool = False  # the row the task's ratios refer to
    post: Callable[[], bool] | None = None  # after timing: is the last output still right?
    times: list[float] = field(default_factory=list)  # seconds per item, one per round

    def per_item(self) -> float:
        return statistics.median(self.times)


# ----------------------------------------------------------------------------- shared checks


def pose_error(T: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The one success test of every solver: ‖[Δt; θ]‖ for poses (..., 4, 4), Δt the
    translation difference and θ the angle of the rotation between them (atan2 form,
    accurate near 0). NaN in, NaN out (counted invalid)."""
    T, target = np.asarray(T, dtype=float), np.asarray(target, dtype=float)
    dt = np.linalg.norm(T[..., :3, 3] - target[..., :3, 3], axis=-1)
    R = np.swapaxes(T[..., :3, :3], -1, -2) @ target[..., :3, :3]
    v = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                  R[..., 1, 0] - R[..., 0, 1]], axis=-1)
    angle = np.arctan2(np.linalg.norm(v, axis=-1), np.trace(R, axis1=-2, axis2=-1) - 1)
    return np.hypot(dt, angle)


def solution_stats(robot: kingen.Robot, sols: list[np.ndarray], targets: np.ndarray,
                   qtrue: np.ndarray) -> dict[str, float]:
    """Closed-form IK output: returned / valid solutions (pose_error ≤ SUCCESS), poses
    with 8 valid ones, poses whose original q is among the valid ones (angles mod 2π)."""
    returned = valid = full = recovered = 0
    for q, T, qt in zip(sols, targets, qtrue, strict=True):
        q = np.asarray(q, dtype=float).reshape(-1, robot.n)
        q = q[~np.isnan(q).any(axis=1)]
        returned += len(q)
        if not len(q):
            continue
        ok = pose_error(reference.fkine(robot, q), T) <= SUCCESS
        valid += int(ok.sum())
        full += int(ok.sum() >= 8)
        d = np.abs(np.angle(np.exp(1j * (q[ok] - qt))))
        recovered += int(bool(len(d)) and bool((d.max(axis=1) < 1e-8).any()))
    return {"returned": returned, "valid": valid, "full": full, "recovered": recovered}


def ik_check(s: dict[str, float], n: int) -> str:
    return (f"{s['valid']}/{s['returned']} valid ({s['valid'] / n:.2f}/pose), "
            f"8 valid: {s['full']}/{n}, q recovered: {s['recovered']}/{n}")


def num_check(robot: kingen.Robot, Q: np.ndarray, T: np.ndarray,
              own: np.ndarray | None = None) -> str:
    err = pose_error(reference.fkine(robot, Q), T)
    ok = err <= SUCCESS
    text = f"success {100 * ok.mean():.1f} % ({int(ok.sum())}/{len(T)})"
    if ok.any():
        text += f", max err {err[ok].max():.1e}"
    if own is not None:
        text += f"; own flag {100 * np.mean(own):.1f} %"
    return text


# ----------------------------------------------------------------------------- machine


def machine() -> dict[str, str]:
    cpu = platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        cc = subprocess.run(["gcc", "--version"], capture_output=True, text=True,
                            check=True).stdout.splitlines()[0]
    except (OSError, subprocess.CalledProcessError):
        cc = "gcc: not found"
    return {"cpu": cpu, "cores": str(os.cpu_count()), "load": load(),
            "date": datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
            "os": f"{platform.system()} {platform.release()}", "cc": cc}


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def versions() -> dict[str, str]:
    out = {"python": platform.python_version(), "kingen": kingen.__version__,
           "numpy": np.__version__}
    for dist in ["cffi", *PEERS, "spatialmath-python"]:
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


# ----------------------------------------------------------------------------- the model


def dh_table(robot: kingen.Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(d, a, alpha) of a standard-DH, all-revolute model without offsets, base or tool:
    what every peer here is built from."""
    if robot.convention != "standard" or robot.structure != "R" * robot.n:
        raise SystemExit(f"{robot.name}: the peers are built from a standard DH table of "
                         "revolute joints")
    if robot.base or robot.tool or any(float(lk.offset) or lk.flip for lk in robot.links):
        raise SystemExit(f"{robot.name}: offsets, flips, base and tool are not mapped to "
                         "the peers here")
    return tuple(np.array([float(getattr(lk, k)) for lk in robot.links])
                 for k in ("d", "a", "alpha"))


def oracle_check(robot: kingen.Robot) -> str:
    """The model against the oracle's Puma (roboticstoolbox-python 1.5.0's numbers)."""
    data = json.loads(ORACLE.read_text())
    d, a, alpha = dh_table(robot)
    dd = max(max(abs(lk["d"] - x), abs(lk["a"] - y), abs(lk["alpha"] - z))
             for lk, x, y, z in zip(data["links"], d, a, alpha, strict=True))
    Q, T = np.array(data["samples"]["q"]), np.array(data["samples"]["T"])
    err = np.abs(reference.fkine(robot, Q) - T).max()
    return (f"model vs the oracle's Puma560.json: DH parameters differ by ≤ {dd:.1e}; "
            f"reference FK of its {len(Q)} samples max abs error {err:.1e}")


def hp_axes(robot: kingen.Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint axes H (N, 3), offsets P (N + 1, 3) between points on them (base origin
    first, tool origin last) and the tool's rotation R0, all in the base frame at q = 0,
    from kingen's numpy reference FK alone, so any revolute model works (DH or ETS,
    offsets, flips, base, tool). Turning joint j by 1 rad moves T(0) by a rotation D
    about its axis: h = vee(D_R − D_Rᵀ) / (2 sin 1), and a point c on it solves
    (I − D_R) c = D_t (least squares). This is EAIK's `HPRobot(H, P)`, whose tool rotation
    at q = 0 is the identity: its pose for kingen's T is T·diag(R0ᵀ, 1)."""
    n = robot.n
    T0 = reference.fkine(robot, np.zeros((1, n)))[0]
    Tj = reference.fkine(robot, np.eye(n))
    H, C = np.empty((n, 3)), np.empty((n, 3))
    for j in range(n):
        D = Tj[j] @ np.linalg.inv(T0)
        R, t = D[:3, :3], D[:3, 3]
        H[j] = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) \
            / (2 * np.sin(1.0))
        C[j] = np.linalg.lstsq(np.eye(3) - R, t, rcond=None)[0]
    return H, np.diff(np.vstack([np.zeros(3), C, T0[:3, 3]]), axis=0), T0[:3, :3]


def poe(robot: kingen.Robot) -> tuple[np.ndarray, np.ndarray]:
    """ik-geo's product of exponentials at q = 0: axes H (N, 3), offsets P (N + 1, 3).
    The points of joints 4 and 6 are moved along their axes to joint 5's origin, the
    wrist centre (the intersection ik-geo's spherical solver expects)."""
    F = robot.fkine_all(np.zeros(robot.n))
    H = F[1:robot.n + 1, :3, 2].copy()
    H[np.abs(H) < 1e-15] = 0.0
    points = F[:, :3, 3].copy()
    wc = points[5]
    for j in (4, 6):  # the wrist centre must lie on the axes of joints 4 and 6
        off = wc - points[j]
        if np.linalg.norm(off - (off @ H[j - 1]) * H[j - 1]) > 1e-12:
            raise SystemExit(f"{robot.name}: no spherical wrist at joints 4-6 for ik-geo")
        points[j] = wc
    return H, np.diff(points, axis=0)


# ----------------------------------------------------------------------------- timing


def interleave(rows: list[Row], rounds: int) -> None:
    """Run every row once per round, rotating the order, and record s/item."""
    live = [r for r in rows if r.run is not None]
    for r in live:
        r.run()  # warm-up
    for k in range(rounds):
        order = live[k % len(live):] + live[:k % len(live)]
        for r in order:
            t0 = time.perf_counter()
            r.run()
            r.times.append((time.perf_counter() - t0) / r.items)


def ratio(base: Row, peer: Row) -> str:
    """Median of the per-round ratios base/peer, with their 10th–90th percentiles."""
    r = [b / p for b, p in zip(base.times, peer.times, strict=True)]
    lo, hi = np.percentile(r, [10, 90])
    return f"{statistics.median(r):.3g} ({lo:.2g}–{hi:.2g})"


def fmt_time(s: float) -> str:
    if s < 1e-6:
        return f"{s * 1e9:.0f} ns"
    if s < 1e-3:
        return f"{s * 1e6:.2f} µs" if s < 1e-5 else f"{s * 1e6:.1f} µs"
    return f"{s * 1e3:.2f} ms"


# ----------------------------------------------------------------------------- the benchmark


class Bench:
    """Builds kingen's code and the peers, checks them, and collects the rows."""

    def __init__(self, counts: Counts, work: Path) -> None:
        self.c = counts
        self.robot = robot = kingen.load(str(MODEL))
        self.d, self.a, self.alpha = dh_table(robot)
        self.lim = np.array(robot.joint_limits(), dtype=float)
        self.notes: list[str] = [oracle_check(robot)]
        self.agree: list[tuple[str, float]] = []
        self.rows: list[Row] = []
        rng = np.random.default_rng(SEED)
        self.Qfk = rng.uniform(self.lim[:, 0], self.lim[:, 1], (counts.fk, robot.n))
        self.Tfk = reference.fkine(robot, self.Qfk)
        self.Qb = rng.uniform(self.lim[:, 0], self.lim[:, 1], (counts.batch, robot.n))
        self.Tb = reference.fkine(robot, self.Qb)
        self.Qik = rng.uniform(self.lim[:, 0], self.lim[:, 1], (counts.ik, robot.n))
        self.Tik = reference.fkine(robot, self.Qik)
        _, self.Tnum, self.Q0 = ikine_num.random_targets(robot, counts.num, SEED)
        files = kingen.generate(robot, ["c", "python"])
        self.built = harness.build(robot, files, work / "kingen")
        self.ffi, self.lib = self.built.ffi, self.built.lib
        self.py = self.built.py
        self.cext = harness.import_package(kingen.build_cext(robot, work / "cext"))
        self.peers: dict[str, object] = {}
        self.buffers: list[object] = []
        self.load_peers()

    def owned(self, buf):
        """Keep a cffi buffer alive for the whole run: the pointers `buf + k` that the
        timed loops use do not own it (once it is freed they read garbage, e.g. NaN,
        and the generated code returns at its input check)."""
        self.buffers.append(buf)
        return buf

    # ------------------------------------------------------------------ peers

    def load_peers(self) -> None:
        d, a, alpha = self.d, self.a, self.alpha
        try:
            import roboticstoolbox as rtb

            dh = rtb.DHRobot([rtb.RevoluteDH(d=d[i], a=a[i], alpha=alpha[i],
                                             qlim=self.lim[i]) for i in range(len(d))],
                             name=self.robot.name)
            self.peers["rtb"] = dh
            self.peers["rtb_ets"] = dh.ets()
        except ImportError as e:
            self.missing("roboticstoolbox-python", e)
        try:
            import pinocchio as pin

            self.peers["pin"] = self.pinocchio_model(pin)
        except ImportError as e:
            self.missing("pin", e)
        try:
            from eaik.IK_DH import DhRobot

            self.peers["eaik"] = DhRobot(alpha, a, d)
        except ImportError as e:
            self.missing("eaik", e)
        try:
            from ik_geo import Robot as IkGeo

            self.peers["ikgeo"] = IkGeo.spherical_two_parallel(*poe(self.robot))
        except ImportError as e:
            self.missing("ik-geo", e)

    def missing(self, dist: str, e: Exception) -> None:
        self.notes.append(f"SKIPPED {dist} ({PEERS[dist].split(':')[0]}): not importable "
                          f"({e}); install the extra: pip install -e '.[bench]'")

    def pinocchio_model(self, pin):
        """The chain as a Pinocchio Model built joint by joint: joint i (RZ) placed at
        the previous link's Tz(d) Tx(a) Rx(alpha), the tool an operational frame."""
        model = pin.Model()
        model.name = self.robot.name
        parent, placement = 0, pin.SE3.Identity()
        for i in range(len(self.d)):
            parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"j{i + 1}")
            ca, sa = np.cos(self.alpha[i]), np.sin(self.alpha[i])
            R = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
            placement = pin.SE3(R, np.array([self.a[i], 0.0, self.d[i]]))
        fid = model.addFrame(pin.Frame("tool", parent, 0, placement, pin.FrameType.OP_FRAME))
        return model, model.createData(), fid

    # ------------------------------------------------------------------ FK

    def agreement(self, name: str, T: np.ndarray, expected: np.ndarray) -> bool:
        err = float(np.abs(np.asarray(T, dtype=float) - expected).max())
        self.agree.append((name, err))
        return err <= FK_AGREE

    def fk_rows(self) -> None:
        robot, ffi, lib = self.robot, self.ffi, self.lib
        Q, Texp = self.Qfk, self.Tfk
        m, n = len(Q), robot.n
        task = "FK, per call from Python"
        fk = getattr(lib, f"{robot.name}_fkine")
        qall = self.owned(ffi.new("double[]", Q.size))
        qall[0:Q.size] = Q.reshape(-1).tolist()
        ptrs = [qall + n * i for i in range(m)]
        tbuf = ffi.new("double[]", 16)
        got = np.empty((m, 16))
        for i, p in enumerate(ptrs):
            fk(p, tbuf)
            got[i] = ffi.unpack(tbuf, 16)
        self.agreement("kingen C `_fkine` (cffi)", got.reshape(-1, 4, 4), Texp)

        def k_c() -> None:
            for p in ptrs:
                fk(p, tbuf)

        rows_q = list(Q)  # numpy rows: the peers' native input
        from_buffer = ffi.from_buffer

        def k_c_numpy() -> None:
            for q in rows_q:
                T = np.empty((4, 4))
                fk(from_buffer("double[]", q), from_buffer("double[]", T))

        pyfk = self.py.fkine
        qlists = Q.tolist()
        self.agreement("kingen generated Python `fkine`",
                       np.array([pyfk(q) for q in qlists[:200]]), Texp[:200])

        def k_py() -> None:
            for q in qlists:
                pyfk(q)

        self.rows += [
            Row(task, "kingen C `_fkine` via cffi, preallocated C buffers", k_c, m,
                kingen=True, post=lambda: np.abs(np.array(ffi.unpack(tbuf, 16))
                                                 - Texp[-1].reshape(-1)).max() <= FK_AGREE),
            Row(task, "kingen C `_fkine` via cffi, numpy q in, new numpy T out", k_c_numpy, m),
            Row(task, "kingen generated Python `fkine(q)` (lists)", k_py, m),
        ]
        if "rtb" in self.peers:
            dh, ets = self.peers["rtb"], self.peers["rtb_ets"]
            few = rows_q[:max(1, m // 10)]
            ok = self.agreement("rtb DHRobot.fkine", np.array([dh.fkine(q).A for q in few]),
                                Texp[:len(few)])

            def r_dh() -> None:
                for q in few:
                    dh.fkine(q)

            self.rows.append(Row(task, "rtb `DHRobot.fkine(q)` (Python, SE3 out)",
                                 r_dh if ok else None, len(few)))
            ok = self.agreement("rtb ETS.eval (C++)", np.array([ets.eval(q) for q in rows_q]),
                                Texp)

            def r_ets() -> None:
                for q in rows_q:
                    ets.eval(q)

            self.rows.append(Row(task, "rtb `ETS.eval(q)` (C++, ndarray out)",
                                 r_ets if ok else None, m))
        if "pin" in self.peers:
            import pinocchio as pin

            model, data, fid = self.peers["pin"]
            pfwd, upd = pin.forwardKinematics, pin.updateFramePlacement
            got = []
            for q in rows_q:
                pfwd(model, data, q)
                got.append(upd(model, data, fid).homogeneous)
            ok = self.agreement("Pinocchio forwardKinematics + updateFramePlacement",
                                np.array(got), Texp)

            def p_fk() -> None:
                for q in rows_q:
                    pfwd(model, data, q)
                    upd(model, data, fid)

            self.rows.append(Row(task, "Pinocchio `forwardKinematics` + "
                                 "`updateFramePlacement`", p_fk if ok else None, m))
        if "eaik" in self.peers:
            efwd = self.peers["eaik"].fwdKin
            ok = self.agreement("EAIK fwdKin", np.array([efwd(q) for q in rows_q]), Texp)

            def e_fk() -> None:
                for q in rows_q:
                    efwd(q)

            self.rows.append(Row(task, "EAIK `fwdKin(q)`", e_fk if ok else None, m))
        if "ikgeo" in self.peers:
            gfwd = self.peers["ikgeo"].forward_kinematics
            got = []
            for q in rows_q:
                R, t = gfwd(q)
                T = np.eye(4)
                T[:3, :3], T[:3, 3] = np.array(R).T, t  # its R comes back transposed
                got.append(T)
            ok = self.agreement("ik-geo forward_kinematics (R transposed)", np.array(got),
                                Texp)

            def g_fk() -> None:
                for q in rows_q:
                    gfwd(q)

            self.rows.append(Row(task, "ik-geo `forward_kinematics(q)`", g_fk if ok else None,
                                 m))

    def batch_rows(self) -> None:
        Q, Texp, m = self.Qb, self.Tb, len(self.Qb)
        task = f"FK, batch of M = {m:,}"
        cfk, pyb = self.cext.fkine_batch, self.py.fkine_batch
        self.agreement("kingen cext `fkine_batch`", cfk(Q), Texp)
        self.agreement("kingen generated numpy `fkine_batch`", pyb(Q), Texp)
        self.rows += [
            Row(task, "kingen cext `fkine_batch(Q)` (compiled, vector flags)",
                lambda: cfk(Q), m, kingen=True),
            Row(task, "kingen generated numpy `fkine_batch(Q)`", lambda: pyb(Q), m),
        ]
        if "rtb" in self.peers:
            ets = self.peers["rtb_ets"]
            ok = self.agreement("rtb ETS.eval(Q) batch (C++)", ets.eval(Q), Texp)
            self.rows.append(Row(task, "rtb `ETS.eval(Q)` (C++ batch)",
                                 (lambda: ets.eval(Q)) if ok else None, m))
            dh = self.peers["rtb"]
            few = Q[:max(1, m // 100)]
            ok = self.agreement("rtb DHRobot.fkine(Q)", dh.fkine(few).A, Texp[:len(few)])
            self.rows.append(Row(task, "rtb `DHRobot.fkine(Q)` (Python loop, SE3 out)",
                                 (lambda: dh.fkine(few)) if ok else None, len(few)))
        if "pin" in self.peers:
            self.notes.append("Pinocchio has no batch FK in its Python API: its per-call row "
                              "is the figure for many configurations too")

    # ------------------------------------------------------------------ closed-form IK

    def ik_rows(self) -> None:
        robot, ffi, lib = self.robot, self.ffi, self.lib
        T, qt, m = self.Tik, self.Qik, len(self.Tik)
        task = "closed-form IK, all solutions, per pose"
        nsol = self.cext.NSOL
        ik = getattr(lib, f"{robot.name}_ikine")
        tall = self.owned(ffi.new("double[]", T.size))
        tall[0:T.size] = T.reshape(-1).tolist()
        ptrs = [tall + 16 * i for i in range(m)]
        qbuf = ffi.new(f"double[{nsol}][{robot.n}]")
        sols = []
        for p in ptrs:
            ik(p, qbuf)
            sols.append(np.frombuffer(ffi.buffer(qbuf), dtype=float).copy())

        def k_c() -> None:
            for p in ptrs:
                ik(p, qbuf)

        cib = self.cext.ikine_batch
        self.rows += [
            Row(task, "kingen C `_ikine` via cffi, preallocated C buffers", k_c, m,
                ik_check(solution_stats(robot, sols, T, qt), m), kingen=True,
                post=lambda: np.array_equal(np.frombuffer(ffi.buffer(qbuf)), sols[-1],
                                            equal_nan=True)),
            Row(task, "kingen cext `ikine_batch(Ts)` (compiled batch)", lambda: cib(T), m,
                ik_check(solution_stats(robot, list(cib(T)), T, qt), m)),
        ]
        if "eaik" in self.peers:
            ebot = self.peers["eaik"]
            poses = list(T)
            got = [ebot.IK(p).Q for p in poses]

            def e_ik() -> None:
                for p in poses:
                    ebot.IK(p)

            batched = ebot.IK_batched(poses, 1)
            self.rows += [
                Row(task, "EAIK `IK(T)`", e_ik, m, ik_check(
                    solution_stats(robot, got, T, qt), m)),
                Row(task, "EAIK `IK_batched(Ts, 1 thread)`", lambda: ebot.IK_batched(poses, 1),
                    m, ik_check(solution_stats(robot, [s.Q for s in batched], T, qt), m)),
            ]
        if "ikgeo" in self.peers:
            gbot = self.peers["ikgeo"]
            args = [(np.ascontiguousarray(p[:3, :3].T), p[:3, 3].copy()) for p in T]
            get = gbot.get_ik
            got = [np.array([s[0] for s in get(R, t)]) for R, t in args]

            def g_ik() -> None:
                for R, t in args:
                    get(R, t)

            self.rows.append(Row(task, "ik-geo `get_ik(R, t)` (R passed transposed)", g_ik, m,
                                 ik_check(solution_stats(robot, got, T, qt), m)))

    # ------------------------------------------------------------------ numerical IK

    def num_rows(self) -> None:
        robot, ffi, lib = self.robot, self.ffi, self.lib
        T, Q0, m, n = self.Tnum, self.Q0, len(self.Tnum), robot.n
        task = "numerical IK, per solve"
        fn = getattr(lib, f"{robot.name}_ikine_num_info")
        opt = ffi.new("kg_ik_options *")
        getattr(lib, f"{robot.name}_ikine_num_defaults")(opt)
        tall = self.owned(ffi.new("double[]", T.size))
        qall = self.owned(ffi.new("double[]", Q0.size))
        tall[0:T.size] = T.reshape(-1).tolist()
        qall[0:Q0.size] = Q0.reshape(-1).tolist()
        tp = [tall + 16 * i for i in range(m)]
        qp = [qall + n * i for i in range(m)]
        out, info = ffi.new("double[]", n), ffi.new("kg_ik_info *")
        got, own = np.empty((m, n)), np.empty(m, dtype=bool)
        for i in range(m):
            own[i] = fn(tp[i], qp[i], opt, out, info) == 0
            got[i] = ffi.unpack(out, n)

        def k_c() -> None:
            for i in range(m):
                fn(tp[i], qp[i], opt, out, info)

        cnb = self.cext.ikine_num_batch
        st, Qc, _, _ = cnb(T, Q0)
        self.rows += [
            Row(task, f"kingen C `_ikine_num` via cffi (tol {opt.tol:g}, {opt.max_iter} it, "
                f"{opt.max_restarts} restarts)", k_c, m, num_check(robot, got, T, own),
                kingen=True, post=lambda: np.array_equal(ffi.unpack(out, n), got[-1])),
            Row(task, "kingen cext `ikine_num_batch(Ts, Q0)`", lambda: cnb(T, Q0), m,
                num_check(robot, Qc, T, st == 0)),
        ]
        if "rtb" in self.peers:
            ets = self.peers["rtb_ets"]
            poses, starts = list(T), list(Q0)
            for tol, label in ((RTB_TOL, f"tol = ½·(1e-10)² = {RTB_TOL:g}"),
                               (1e-6, "default tol 1e-6")):
                res = [ets.ik_LM(p, q0=q, tol=tol) for p, q in zip(poses, starts, strict=True)]
                check = num_check(robot, np.array([r.q for r in res]), T,
                                  np.array([bool(r.success) for r in res]))

                def r_lm(tol: float = tol) -> None:
                    for p, q in zip(poses, starts, strict=True):
                        ets.ik_LM(p, q0=q, tol=tol)

                self.rows.append(Row(task, f"rtb `ETS.ik_LM` (C++), {label} (30 it, 100 "
                                     "searches: its defaults)", r_lm, m, check))
            k = min(self.c.num_py, m)
            res = [ets.ikine_LM(p, q0=q, tol=RTB_TOL, seed=SEED)
                   for p, q in zip(poses[:k], starts[:k], strict=True)]
            check = num_check(robot, np.array([r.q for r in res]), T[:k],
                              np.array([bool(r.success) for r in res]))

            def r_py() -> None:
                for p, q in zip(poses[:k], starts[:k], strict=True):
                    ets.ikine_LM(p, q0=q, tol=RTB_TOL, seed=SEED)

            self.rows.append(Row(task, f"rtb `ETS.ikine_LM` (Python), tol {RTB_TOL:g}, first "
                                 f"{k} targets", r_py, k, check))
        self.notes.append("numerical IK: Pinocchio, EAIK and ik-geo ship no numerical IK "
                          "solver in their Python APIs (Pinocchio's CLIK is example code)")

    # ------------------------------------------------------------------ run

    def run(self) -> None:
        self.fk_rows()
        self.batch_rows()
        self.ik_rows()
        self.num_rows()
        tasks: dict[str, list[Row]] = {}
        for r in self.rows:
            tasks.setdefault(r.task, []).append(r)
        for rows in tasks.values():  # the short tasks get more rounds: noise hits them most
            many = not rows[0].task.startswith("numerical")
            interleave(rows, self.c.rounds * (FAST_ROUNDS if many else 1))
        for r in self.rows:
            if r.post is not None and not r.post():
                r.check = f"LAST OUTPUT WRONG AFTER TIMING: not a valid figure; {r.check}"


# ----------------------------------------------------------------------------- report


def table(bench: Bench, markdown: bool) -> str:
    head = ["task", "implementation", "time per item", "kingen/peer (p10–p90)", "check"]
    body = []
    base: Row | None = None
    for r in bench.rows:
        if r.kingen:
            base = r
        if r.run is None:
            body.append([r.task, r.impl, "not timed (FK disagrees)", "", r.check])
            continue
        rat = "1 (baseline)" if r is base else ratio(base, r)
        body.append([r.task, r.impl, fmt_time(r.per_item()), rat, r.check])
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|---|---|--:|--:|---|"]
        last = None
        for row in body:
            task = row[0] if row[0] != last else ""
            last = row[0]
            lines.append("| " + " | ".join([task, *row[1:]]) + " |")
        return "\n".join(lines)
    widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)),
             "  ".join("-" * w for w in widths)]
    for row in body:
        lines.append("  ".join(c.rjust(w) if i in (2, 3) else c.ljust(w)
                               for i, (c, w) in enumerate(zip(row, widths, strict=True)))
                     .rstrip())
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--markdown", action="store_true", help="print markdown tables")
    p.add_argument("--quick", action="store_true", help="small counts: a smoke run")
    p.add_argument("--rounds", type=int, help="interleaved timing rounds (default 9, quick 3)")
    args = p.parse_args(argv)
    counts = QUICK if args.quick else FULL
    if args.rounds:
        counts = dataclasses.replace(counts, rounds=args.rounds)
    started = time.perf_counter()
    mach, vers = machine(), versions()
    with tempfile.TemporaryDirectory(prefix="kingen-peers-") as tmp:
        bench = Bench(counts, Path(tmp))
        bench.run()
    bullet = "- " if args.markdown else "  "
    print(("### " if args.markdown else "") + "kingen peer benchmark: Puma 560 on its pedestal "
          f"({MODEL.relative_to(ROOT)})\n")
    print(f"{bullet}machine: {mach['cpu']}, {mach['cores']} cores, {mach['os']}; {mach['cc']}")
    print(f"{bullet}date: {mach['date']}; load average (1, 5, 15 min) at start {mach['load']}, "
          f"at end {load()}")
    print(f"{bullet}versions: " + ", ".join(f"{k} {v}" for k, v in vers.items()))
    print(f"{bullet}counts: FK {counts.fk:,} configurations per call, batch M = "
          f"{counts.batch:,}, closed-form IK {counts.ik:,} poses, numerical IK {counts.num:,} "
          f"targets ({counts.num_py} for rtb's Python ikine_LM); interleaved rounds: "
          f"{counts.rounds} for the numerical IK, {counts.rounds * FAST_ROUNDS} for the rest; "
          "medians")
    print(f"\n{bullet}FK agreement with kingen's numpy reference (max abs element; "
          f"timed only if ≤ {FK_AGREE:g}):")
    for name, err in bench.agree:
        print(f"  {'- ' if args.markdown else '  '}{name}: {err:.1e}"
              + ("" if err <= FK_AGREE else "  DISAGREES: not timed"))
    print()
    print(table(bench, args.markdown))
    print()
    notes = [
        "kingen/peer: the task's baseline row's time (kingen) over this row's for the same "
        "inputs, median of the per-round ratios and their 10th–90th percentiles in "
        "brackets (< 1: the baseline is faster; on kingen's own other rows it compares "
        "kingen with itself)",
        "check, IK: every returned solution through kingen's numpy reference FK and "
        f"pose_error = ‖[Δt; rotation angle]‖ ≤ {SUCCESS:g} (the same function for every "
        "solver); 'own flag' is the solver's reported success",
        *bench.notes,
    ]
    for note in notes:
        print(f"{bullet}{note}")
    print(f"{bullet}benchmark ran in {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
