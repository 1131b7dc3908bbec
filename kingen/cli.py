"""Command line: `kingen MODEL.yaml --lang c|python|all [--out DIR] [--check]`,
`kingen show MODEL.yaml`, `kingen factor ETS|MODEL.yaml`.

Exit status: 0 success, 1 generated code failed its numerical check, 2 bad input or usage.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path

from . import __version__
from .errors import CheckError, KingenError

EXIT_OK, EXIT_CHECK_FAILED, EXIT_USAGE = 0, 1, 2

DESCRIPTION = """\
kingen derives closed-form kinematics of a serial robot arm with sympy and emits
optimised C99 and Python, checked against an independent numpy reference.

commands:
  kingen MODEL.yaml [--lang c|python|all] [--out DIR] [--check]
                             generate code for a model (default: all languages,
                             into generated/<name>/)
  kingen show MODEL.yaml     print the model: DH table or ETS, structure, base, tool
  kingen factor ETS|MODEL    factorise an ETS into DH form (see kingen factor --help)
  kingen ik MODEL.yaml [--show|--latex]
                             print the derived closed-form inverse kinematics

exit status: 0 success, 1 generated code failed its check, 2 bad input or usage
"""


class _Parser(argparse.ArgumentParser):
    """argparse with exit status 2 and a one-line error, as for every bad input."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def _generate_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="kingen", description=DESCRIPTION,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("model", metavar="MODEL.yaml", help="robot model file (see README)")
    p.add_argument("--lang", choices=("c", "python", "all"), default="all",
                   help="output language (default: all)")
    p.add_argument("--out", metavar="DIR", help="output folder (default: generated/<name>/)")
    p.add_argument("--real", choices=("double", "float", "both"), default="double",
                   help="C floating-point type: double (<name>.c), float (<name>_f.c with "
                        "<name>_f_* functions, sinf/cosf, F literals) or both (default: double)")
    p.add_argument("--check", action="store_true",
                   help="compile and import the generated code and compare it with the numpy "
                        "reference at 1000 random and every named configuration before "
                        "writing; exit 1 above 1e-12")
    p.add_argument("--version", action="version", version=f"kingen {__version__}")
    return p


def _generate(argv: list[str]) -> int:
    from . import check, emit
    from .parse import load

    args = _generate_parser().parse_args(argv)
    robot = load(args.model)
    langs = list(emit.LANGUAGES) if args.lang == "all" else [args.lang]
    reals = ("double", "float") if args.real == "both" else (args.real,)
    files = emit.render(robot, langs, reals=reals)
    if args.check:
        report = check.check(robot, files)
        if "c" in langs and "float" in reals:
            report.rows += check.check_float(robot, files).rows
        print(report.table())
        if not report.ok:
            print(f"kingen: check failed for {robot.name}; nothing written", file=sys.stderr)
            return EXIT_CHECK_FAILED
    out = Path(args.out) if args.out else Path("generated") / robot.name
    try:
        written = emit.write_files(files, out)
    except OSError as e:
        raise KingenError(f"cannot write output: {e.strerror}: {e.filename}", str(out)) from None
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def _show(argv: list[str]) -> int:
    from .parse import load

    p = _Parser(prog="kingen show", description="Print a model: its DH table or ETS, "
                "structure string, base, tool, parameters and named configurations.")
    p.add_argument("model", metavar="MODEL.yaml")
    args = p.parse_args(argv)
    print(load(args.model).describe())
    return EXIT_OK


def _ik(argv: list[str]) -> int:
    from .ikine import solve_for
    from .parse import load

    p = _Parser(prog="kingen ik", description="Derive the closed-form inverse kinematics "
                "of a model and print the solution steps (the class recognised, the branch "
                "signs and every step as q = …).")
    p.add_argument("model", metavar="MODEL.yaml")
    p.add_argument("--show", action="store_true", help="print the steps (the default)")
    p.add_argument("--latex", action="store_true", help="print the steps as LaTeX")
    args = p.parse_args(argv)
    sol = solve_for(load(args.model))
    print("\n".join(sol.latex()) if args.latex else sol.describe())
    return EXIT_OK


def _factor(argv: list[str]) -> int:
    from .factor import cli

    return cli(argv)


COMMANDS: dict[str, Callable[[list[str]], int]] = {"show": _show, "factor": _factor,
                                                    "ik": _ik}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        if argv and argv[0] in COMMANDS:
            return COMMANDS[argv[0]](argv[1:])
        if not argv:
            _generate_parser().print_usage(sys.stderr)
            print("kingen: error: no model given (see `kingen --help`)", file=sys.stderr)
            return EXIT_USAGE
        return _generate(argv)
    except KingenError as e:
        print(f"kingen: {e}", file=sys.stderr)
        return EXIT_CHECK_FAILED if isinstance(e, CheckError) else EXIT_USAGE
    except KeyboardInterrupt:
        return 130
    except Exception as e:  # never a traceback for users; KINGEN_DEBUG=1 shows it
        if os.environ.get("KINGEN_DEBUG"):
            raise
        print(f"kingen: internal error: {type(e).__name__}: {e} (please report this; "
              "KINGEN_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 70


if __name__ == "__main__":
    sys.exit(main())
