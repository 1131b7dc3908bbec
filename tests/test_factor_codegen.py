"""The factored models flow into code generation: the DH model that `kingen factor
--yaml` writes for the ETS Puma generates C whose forward kinematics equals the C
generated from the ETS itself, and it gets the closed-form IK a DH robot gets."""

from __future__ import annotations

import numpy as np

import kingen
from kingen.cli import main

from helpers import ROOT, evaluators


def test_factored_ets_puma_generates_the_same_c(tmp_path, capsys):
    out = tmp_path / "puma_factored.yaml"
    assert main(["factor", str(ROOT / "models" / "puma560_ets.yaml"), "--yaml", "-o",
                 str(out)]) == 0
    factored = kingen.load(out)
    assert factored.convention == "standard" and factored.structure == "RRRRRR"
    ets = kingen.load(ROOT / "models" / "puma560_ets.yaml")
    rng = np.random.default_rng(4)
    Q = rng.uniform(-np.pi, np.pi, size=(1000, 6))
    np.testing.assert_allclose(evaluators(factored)["C"](Q), evaluators(ets)["C"](Q),
                               rtol=0, atol=1e-12)
    # the offsets the reference reports for this factorisation: (0, 90, -90, 0, 0, 0) deg
    assert [round(float(lk.offset), 12) for lk in factored.links] == [
        0, round(np.pi / 2, 12), round(-np.pi / 2, 12), 0, 0, 0]


def test_factored_model_gets_closed_form_ik(tmp_path):
    out = tmp_path / "puma_factored.yaml"
    assert main(["factor", str(ROOT / "models" / "puma560_ets.yaml"), "--yaml", "-o",
                 str(out)]) == 0

    sol = kingen.solve_ik(kingen.load(out))
    assert (sol.cls, sol.nsol) == ("spherical wrist", 8)
