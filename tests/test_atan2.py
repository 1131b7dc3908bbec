"""The generated C's `kg_atan2` (atan2 from atan, templates/c/source.c.j2) against numpy's
arctan2: the same special values bit for bit (signed zeros, infinities, NaN), and within
2 ulp of the result on a million random arguments of every quadrant and magnitude, also
where |y| and |x| are nearly equal and near the axes (double and float C)."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

import kingen
from kingen.codegen import emit

from helpers import load_model

STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion",
          "-Wdouble-promotion", "-Werror"]
DRIVER = """#include <stdio.h>
#include "{src}"
int main(void)
{{
    {real} yx[2];
    while (fread(yx, sizeof yx[0], 2, stdin) == 2) {{
        const {real} a = kg_atan2(yx[0], yx[1]);
        fwrite(&a, sizeof a, 1, stdout);
    }}
    return 0;
}}
"""


@pytest.fixture(scope="module", params=["double", "float"])
def atan2_c(request, tmp_path_factory):
    """kg_atan2 of the generated Puma C as a program: pairs (y, x) in, angles out."""
    real = request.param
    robot = load_model("puma560")
    files = kingen.generate(robot, ["c"], reals=[real])
    d = tmp_path_factory.mktemp(f"atan2_{real}")
    emit.write_files(files, d)
    src = "puma560_f.c" if real == "float" else "puma560.c"
    assert "kg_atan2(" in files[src]
    (d / "main.c").write_text(DRIVER.format(src=src, real=real), encoding="utf-8")
    subprocess.run(["gcc", *STRICT, "-I", str(d), str(d / "main.c"), "-o", str(d / "main"),
                    "-lm"], check=True, capture_output=True, text=True)
    dtype = np.float32 if real == "float" else np.float64

    def run(y: np.ndarray, x: np.ndarray) -> np.ndarray:
        yx = np.stack([y, x], axis=-1).astype(dtype)
        out = subprocess.run([str(d / "main")], input=yx.tobytes(), capture_output=True,
                             check=True).stdout
        return np.frombuffer(out, dtype=dtype)

    return dtype, run


def test_special_values_bit_for_bit(atan2_c):
    dtype, run = atan2_c
    info = np.finfo(dtype)
    vals = np.array([0.0, -0.0, 1.0, -1.0, np.inf, -np.inf, np.nan, info.smallest_subnormal,
                     -info.smallest_subnormal, info.max, -info.max], dtype=dtype)
    y, x = (a.ravel() for a in np.meshgrid(vals, vals))
    got = run(y, x)
    want = np.arctan2(y.astype(np.float64), x.astype(np.float64)).astype(dtype)
    assert np.array_equal(np.signbit(got), np.signbit(want))
    bad = ~((got == want) | (np.isnan(got) & np.isnan(want)))
    assert not bad.any(), list(zip(y[bad], x[bad], got[bad], want[bad], strict=True))


def test_random_arguments_within_two_ulp(atan2_c):
    dtype, run = atan2_c
    rng = np.random.default_rng(5)
    n = 250_000
    theta = rng.uniform(-np.pi, np.pi, n)
    r = 10.0 ** rng.uniform(-30, 30, n)
    parts = [(r * np.sin(theta), r * np.cos(theta)),
             # |y| ≈ |x|: the switch between the two atan forms
             (rng.choice([-1, 1], n) * (1 + rng.uniform(-1e-6, 1e-6, n)) * r,
              rng.choice([-1, 1], n) * r),
             # near the axes, both signs: angles near 0, ±π/2, ±π
             (rng.uniform(-1e-9, 1e-9, n), rng.choice([-1, 1], n) * rng.uniform(0.1, 10, n)),
             (rng.choice([-1, 1], n) * rng.uniform(0.1, 10, n), rng.uniform(-1e-9, 1e-9, n))]
    y = np.concatenate([p[0] for p in parts]).astype(dtype)
    x = np.concatenate([p[1] for p in parts]).astype(dtype)
    got = run(y, x).astype(np.float64)
    exact = np.arctan2(y.astype(np.float64), x.astype(np.float64))  # float: 29 bits more
    ulp = np.spacing(np.abs(exact).astype(dtype)).astype(np.float64)
    err = np.abs(got - exact) / ulp
    assert np.all(np.isfinite(got))
    assert err.max() <= 2.0, (err.max(), y[err.argmax()], x[err.argmax()])
    assert np.all(np.abs(got) <= np.float64(dtype(np.pi)))
