"""Command line: `kingen MODEL.yaml --lang c|python|all [--out DIR] [--check]`,
`kingen show MODEL.yaml`, `kingen factor ETS|MODEL.yaml`, `kingen ik MODEL.yaml`.

Exit status: 0 success, 1 generated code failed its numerical check, 2 bad input or
usage, 3 (`kingen ik`) the model has no closed-form IK, 70 an internal error (a bug in
kingen, e.g. a non-finite literal about to be emitted), 141 the reader of the output
went away (`| head`), as for a program ended by SIGPIPE.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import sympy as sp

from . import api, plot
from .codegen import backends, emit
from .kinematics.ikine import IKError
from .model.bounds import check_value
from .model.errors import CheckError, CodegenError, KingenError, LimitError, ModelError
from .model.expr import ExprError, parse_value
from .model.parse import check_identifier, free_joint_error, load, load_text, parse_ets
from .model.values import ETS
from .model.writers import urdf_yaml, write_atomic
from .verify import check, urdf
from .verify.batch import check_batch
from .version import __version__

EXIT_OK, EXIT_CHECK_FAILED, EXIT_USAGE, EXIT_NO_CLOSED_FORM, EXIT_LIMIT = 0, 1, 2, 3, 4
TIME_LIMIT = 300.0  # CPU seconds for one model's derivation, generation and check
EXIT_INTERNAL = 70  # a bug in kingen (EX_SOFTWARE)
EXIT_BROKEN_PIPE = 128 + 13  # SIGPIPE

DESCRIPTION = """\
kingen derives closed-form kinematics of a serial robot arm with sympy and emits
optimised C99 and Python, checked against an independent numpy reference.

commands:
  kingen MODEL.yaml [--lang c|python|all] [--out DIR] [--check] [--batch]
                             generate code for a model (default: all languages,
                             into generated/<name>/); --batch adds the vectorisable
                             batch C; --lang cext builds the compiled Python module
                             (into build/<name>_cext/)
  kingen ARM.urdf [--base LINK] [--tip LINK] [--name NAME] [--no-snap] ...
                             the same from a URDF: the chain from --base (default:
                             the root link) to --tip (default: the one leaf link)
  kingen import ARM.urdf [--base LINK] [--tip LINK] [-o ARM.yaml]
                             write the URDF chain as a kingen model file
  kingen plot MODEL [--q Q1,Q2,…|--config NAME] -o ARM.png
                             draw the arm's skeleton (needs matplotlib)
  kingen show MODEL.yaml     print the model: DH table or ETS, structure, base, tool
  kingen factor ETS|MODEL    factorise an ETS into DH form (see kingen factor --help)
  kingen ik MODEL.yaml [--show|--latex]
                             print the derived closed-form inverse kinematics

exit status: 0 success, 1 generated code failed its check, 2 bad input or usage,
  3 `kingen ik`: no closed-form IK for this model (the numerical IK covers it),
  4 the work ran past --time-limit (nothing written), 70 an internal error (a bug:
  please report it)
"""


class _Parser(argparse.ArgumentParser):
    """argparse with exit status 2 and a one-line error, as for every bad input."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def _model_arguments(p: argparse.ArgumentParser, what: str = "robot model file (YAML, "
                     "see README) or URDF, or - for standard input") -> None:
    """The model argument and the URDF chain options, shared by every command."""
    p.add_argument("model", metavar="MODEL", help=what)
    g = p.add_argument_group("URDF models")
    g.add_argument("--base", metavar="LINK", help="first link of the chain (default: the "
                   "root link)")
    g.add_argument("--tip", metavar="LINK", help="last link of the chain (default: the one "
                   "leaf link; a tree with several leaves needs it)")
    g.add_argument("--name", help="robot name, the C prefix and Python module (default: the "
                   "URDF's robot name)")
    g.add_argument("--no-snap", dest="snap", action="store_false",
                   help="keep decimal angles literal (default: angles within 1e-9 of a "
                   "multiple of pi/12, and direction cosines within 1e-9 of 0 or ±1, are "
                   "read as exact; this applies to YAML models too)")
    f = p.add_argument_group("7- and 8-joint arms")
    f.add_argument("--free-joint", metavar="K[,K2]", dest="free_joint",
                   help="the joint (1-based) the closed-form IK leaves free: "
                   "<name>_ikine_free(T, qfree, q) takes its value (default: the model's "
                   "free_joint, else the first of joints 3, 7, 1, 2, 4, 5, 6 whose locking "
                   "leaves a solvable 6-joint chain); two joints K,K2 for an 8-joint arm, "
                   "qfree[2] (default: the first pair that leaves one, prismatic joints "
                   "first)")


