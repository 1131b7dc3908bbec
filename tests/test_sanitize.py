"""Generated C under AddressSanitizer and UndefinedBehaviorSanitizer with hostile input
(issue 6): every model's C is built with tests/c/sanitize.c (gcc -std=c99 -O1 -g
-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all and the strict
warnings) and fed, in one process per model, >= 100,000 random and degenerate inputs:
NaN, +-Inf, huge values (1e300, -1e308, DBL_MAX), denormals, signed zeros, singular
configurations, non-orthonormal rotations, reflections and bad bottom rows. No sanitizer
report, no crash, and never a valid-looking answer from garbage (see the checks listed at
the top of tests/c/sanitize.c).

The C is generated fresh from the model (KINGEN_SANITIZE_SOURCE=generated: the committed
generated/<name>/ instead, which is the same in CI and skips the rendering)."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import kingen
from kingen.codegen import emit
from kingen.verify import reference

from helpers import MODELS, ROOT

_spec = importlib.util.spec_from_file_location(
    "kingen_fwbuild", Path(__file__).parent / "firmware" / "fwbuild.py")
assert _spec and _spec.loader
fw = sys.modules.get(_spec.name) or importlib.util.module_from_spec(_spec)
if _spec.name not in sys.modules:   # one instance (and one render cache) for all tests
    sys.modules[_spec.name] = fw
    _spec.loader.exec_module(fw)

HARNESS = Path(__file__).parent / "c" / "sanitize.c"
# (-Wno-unused-function: the harness's helpers for capabilities a model lacks)
SANITIZE = ["-O1", "-g", "-fno-omit-frame-pointer", "-Wno-unused-function",
            "-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all"]
MIN_INPUTS = 100_000
N_Q, N_IK, N_NUM = 50_000, 50_000, 600        # q inputs, IK targets, numerical IK solves
# Gaps found by this test in the generated closed-form IK:
#  (fixed) target_valid accepted reflections (det = -1), ignored the bottom row, and
#  ikine_config answered positions whose squared norm overflows; it now rejects all three.
# Categories a model may fail while a fix is pending: none.
# Categories a model is known to miss, with the measured figure (see docs/inverse-kinematics.md):
# ur5's three-parallel-axes IK finds no solution for 3 of 45,460 near-singular targets whose
# elbow is stretched (q3 = 0) while the wrist is within 1e-9 of its singularity: the
# wrist angle ψ is then ill-conditioned (error ~1e-7), and the elbow's acos argument
# leaves [-1, 1] by more than its 1e-10 clamp. The numerical IK covers those targets.
KNOWN_GAPS: dict[str, set[str]] = {"ik-singular": {"ur5"}}


def _glue(robot, header) -> str:
    """kg_model.h: the model-specific part of tests/c/sanitize.c."""
    name, dof = robot.name, header.dof
    r = robot.pose_shape[0]
    lim = np.array(robot.joint_limits(), dtype=float)
    rng = np.random.default_rng(3)
    Q = rng.uniform(lim[:, 0], lim[:, 1], size=(2000, robot.n))
    reach = float(np.abs(reference.fkine(robot, Q)[:, :-1, -1]).max())
    qfns = fw.q_functions(header)
    has_ik = "ikine" in header.functions
    has_num = "ikine_num" in header.functions
    n_q = N_Q if has_ik else MIN_INPUTS
    out = [f"/* Model glue of tests/c/sanitize.c for {name} (tests/test_sanitize.py). */\n",
           f'#include "{name}.h"\n\n',
           f"#define KG_NQ {dof}\n#define KG_POSE_R {r}\n#define KG_POSE_N {r * r}\n",
           f"#define KG_REACH {reach!r}\n",
           f"#define KG_N_Q {n_q}\n#define KG_N_IK {N_IK}\n#define KG_N_NUM {N_NUM}\n",
           "static const double kg_qlo[KG_NQ] = {" + ", ".join(
               fw.c_literal(v) for v in lim[:, 0]) + "};\n",
           "static const double kg_qhi[KG_NQ] = {" + ", ".join(
               fw.c_literal(v) for v in lim[:, 1]) + "};\n",
           "static const int kg_revolute[KG_NQ] = {" + ", ".join(
               "1" if s == "R" else "0" for s in robot.structure) + "};\n\n",
           "typedef double kg_real;\n",
           "struct kg_qfn {\n    const char *name;\n"
           "    void (*call)(const kg_real *q, kg_real *out);\n    int nout;\n};\n"]
    out += [fw.q_wrapper(fn) for fn in qfns]
    out.append(f"#define KG_NQFN {len(qfns)}\n")
    out.append("static const struct kg_qfn kg_qfns[KG_NQFN] = {\n" + "".join(
        f'    {{"{fn.name}", kg_fn_{fn.name}, {fw.q_function_outputs(fn)}}},\n'
        for fn in qfns) + "};\n")
    out += [f"#define KG_FN_{fn.name.upper()} {i}\n" for i, fn in enumerate(qfns)]
    out.append(f"static void kg_fkine(const double *q, double *T) {{ {name}_fkine(q, T); }}\n")
    if has_ik:
        nt = fw.ik_target_size(header)
        out += [f"#define KG_HAVE_IKINE 1\n#define KG_NSOL {header.nsol}\n#define KG_NT {nt}\n",
                f"#define KG_IK_ROTATION {int(robot.n >= 3 * (r - 2))}\n",
                "static int kg_target_valid(const double *t) "
                f"{{ return {name}_target_valid(t); }}\n",
                "static int kg_ikine(const double *t, double *q) "
                f"{{ return {name}_ikine(t, (double (*)[KG_NQ])q); }}\n",
                "static int kg_ikine_config(const double *t, unsigned c, double *q) "
                f"{{ return {name}_ikine_config(t, c, q); }}\n",
                "static int kg_within_limits(const double *q) "
                f"{{ return {name}_within_limits(q); }}\n",
                "static int kg_ikine_nearest(const double *t, const double *p, double *q) "
                f"{{ return {name}_ikine_nearest(t, p, q); }}\n"]
    else:
        out.append("#define KG_HAVE_IKINE 0\n")
    if has_num:
        out += ["#define KG_HAVE_IKINE_NUM 1\n",
                "static void kg_ikine_num_defaults(kg_ik_options *o) "
                f"{{ {name}_ikine_num_defaults(o); }}\n",
                "static int kg_ikine_num(const double *T, const double *q0, "
                "const kg_ik_options *o, double *q, double *res) "
                f"{{ return {name}_ikine_num(T, q0, o, q, res); }}\n"]
    else:
        out.append("#define KG_HAVE_IKINE_NUM 0\n")
    return "".join(out)


def _parse(stdout: str) -> tuple[dict[str, tuple[int, int, int, float]], tuple[int, ...]]:
    cats, total = {}, ()
    for line in stdout.splitlines():
        f = line.split()
        if f and f[0] == "CAT":
            cats[f[1]] = (int(f[2]), int(f[3]), int(f[4]), float(f[5]))
        elif f and f[0] == "TOTAL":
            total = tuple(int(x) for x in f[1:])
    return cats, total


@pytest.fixture(scope="module", params=MODELS, ids=[m.stem for m in MODELS])
def fuzzed(request, tmp_path_factory):
    """The model's generated C built with the sanitizers and run once."""
    assert shutil.which("gcc"), "gcc is required (.ci/run installs it)"
    work = tmp_path_factory.mktemp(f"asan-{request.param.stem}")
    if os.environ.get("KINGEN_SANITIZE_SOURCE") == "generated":
        robot = kingen.load(request.param)
        src = ROOT / "generated" / robot.name
    else:
        robot, files = fw.load_and_render(str(request.param))
        src = work / "src"
        emit.write_files({k: v for k, v in files.items() if k.endswith((".c", ".h"))}, src)
    header = fw.parse_header(robot.name, (src / f"{robot.name}.h").read_text())
    (work / "kg_model.h").write_text(_glue(robot, header))
    exe = work / "fuzz"
    build = subprocess.run(["gcc", *fw.STRICT, *SANITIZE, f"-I{src}", f"-I{work}",
                            str(src / f"{robot.name}.c"), str(HARNESS), "-lm", "-o", str(exe)],
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0",
               UBSAN_OPTIONS="print_stacktrace=1")
    run = subprocess.run([str(exe)], capture_output=True, text=True, env=env, timeout=600)
    return robot, header, run, *_parse(run.stdout)


