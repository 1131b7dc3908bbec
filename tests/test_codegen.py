"""Generated code as a product: strict compilers, determinism, committed output current,
self-contained C and Python, and the numerical check for every model."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import unicodedata

import numpy as np
import pytest

import kingen
from kingen.codegen import emit
from kingen.verify import check, reference

from helpers import MODELS, ROOT

STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion",
          "-Wdouble-promotion", "-Wstrict-prototypes", "-Wmissing-prototypes", "-Werror"]
IDS = [m.stem for m in MODELS]


@pytest.fixture(scope="module", params=MODELS, ids=IDS)
def rendered(request):
    robot = kingen.load(request.param)
    return robot, kingen.generate(robot, ["c", "python"])


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_strict_compile_and_no_globals(rendered, compiler, tmp_path):
    assert shutil.which(compiler), f"{compiler} is required (.ci/run installs it)"
    robot, files = rendered
    emit.write_files(files, tmp_path)
    obj = tmp_path / "out.o"
    subprocess.run([compiler, *STRICT, "-c", str(tmp_path / f"{robot.name}.c"), "-o",
                    str(obj)], check=True, capture_output=True, text=True)
    symbols = subprocess.run(["nm", "--defined-only", str(obj)], check=True,
                             capture_output=True, text=True).stdout.split("\n")
    kinds = {line.split()[1] for line in symbols if line.strip()}
    # T: functions; t: static functions (the numerical IK's runtime); r: the compiler's
    # read-only constant pool. No data, no bss.
    assert kinds <= {"T", "t", "r"} and "T" in kinds, f"unexpected symbol kinds {kinds}"


def test_c_depends_on_math_h_only(rendered):
    robot, files = rendered
    includes = re.findall(r"#include\s*(\S+)", files[f"{robot.name}.c"])
    assert includes == ["<math.h>", f'"{robot.name}.h"']
    assert "#include" not in files[f"{robot.name}.h"]
    src = files[f"{robot.name}.c"]
    # no heap, and `static` only on functions (the numerical IK's runtime), never on data
    assert "malloc" not in src and not re.search(r"\bstatic\b(?![^;{]*\()", src)


def test_each_joint_sin_cos_once(rendered):
    robot, files = rendered
    src = files[f"{robot.name}.c"]
    for body in re.split(r"\n(?=(?:void|int|double) \w+\()", src):  # per function
        for f in ("sin", "cos"):
            calls = re.findall(rf"\b{f}\(q\[(\d+)\]\)", body)
            assert len(calls) == len(set(calls)), f"{f} of a joint computed twice"


def test_header_comment(rendered):
    robot, files = rendered
    for text in files.values():
        head = text[:1500]
        assert f"kingen {kingen.__version__}" in head
        if robot.urdf is None:
            assert robot.sha256 in head and f"{robot.name}.yaml" in head
        else:  # imported by `kingen import`: the header names the URDF and its chain
            assert robot.urdf.sha256 in head and robot.urdf.file in head
            assert robot.urdf.arguments in head
        assert "operations" in head and "--check" in head


def test_numerical_check_passes(rendered):
    robot, files = rendered
    report = check.check(robot, files, kingen.closed_form(robot))
    assert report.ok, report.table()
    fk = [r for r in report.rows if r.function.startswith("fkine")
          and r.function != "fkine vs URDF"]
    assert [r.samples for r in fk] == [1000 + len(robot.configs)] * 3
    # an imported model is also compared with its URDF (beside it): C and Python, each
    # snapped and literal, at 1000 random configurations and the zero one
    urdf_rows = [r for r in report.rows if r.function == "fkine vs URDF"]
    assert [r.samples for r in urdf_rows] == ([1001] * 4 if robot.urdf else [])
    # scalar ikine_num: 100; free-joint class: its 1 km reachability rows (27 targets) and
    # its scalar-Python nearest search (FREE_PYTHON_NEAREST targets, up to 29 ikine_free
    # calls each)
    free = robot.n in (7, 8) and kingen.closed_form(robot) is not None
    ik = [r for r in report.rows if r.function.startswith("ikine")
          and not (r.function == "ikine_num" and r.language == "Python")
          and not (free and (r.function.startswith("ikine_free reachability")
                             or (r.function.startswith("ikine_nearest")
                                 and r.language.startswith("Python"))))]
    assert all(r.samples >= 10_000 for r in ik)


def test_check_detects_a_wrong_constant():
    """The check must fail if the generated code is wrong (here: one length altered)."""
    robot = kingen.load(ROOT / "models" / "puma560.yaml")
    files = kingen.generate(robot, ["c", "python"])
    bad = {k: v.replace("0.4318", "0.4319") for k, v in files.items()}
    report = check.check(robot, bad, kingen.closed_form(robot), count=50)
    fk = [r for r in report.rows if r.function.startswith("fkine")]
    assert not report.ok and len(fk) == 3 and all(r.max_error > 1e-5 for r in fk)


def test_committed_generated_is_current(rendered):
    robot, files = rendered
    for name, text in files.items():
        committed = ROOT / "generated" / robot.name / name
        assert committed.exists(), f"{committed} missing: regenerate generated/"
        assert committed.read_text(encoding="utf-8") == text, f"{committed} is stale"


def test_generated_folder_has_nothing_else():
    names = {p.stem for p in MODELS}
    assert {p.name for p in (ROOT / "generated").iterdir() if p.is_dir()} == names


def test_output_is_deterministic_across_processes(tmp_path):
    """Same model, different hash seeds and processes: byte-identical files."""
    outs = []
    for seed in ("0", "12345"):
        out = tmp_path / seed
        env = dict(os.environ, PYTHONHASHSEED=seed)
        subprocess.run([sys.executable, "-m", "kingen.cli", str(ROOT / "models" /
                        "puma560_ets.yaml"), "--out", str(out)], check=True, env=env,
                       capture_output=True)
        outs.append({p.name: p.read_bytes() for p in out.iterdir()})
    assert outs[0] == outs[1] and len(outs[0]) == 3


def test_generated_python_needs_only_math(tmp_path):
    """Importable without kingen; the scalar function does not import numpy."""
    gen = ROOT / "generated" / "puma560"
    code = ("import sys; sys.path.insert(0, '.'); import puma560 as m; T = m.fkine([0.1]*6); "
            "assert 'numpy' not in sys.modules and 'kingen' not in sys.modules; "
            "print(repr(T))")
    out = subprocess.run([sys.executable, "-I", "-c", code], cwd=gen, check=True,
                         capture_output=True, text=True, env={"PATH": os.environ["PATH"]})
    T = np.array(eval(out.stdout))  # noqa: S307 - our own repr of a nested list
    robot = kingen.load(ROOT / "models" / "puma560.yaml")
    np.testing.assert_allclose(T, reference.fkine(robot, [0.1] * 6)[0], atol=1e-15)


def test_batch_shape_and_errors():
    sys.path.insert(0, str(ROOT / "generated" / "planar2r"))
    try:
        import planar2r
    finally:
        sys.path.pop(0)
    assert planar2r.fkine_batch(np.zeros((5, 2))).shape == (5, 3, 3)
    with pytest.raises(ValueError, match=r"shape \(M, 2\)"):
        planar2r.fkine_batch(np.zeros((5, 3)))


def test_c_function_contract():
    header = (ROOT / "generated" / "puma560" / "puma560.h").read_text()
    assert "#define PUMA560_DOF 6" in header
    assert "void puma560_fkine(const double q[PUMA560_DOF], double T[16]);" in header
    planar = (ROOT / "generated" / "planar2r" / "planar2r.h").read_text()
    assert "void planar2r_fkine(const double q[PLANAR2R_DOF], double T[9]);" in planar


def test_generation_leaves_no_temporary_files(tmp_path):
    robot = kingen.load(ROOT / "models" / "leg.yaml")
    written = emit.write_files(kingen.generate(robot, ["c", "python"]), tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in written)



def test_control_and_format_characters_are_neutralised(tmp_path):
    """Regression: bidirectional controls (Unicode Cf) and U+0085 in free text reached a
    comment, and gcc's strict build failed (unpaired UTF-8 bidirectional control
    characters). Every Cc, Cf, Zl and Zp character is spelled <U+XXXX> or a space."""
    text = (ROOT / "models" / "planar2r.yaml").read_text(encoding="utf-8")
    text = text.replace("name: planar2r", 'name: bidi\ndescription: "\\u202e evil \\u2066 x'
                        '\\u0085y\\u200b z"\nmanufacturer: "a\\u2028b"', 1)
    text = "\n".join(line for line in text.splitlines()
                     if not line.startswith(("description:", "manufacturer:"))
                     or "\\u" in line) + "\n"
    robot = kingen.load_text(text, "bidi.yaml")
    files = kingen.generate(robot, ["c", "python"])
    for name, out in files.items():
        bad = [ch for ch in out if unicodedata.category(ch) in ("Cf", "Zl", "Zp")
               or (unicodedata.category(ch) == "Cc" and ch not in "\n")]
        assert not bad, (name, bad)
    assert "<U+202E> evil <U+2066> x y<U+200B> z" in files["bidi.c"]
    emit.write_files(files, tmp_path)
    for cc in ("gcc", "clang"):
        subprocess.run([cc, *STRICT, "-c", str(tmp_path / "bidi.c"), "-o",
                        str(tmp_path / f"bidi-{cc}.o")], check=True, capture_output=True,
                       text=True)


def test_cpp_program_links_against_the_c(tmp_path):
    """Regression: the header had no extern "C", so C++ callers got undefined references.
    A C++ program built with g++ against the gcc-compiled C prints fkine(q), which must
    match the numpy reference."""
    robot = kingen.load(ROOT / "models" / "puma560.yaml")
    files = kingen.generate(robot, ["c"])
    emit.write_files(files, tmp_path)
    (tmp_path / "main.cpp").write_text(
        '#include <cstdio>\n#include "puma560.h"\n'
        "int main() {\n  const double q[6] = {0.1, -0.4, 0.3, 0.7, -0.2, 0.5};\n"
        "  double T[16];\n  puma560_fkine(q, T);\n"
        '  for (int i = 0; i < 16; ++i) std::printf("%.17g\\n", T[i]);\n  return 0;\n}\n')
    for cmd in (["gcc", *STRICT, "-c", "puma560.c", "-o", "puma560.o"],
                ["g++", "-std=c++11", "-Wall", "-Wextra", "-Werror", "main.cpp", "puma560.o",
                 "-o", "main", "-lm"]):
        run = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
    out = subprocess.run([str(tmp_path / "main")], check=True, capture_output=True,
                         text=True).stdout.split()
    want = reference.fkine(robot, [[0.1, -0.4, 0.3, 0.7, -0.2, 0.5]])[0].reshape(-1)
    np.testing.assert_allclose([float(v) for v in out], want, atol=1e-15)