def _generate_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="kingen", description=DESCRIPTION,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    _model_arguments(p)
    p.add_argument("--lang", choices=("c", "python", "all", "cext"), default="all",
                   help="output language (default: all: c and python); cext builds the "
                        "compiled Python module <name>_cext (cffi, numpy entry points) "
                        "as a package folder in --out (default: build/)")
    p.add_argument("--out", metavar="DIR", help="output folder (default: generated/<name>/; "
                   "--lang cext: build/)")
    p.add_argument("--real", choices=("double", "float", "both"), default="double",
                   help="C floating-point type: double (<name>.c), float (<name>_f.c with "
                        "<name>_f_* functions, sinf/cosf, F literals) or both (default: double)")
    p.add_argument("--batch", action="store_true",
                   help="also write <name>_batch.h/.c: <name>_fkine_batch, _jacob0_batch, "
                        "_ikine_batch and _ikine_num_batch over arrays of n items, written "
                        "for gcc to vectorise (see docs/generated-code.md for the flags); "
                        "needs the double C (--lang c or all)")
    p.add_argument("--check", action="store_true",
                   help="compile and import the generated code and compare it with the numpy "
                        "reference at 1000 random and every named configuration before "
                        "writing; prints a table with each row's tolerance (1e-12 for "
                        "poses) and exits 1, writing nothing, if a row is above it")
    p.add_argument("--time-limit", metavar="SECONDS", type=float, default=TIME_LIMIT,
                   help=f"stop with exit status 4, writing nothing, once the derivation, "
                   f"generation and check have used this much CPU time (default: "
                   f"{TIME_LIMIT:g}; 0: no limit)")
    p.add_argument("--version", action="version", version=f"kingen {__version__}")
    return p