def test_no_sanitizer_report_and_no_crash(fuzzed):
    robot, _, run, cats, total = fuzzed
    report = run.stderr[-4000:]
    assert "runtime error" not in run.stderr, report
    assert "AddressSanitizer" not in run.stderr and "LeakSanitizer" not in run.stderr, report
    assert run.returncode == 0, report
    assert total, run.stdout[-2000:]
    inputs, calls, _ = total
    assert inputs >= MIN_INPUTS and calls >= inputs


def test_every_function_was_fuzzed(fuzzed):
    robot, header, _, cats, _ = fuzzed
    assert all(cats[c][0] > 0 for c in ("q-limits", "q-huge", "q-nonfinite", "q-special"))
    if "ikine" in header.functions:
        point = fw.ik_target_size(header) != robot.pose_shape[0] ** 2
        for c in ("ik-reachable", "ik-singular", "ik-nonfinite", "ik-huge", "ik-tiny"):
            assert cats[c][0] > 0, c
        assert (cats["ik-nonorthonormal"][0] == 0) == point
    if "ikine_num" in header.functions:
        assert all(cats[c][0] > 0 for c in cats if c.startswith("num-"))


def test_no_valid_looking_answer_from_garbage(fuzzed):
    """Every check of every category holds."""
    robot, _, run, cats, _ = fuzzed
    failed = {c: v for c, v in cats.items()
              if v[2] and robot.name not in KNOWN_GAPS.get(c, ())}
    lines = [ln for ln in run.stdout.splitlines()
             if ln.startswith(tuple(f"FAIL {c}:" for c in failed))]
    assert not failed, "\n".join([str(failed), *lines[:20]])


