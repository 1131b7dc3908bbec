"""Single-precision C (`--real float`): strict float-only code, errors against the double
reference within float tolerances, unreachable targets still flagged."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

import kingen
from kingen.cli import main
from kingen.codegen import emit
from kingen.verify import check

from helpers import MODELS, ROOT, float_report

FLOAT_FLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow",
               "-Wconversion", "-Wdouble-promotion", "-Wfloat-conversion",
               "-Wstrict-prototypes", "-Wmissing-prototypes", "-Werror"]
DOUBLE_LIBM = re.compile(r"\b(sin|cos|tan|atan2|atan|asin|acos|sqrt|fabs|fmin|fmax|pow|exp|log)"
                         r"\s*\(")


@pytest.fixture(scope="module", params=MODELS, ids=[m.stem for m in MODELS])
def rendered(request):
    robot = kingen.load(request.param)
    return robot, kingen.generate(robot, ["c"], reals=["float"])


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_float_code_is_strict_and_float_only(rendered, compiler, tmp_path):
    assert shutil.which(compiler), f"{compiler} is required (.ci/run installs it)"
    robot, files = rendered
    src = files[f"{robot.name}_f.c"]
    assert not DOUBLE_LIBM.findall(src), "double-precision libm call in float code"
    assert "double" not in src.split("*/", 1)[1]  # not even a cast, after the banner
    emit.write_files(files, tmp_path)
    subprocess.run([compiler, *FLOAT_FLAGS, "-c", str(tmp_path / f"{robot.name}_f.c"),
                    "-o", str(tmp_path / "f.o")], check=True, capture_output=True, text=True)


def test_float_errors_within_tolerance(rendered):
    robot, files = rendered
    report = float_report(robot, files)
    assert report.ok, report.table()
    names = [r.function for r in report.rows]
    assert "fkine position" in names and "fkine rotation" in names


def test_cli_real_both_writes_both_and_checks(tmp_path, capsys):


    assert main([str(ROOT / "models" / "planar2r.yaml"), "--lang", "c", "--real", "both",
                 "--out", str(tmp_path), "--check"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "planar2r.c", "planar2r.h", "planar2r_f.c", "planar2r_f.h"]
    out = capsys.readouterr().out
    assert "C float" in out and "planar2r: ok" in out


def test_float_compile_failure_is_a_check_failure():
    """Regression: check_float copied compile_c without its error wrapping, so a float
    file that does not compile ended in internal error (exit 70) instead of a check
    failure (CheckError, exit 1)."""
    robot = kingen.load(ROOT / "models" / "planar2r.yaml")
    files = kingen.generate(robot, ["c"], reals=["float"])
    files["planar2r_f.c"] += "\nthis is not C;\n"
    with pytest.raises(kingen.CheckError, match="planar2r_f did not compile"):
        check.check_float(robot, files, kingen.closed_form(robot))