def _generate(argv: list[str]) -> int:
    args = _generate_parser().parse_args(argv)
    robot = _load(args)
    langs = list(backends.LANGUAGES) if args.lang == "all" else [args.lang]
    reals = backends.REALS if args.real == "both" else (args.real,)
    if args.lang == "cext" and args.real != "double":
        raise ModelError("--lang cext builds the double C: expected --real double")
    if args.batch and args.lang != "cext" and ("c" not in langs or "double" not in reals):
        raise ModelError("--batch writes the double C's batch functions: expected --lang c "
                         "or all, with --real double or both")
    if args.time_limit < 0:
        raise ModelError("--time-limit must be 0 (no limit) or a number of seconds")
    with api.time_limit(args.time_limit, f"generating {robot.name}", robot.path or None):
        files = api.generate(robot, langs, reals, args.batch)
        solution = api.closed_form(robot)  # memoised: the one generate used
        print(f"kingen: note: {_ik_note(robot, solution)}", file=sys.stderr)
        report = None
        if args.check:
            report = check.check(robot, files, solution)
            if backends.C_FLOAT in backends.select(langs, reals):
                report.rows += check.check_float(robot, files, solution).rows
            if args.batch:
                report.rows += check_batch(robot, files, solution).rows
    if report is not None:
        print(report.table())
        if not report.ok:
            print(f"kingen: check failed for {robot.name}; nothing written", file=sys.stderr)
            return EXIT_CHECK_FAILED
    if args.lang == "cext":
        package = api.build_cext(robot, Path(args.out or "build"), files)
        print(f"built {package} (import {package.name} with {package.parent} on sys.path)")
        return EXIT_OK
    out = Path(args.out) if args.out else Path("generated") / robot.name
    try:
        written = emit.write_files(files, out)
    except OSError as e:
        raise KingenError(f"cannot write output: {e.strerror}: {e.filename}", str(out)) from None
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def _load(args: argparse.Namespace, note: bool = True):
    """The model `args.model` names, with the URDF chain options; `-` reads it from
    standard input (errors name `<stdin>`). Prints a note listing what was snapped and
    how much that moves the pose (against the literal URDF, else the literal model)."""
    path = args.model
    if path == "-":
        text = sys.stdin.read()
        robot = load_text(text, "<stdin>", snap=args.snap)

        def literal():
            return load_text(text, "<stdin>", snap=False)
    elif not path.strip():
        raise ModelError("no model given: expected a model file (MODEL.yaml or ARM.urdf), "
                         "or - for standard input")
    else:
        robot = load(path, args.base, args.tip, args.name, args.snap)

        def literal():
            return load(path, args.base, args.tip, args.name, False)
    free = getattr(args, "free_joint", None)
    if free is not None:
        where = robot.path or None
        parts = free.split(",")
        if robot.n not in (7, 8) or robot.planar:
            raise ModelError(free_joint_error(robot.structure, robot.planar, [], "--free-joint"),
                             where)
        if not all(x.strip().isdigit() and 1 <= int(x) <= robot.n for x in parts):
            what = "a revolute joint" if robot.n == 7 else "joints"
            raise ModelError(f"--free-joint must name {what} 1 … {robot.n}"
                             f"{', two for an 8-joint arm (K,K2)' if robot.n == 8 else ''}, "
                             f"not {free!r}", where)
        ks = [int(x) for x in parts]
        why = free_joint_error(robot.structure, robot.planar, ks, "--free-joint")
        if why is not None:
            if robot.n == 7 and len(ks) == 1:  # the one-joint wording users know
                why = f"--free-joint must name a revolute joint 1 … {robot.n}, not {ks[0]}"
            raise ModelError(why, where)
        robot = replace(robot, free_joint=tuple(sorted(k - 1 for k in ks)))
    if note and robot.snaps:
        shown = "; ".join(str(s) for s in robot.snaps[:6])
        more = f"; … ({len(robot.snaps)} in all)" if len(robot.snaps) > 6 else ""
        # the literal model is read again only where no URDF is at hand to compare with
        lit = None if robot.urdf is not None and urdf.urdf_chain(robot) else literal()
        diff = urdf.snap_pose_difference(robot, lit)
        against = ""
        if diff is not None:
            what, dp, dr = diff
            against = (f"; largest FK difference against the literal {what}: {dp:.1e} "
                       f"{robot.units or 'm'} in position, {dr:.1e} rad in orientation over "
                       f"{urdf.samples(robot).shape[0]} configurations")
        print(f"kingen: note: read {len(robot.snaps)} decimal values as exact ({shown}{more})"
              f"{against}; --no-snap keeps them literal", file=sys.stderr)
    return robot


def _ik_note(robot, solution) -> str:
    """Which IK the generated code has (one line)."""
    if solution is None:
        why = api.ik_failure(robot).removesuffix("; use the numerical IK")
        return (f"no closed-form IK ({why}); emitted the numerical IK "
                f"{robot.name}_ikine_num")
    if solution.free is not None and len(solution.free) == 2:
        a, b = (k + 1 for k in solution.free)
        return (f"closed-form IK: {solution.cls}, {solution.nsol} solutions for each value "
                f"of joints {a} and {b} ({robot.name}_ikine_free with qfree[2]; no "
                f"_ikine_nearest for two free joints), and the numerical IK "
                f"{robot.name}_ikine_num")
    if solution.free is not None:
        return (f"closed-form IK: {solution.cls}, {solution.nsol} solutions for each value "
                f"of joint {solution.free[0] + 1} ({robot.name}_ikine_free, "
                f"{robot.name}_ikine_nearest), and the numerical IK {robot.name}_ikine_num")
    return (f"closed-form IK: {solution.cls}, {solution.nsol} solutions ({robot.name}_ikine, "
            f"{robot.name}_ikine_config, {robot.name}_ikine_nearest), and the numerical IK "
            f"{robot.name}_ikine_num")


