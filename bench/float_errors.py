"""Single-precision C against the double reference, per model: FK position and rotation
errors, the IK residual (solutions evaluated in double) and reachability agreement.

    python bench/float_errors.py [--markdown]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import kingen  # noqa: E402
from kingen.verify import check  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    head = ["model", "FK position (m)", "FK rotation", "IK residual", "IK solutions",
            "reachability"]
    rows = []
    for path in sorted((ROOT / "models").glob("*.yaml")):
        robot = kingen.load(path)
        rep = check.check_float(robot, kingen.generate(robot, ["c"], reals=["float"]),
                                kingen.closed_form(robot))
        by = {r.function: r for r in rep.rows}
        ik = by.get("ikine residual")
        reach = by.get("ikine reachability")
        rows.append([robot.name, f"{by['fkine position'].max_error:.1e}",
                     f"{by['fkine rotation'].max_error:.1e}",
                     f"{ik.max_error:.1e}" if ik else "–",
                     ik.note.split(",")[0].replace("solutions ", "") if ik else "–",
                     ("agrees" if reach.max_error == 0 else "DIFFERS") if reach else "–"])
    if args.markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for r in rows:
            print("| " + " | ".join(r) + " |")
    else:
        w = [max(len(x) for x in col) for col in zip(head, *rows, strict=True)]
        for r in [head, *rows]:
            print("  ".join(x.ljust(n) for x, n in zip(r, w, strict=True)))
    print("1000 random configurations within limits + named ones per model; float C "
          "compiled with -O2, errors are max abs against kingen.verify.reference (double).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
