"""The C printers spell NaN and conditionals for their own number type (regression: the
double printer printed `NAN`, a float constant, and the float one `(double)NAN`)."""

from __future__ import annotations

import shutil
import subprocess

import pytest
import sympy as sp

from kingen.codegen.printers import CFloatPrinter, CPrinter

x = sp.Symbol("x", real=True)
PIECEWISE = sp.Piecewise((sp.nan, x > 1), (x * x, x > 0), (-x, True))


def test_nan_and_piecewise_spelling():
    assert CPrinter({x: "q[0]"}).doprint(sp.nan) == "(double)NAN"
    assert CFloatPrinter({x: "q[0]"}).doprint(sp.nan) == "NAN"
    assert CPrinter({x: "q[0]"}).doprint(PIECEWISE) == (
        "((q[0] > 1.0) ? ((double)NAN) : (((q[0] > 0.0) ? (q[0]*q[0]) : (-q[0]))))")
    assert CFloatPrinter({x: "q[0]"}).doprint(PIECEWISE) == (
        "((q[0] > 1.0F) ? (NAN) : (((q[0] > 0.0F) ? (q[0]*q[0]) : (-q[0]))))")


@pytest.mark.parametrize("cc", ["gcc", "clang"])
def test_printed_nan_compiles_without_promotion(cc, tmp_path):
    """Both spellings compile warning-free with -Wdouble-promotion -Wconversion."""
    if shutil.which(cc) is None:
        pytest.fail(f"{cc} is required (see README, Set up)")
    src = tmp_path / "nan.c"
    d, f = (p({x: "q[0]"}).doprint(PIECEWISE) for p in (CPrinter, CFloatPrinter))
    src.write_text(
        "#include <math.h>\n"
        "double fd(const double q[1]);\nfloat ff(const float q[1]);\n"
        f"double fd(const double q[1]) {{ return {d}; }}\n"
        f"float ff(const float q[1]) {{ return {f}; }}\n")
    run = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion",
                          "-Wdouble-promotion", "-Werror", "-c", str(src), "-o",
                          str(tmp_path / "nan.o")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