def _show(argv: list[str]) -> int:
    p = _Parser(prog="kingen show", description="Print a model: its DH table or ETS, "
                "structure string, base, tool, parameters and named configurations.")
    _model_arguments(p)
    args = p.parse_args(argv)
    print(_load(args).describe())
    return EXIT_OK


def _ik(argv: list[str]) -> int:
    p = _Parser(prog="kingen ik", description="Derive the closed-form inverse kinematics "
                "of a model and print the solution steps (the class recognised, the branch "
                "signs and every step as q = …).")
    _model_arguments(p)
    p.add_argument("--show", action="store_true", help="print the steps (the default)")
    p.add_argument("--latex", action="store_true", help="print the steps as LaTeX")
    args = p.parse_args(argv)
    robot = _load(args)
    try:
        sol = api.solve_ik(robot)
    except IKError as e:
        why = e.message.removesuffix("; use the numerical IK")
        print(f"kingen: {args.model}: no closed-form IK: {why}; the numerical IK "
              f"({robot.name}_ikine_num, generated by `kingen {args.model}`) covers this "
              "arm", file=sys.stderr)
        return EXIT_NO_CLOSED_FORM
    print("\n".join(sol.latex()) if args.latex else sol.describe())
    return EXIT_OK


FACTOR_DESCRIPTION = """\
Factorise an elementary transform sequence into Denavit-Hartenberg form:
ETS(q) = base · A_1(q1) ⋯ A_N(qN) · tool, exactly, with the named constants kept
symbolic.  Standard DH links are A = Rz(θ) Tz(d) Tx(a) Rx(α); --modified gives Craig's
A = Rx(α_{j-1}) Tx(a_{j-1}) Rz(θ) Tz(d).  The result is checked numerically before it
is printed.

The source is an ETS string such as "Rz(q1) Rx(q2) Ty(L1) Rx(q3) Tz(L2)" or a model file.
For an ETS model the base and tool are folded in; a DH model is regrouped into the
requested convention."""

FACTOR_EPILOG = """\
output (one of):
  default   the factors in the reference notation, angles in degrees, e.g.
            DH(q1+90, 0, 0, 90).DH(q2, 0, L1, 0).DH(q3-90, 0, -L2, 0).Rz(+90).Rx(-90).Rz(-90)
  --table   the DH table with offsets, base and tool
  --yaml    a kingen DH model file (needs a value for every named constant)
  --rtb     Python that builds a roboticstoolbox-python DHRobot

examples:
  kingen factor "Rz(q1) Rx(q2) Ty(L1) Rx(q3) Tz(L2)"
  kingen factor "Rz(q1) Tx(a1) Rz(q2) Tx(a2)" --planar --table
  kingen factor "Rz(q1) Tx(L1) Rz(q2)" --yaml -p L1=0.5
  kingen factor models/leg.yaml --modified --yaml -o leg_mdh.yaml

exit status: 0 success, 2 bad input or usage"""


def _factor_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="kingen factor", description=FACTOR_DESCRIPTION, epilog=FACTOR_EPILOG,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("source", metavar="ETS|MODEL.yaml",
                   help="an ETS string (quote it) or a model file")
    p.add_argument("--modified", action="store_true",
                   help="modified (Craig) DH instead of standard DH")
    p.add_argument("--planar", action="store_true",
                   help="the ETS string is planar (ETS2: only Tx, Ty, Rz); it factors to "
                   "planar DH (all alpha = 0)")
    p.add_argument("--spatial", action="store_true",
                   help="factor a planar chain as a spatial one (DH in 3-D), e.g. for a "
                   "planar prismatic joint, which planar DH cannot express")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--table", action="store_true", help="print the DH table")
    out.add_argument("--yaml", action="store_true", help="print a kingen DH model file")
    out.add_argument("--rtb", action="store_true",
                     help="print Python for a roboticstoolbox-python DHRobot")
    p.add_argument("-o", "--output", metavar="FILE",
                   help="write the output to FILE (atomically) instead of stdout")
    p.add_argument("--name", help="robot name for --yaml and --rtb (default: the model's "
                   "name, or 'factored')")
    p.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE",
                   help="value of a named constant, for --yaml and --rtb (repeatable)")
    return p


