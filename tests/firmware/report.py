"""Code size and stack use of the generated C on Cortex-M, and how far the emulated
target's results are from the host's.

    python tests/firmware/report.py [MODEL ...] [--real double]

For each model (default: puma560 planar2r) and target (Cortex-M4F on mps2-an386,
Cortex-M7 on mps2-an500): cross-compiles the freshly generated C (-O2, strict warnings,
-Werror, -ffunction-sections -fstack-usage), runs tests/firmware/harness.c under QEMU and
prints, per function, the code bytes (`arm-none-eabi-nm --size-sort -S`), the stack
frame (`-fstack-usage`) and the deepest stack including the generated functions it calls
(`-fcallgraph-info=su`; libm and libgcc calls not counted); then the whole image
(`arm-none-eabi-size`) and the max abs difference target vs host (fkine against the
numpy reference, every other function against the host-compiled C).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fwbuild as fw  # noqa: E402

import kingen  # noqa: E402
from kingen.verify import harness, reference  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def _angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = np.abs(a - b)
    return np.minimum(d, np.abs(d - 2 * math.pi))


def _residual(robot, Q: np.ndarray, target: np.ndarray, size: int) -> float:
    """Max |reference FK(Q) - target| (position only for arms that do not resolve the
    full orientation)."""
    err = np.abs(fw.pose_to_target(robot, reference.fkine(robot, Q), size) - target)
    if size == robot.pose_shape[0] ** 2 and robot.n < 3 * (robot.pose_shape[0] - 2):
        err = err.reshape(len(err), *robot.pose_shape)[:, :-1, -1]
    return float(err.max())


def differences(robot, host, b: fw.Build, out: fw.Output, real: str = "double"
                ) -> dict[str, float]:
    """Max abs difference target vs host (the host's double C) per function; IK angles
    only where both are finite."""
    ffi, lib, name = host.ffi, host.lib, robot.name
    Q = b.cases.Q
    diffs = {"fkine (vs numpy reference)": float(np.max(np.abs(
        out.q["fkine"] - reference.fkine(robot, Q).reshape(len(Q), -1))))}
    for fn in fw.q_functions(b.header, real):
        sizes = [p.dims[0] for p in fn.params[1:]]
        rows = []
        for q in Q:
            qb = ffi.new("double[]", q.tolist())
            outs = [ffi.new("double[]", n) for n in sizes]
            r = getattr(lib, f"{name}_{fn.name}")(qb, *outs)
            vals = [x for o, n in zip(outs, sizes, strict=True) for x in ffi.unpack(o, n)]
            rows.append(vals + ([r] if fn.ret == real else []))
        diffs[fn.name] = float(np.max(np.abs(out.q[fn.name] - np.array(rows))))
    if b.cases.targets is not None:
        nsol, dof = b.header.nsol, b.header.dof
        size = fw.ik_target_size(b.header)
        worst = worst_c = resid = 0.0
        mismatches = 0
        for c, t in enumerate(b.cases.targets):
            tb = ffi.new("double[]", t.tolist())
            qb = ffi.new(f"double[{nsol}][{dof}]")
            getattr(lib, f"{name}_ikine")(tb, qb)
            host_q = np.array([ffi.unpack(qb[k], dof) for k in range(nsol)])
            got = out.ik[c][1].reshape(nsol, dof)
            valid = np.all(np.isfinite(got), axis=1)
            mismatches += int(np.sum(valid != np.all(np.isfinite(host_q), axis=1)))
            ok = np.isfinite(got) & np.isfinite(host_q)
            if ok.any():
                worst = max(worst, float(_angle_diff(got[ok], host_q[ok]).max()))
            if valid.any():
                resid = max(resid, _residual(robot, got[valid], t, size))
            for k in range(nsol):
                qc = ffi.new(f"double[{dof}]")
                getattr(lib, f"{name}_ikine_config")(tb, k, qc)
                hq, gq = np.array(ffi.unpack(qc, dof)), out.ikc[c, k][1]
                ok = np.isfinite(hq) & np.isfinite(gq)
                if ok.any():
                    worst_c = max(worst_c, float(_angle_diff(gq[ok], hq[ok]).max()))
        diffs["ikine (angles)"] = worst
        diffs["ikine_config (angles)"] = worst_c
        diffs["ikine residual |FK(q) - target|"] = resid
        diffs["ikine rows valid on one side only"] = mismatches
    return diffs


def collect(models: list[str], real: str = "double", workdir: Path | None = None) -> dict:
    """Build, run and measure every model on every target."""
    fw.require_tools()
    results = {}
    with tempfile.TemporaryDirectory(prefix="kingen-fw-") as tmp:
        work = workdir or Path(tmp)
        for m in models:
            robot = kingen.load(ROOT / "models" / f"{m}.yaml")
            host = harness.build(robot, fw.render_c(robot), work / m / "host",
                                 kingen.closed_form(robot))
            files = fw.render_c(robot, real)
            for tname, target in fw.TARGETS.items():
                b = fw.build(robot, files, target, work / m / tname, real)
                r = fw.run_qemu(b.elf, target)
                out = fw.parse_output(r.stdout + r.stderr, real)
                assert r.returncode == 0 and out.complete, (m, tname, r.returncode)
                results[m, tname] = {
                    "sizes": fw.function_sizes(b), "stack": fw.stack_usage(b),
                    "worst": fw.stack_worst(b), "image": fw.image_size(b),
                    "object": fw.object_size(b), "diff": differences(robot, host, b, out, real),
                    "functions": [f.symbol for f in b.header.functions.values()],
                    "measured": {f"{b.header.model}_{k}": v for k, v in out.stack.items()},
                }
    return results


def table(results: dict, models: list[str]) -> str:
    targets = list(fw.TARGETS)
    lines = []
    for m in models:
        lines.append(f"\n{m}: code bytes / stack frame / deepest static stack (generated "
                     "callees) / measured stack (libm included, -: not run)")
        head = f"| {'function':<30} |" + "".join(f" {t:>27} |" for t in targets)
        lines += [head, "|" + "-" * 32 + "|" + "|".join("-" * 29 for _ in targets) + "|"]
        for sym in results[m, targets[0]]["functions"]:
            cells = []
            for t in targets:
                r = results[m, t]
                meas = r["measured"].get(sym)
                meas = "-" if meas is None else f"<={meas}" if meas <= 32 else str(meas)
                cells.append(f"{r['sizes'].get(sym, 0):>6} / {r['stack'][sym][0]:>4} / "
                             f"{r['worst'][sym]:>4} / {meas:>4}")
            lines.append(f"| {sym:<30} |" + "".join(f" {c:>27} |" for c in cells))
        for t in targets:
            o, i = results[m, t]["object"], results[m, t]["image"]
            lines.append(f"{t}: generated object text {o['text']} B (data {o['data']}, bss "
                         f"{o['bss']}); whole test image text {i['text']} B, data {i['data']}, "
                         f"bss {i['bss']} (harness, startup, newlib libm included)")
        lines.append("max abs difference target vs host:")
        for t in targets:
            d = results[m, t]["diff"]
            lines.append(f"  {t}: " + ", ".join(f"{k} {v:.3g}" for k, v in d.items()))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("models", nargs="*", default=["puma560", "planar2r"])
    ap.add_argument("--real", default="double", choices=["double", "float"])
    args = ap.parse_args(argv)
    results = collect(args.models, args.real)
    flags = " ".join(fw.STRICT) + " -O2"
    print(f"arm-none-eabi-gcc {flags}; targets: " + "; ".join(
        f"{t.name} = {' '.join(t.cpu)} on qemu -M {t.machine}" for t in fw.TARGETS.values()))
    print(table(results, args.models))
    return 0


if __name__ == "__main__":
    sys.exit(main())