def _is_model_path(src: str) -> bool:
    if src == "-" or src.lower().endswith((".yaml", ".yml")):
        return True
    return "(" not in src and Path(src).is_file()


def _parse_params(items: list[str]) -> dict[sp.Symbol, sp.Expr]:
    def no_names(name: str, col: int) -> sp.Expr:
        raise ExprError(f"unknown name {name!r}: expected a number, `pi` or `Ndeg`", col)

    out: dict[sp.Symbol, sp.Expr] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep:
            raise ModelError(f"--param {item!r}: expected NAME=VALUE")
        if (why := check_identifier(name, "parameter name")) is not None:
            raise ModelError(f"--param {item!r}: {why}")
        try:
            value = check_value(parse_value(text.strip(), no_names), None, 1)
            out[sp.Symbol(name, real=True)] = value
        except ExprError as e:
            raise ModelError(f"--param {item!r}: {e}") from None
    return out


def _factor(argv: list[str]) -> int:
    """`kingen factor ETS|MODEL.yaml [--modified] [--table|--yaml|--rtb] [-o FILE]`."""
    p = _factor_parser()
    args = p.parse_args(argv)
    convention = "modified" if args.modified else "standard"
    params = _parse_params(args.param)
    meta: dict = {}
    if _is_model_path(args.source):
        if args.planar:
            p.error("--planar is for ETS strings; a model file says `planar: true` itself")
        robot = _load(argparse.Namespace(model=args.source, base=None, tip=None, name=None,
                                         snap=True))
        if args.spatial and robot.planar:
            if robot.convention != "ets":
                p.error("--spatial is for ETS models")
            f = api.factor(ETS(robot.full_chain().ets, False), convention)
        else:
            f = api.convert(robot, convention)
        values = dict(robot.parameters)
        values.update(params)
        name = args.name or robot.name
        meta = {"description": robot.description, "manufacturer": robot.manufacturer,
                "units": robot.units if robot.units != "m" else "",
                "source": robot.source, "qlim": robot.qlim, "configs": robot.configs}
    else:
        def resolve(pname: str, col: int) -> sp.Expr:
            if (why := check_identifier(pname, "constant")) is not None:
                raise ExprError(why, col)
            return sp.Symbol(pname, real=True)

        ets = parse_ets(args.source, planar=args.planar, resolve=resolve,
                        where=("ETS", 1))
        f = api.factor(ETS(ets.ets, False) if args.spatial else ets, convention)
        values = params
        name = args.name or "factored"
    unknown = sorted(s.name for s in params if s not in f.symbols())
    if unknown:
        raise ModelError(f"--param {unknown[0]}: no such constant in the factorisation")
    if args.yaml:
        text = f.to_yaml(name, values, **meta)
    elif args.rtb:
        text = f.to_rtb(name, values)
    elif args.table:
        text = f.table()
    else:
        text = str(f) + "\n"
    if args.output:
        write_atomic(args.output, text)
        print(f"wrote {args.output}")
    else:
        sys.stdout.write(text)
    return EXIT_OK



IMPORT_DESCRIPTION = """\
Convert the chain of a URDF, from --base to --tip, into a kingen model file (an ETS,
one line per URDF joint: its origin, then its motion), recording the URDF's file name,
SHA-256, base and tip links and joint names. `kingen ARM.yaml` then generates exactly
the code `kingen ARM.urdf` does.

examples:
  kingen import ur5_robot.urdf --tip tool0 -o models/ur5.yaml
  kingen import baxter.urdf --base torso --tip left_hand --name baxter_left

exit status: 0 success, 2 bad input or usage (nothing is written)"""


def _plot(argv: list[str]) -> int:
    """`kingen plot MODEL [--q Q1,Q2,…|--config NAME] -o ARM.png`."""
    p = _Parser(prog="kingen plot", description="Draw a model's skeleton (frame origins, "
                "joint axes, tool frame) at a configuration, as a PNG (needs matplotlib: "
                "pip install 'kingen[plot]'; works without a display).")
    _model_arguments(p)
    at = p.add_mutually_exclusive_group()
    at.add_argument("--q", metavar="Q1,Q2,…", help="joint values, comma-separated (radians "
                    "or metres; default: all zero)")
    at.add_argument("--config", metavar="NAME", help="a named configuration of the model")
    p.add_argument("-o", "--output", metavar="FILE", required=True,
                   help="the picture to write (.png, .svg, .pdf)")
    args = p.parse_args(argv)
    robot = _load(args)
    if args.config is not None:
        if args.config not in robot.configs:
            known = ", ".join(robot.configs) or "none"
            raise ModelError(f"--config {args.config!r}: no such configuration (the model "
                             f"has: {known})", robot.path or None)
        q = robot.config_values(args.config)
    elif args.q is not None:
        try:
            q = [float(v) for v in args.q.split(",")]
        except ValueError:
            raise ModelError(f"--q {args.q!r}: expected {robot.n} comma-separated numbers") \
                from None
        if len(q) != robot.n:
            raise ModelError(f"--q has {len(q)} values: expected {robot.n}")
    else:
        q = [0.0] * robot.n
    try:
        ax = plot.plot(robot, q)
        plot.save(ax, args.output)
    except ModuleNotFoundError as e:
        raise KingenError(f"kingen plot needs {e.name}: pip install 'kingen[plot]'") from None
    except (OSError, ValueError) as e:
        raise KingenError(f"cannot write {args.output}: {e}") from None
    print(f"wrote {args.output}", file=sys.stderr)
    return EXIT_OK


def _import(argv: list[str]) -> int:
    """`kingen import ARM.urdf [--base LINK] [--tip LINK] [--name NAME] [-o FILE]`."""
    p = _Parser(prog="kingen import", description=IMPORT_DESCRIPTION,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    _model_arguments(p, "the URDF file, or - for standard input")
    p.add_argument("-o", "--output", metavar="FILE",
                   help="write the model to FILE (atomically) instead of stdout")
    args = p.parse_args(argv)
    if args.model != "-" and not args.model.lower().endswith((".urdf", ".xacro")):
        p.error(f"{args.model!r} is not a .urdf file: expected a URDF to import")
    robot = _load(args)
    text = urdf_yaml(robot, __version__)
    if args.output:
        write_atomic(args.output, text)
        print(f"wrote {args.output}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return EXIT_OK


COMMANDS: dict[str, Callable[[list[str]], int]] = {"show": _show, "factor": _factor,
                                                    "ik": _ik, "import": _import,
                                                    "plot": _plot}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        if argv and argv[0] in COMMANDS:
            status = COMMANDS[argv[0]](argv[1:])
            sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
            return status
        if not argv:
            _generate_parser().print_usage(sys.stderr)
            print("kingen: error: no model given (see `kingen --help`)", file=sys.stderr)
            return EXIT_USAGE
        status = _generate(argv)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return status
    except BrokenPipeError:
        # the reader went away (`kingen ik MODEL --latex | head -1`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except KingenError as e:
        print(f"kingen: {e}", file=sys.stderr)
        if isinstance(e, CodegenError):
            return EXIT_INTERNAL
        if isinstance(e, LimitError):
            return EXIT_LIMIT
        return EXIT_CHECK_FAILED if isinstance(e, CheckError) else EXIT_USAGE
    except KeyboardInterrupt:
        return 130
    except Exception as e:  # never a traceback for users; KINGEN_DEBUG=1 shows it
        if os.environ.get("KINGEN_DEBUG"):
            raise
        print(f"kingen: internal error: {type(e).__name__}: {e} (please report this; "
              "KINGEN_DEBUG=1 shows the traceback)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
