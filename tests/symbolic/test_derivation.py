"""The symbolic derivation: proof of FK(IK) = id, freshness of the generated module (the errata:
tests/symbolic/test_check_errata.py)."""

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from drillrivet.symbolic import codegen
from drillrivet.symbolic.derive import TARGET_NORMAL, TARGET_POINT, derive
from drillrivet.symbolic.proof import prove

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def derivation():
    return derive()


def test_symbolic_proof_every_branch_and_half_space():
    checks = prove()
    # (2 forms x 2 branches + the singular form) x 2 half-spaces x 8 residuals
    # (point, normal, 4 support heights, opposed tip, opposed axis)
    assert len(checks) == 5 * 2 * 8
    assert {c.form for c in checks} == {"trigonometric", "algebraic", "singular"}
    bad = [(c.name, c.form, c.branch, c.half_space, list(c.residual)) for c in checks if not c.ok]
    assert not bad


def test_generated_modules_are_fresh():
    """Every shipped machine's committed module (and the index) is what the derivation writes."""
    assert codegen.write_shipped(check=True) == 0, "run `python -m drillrivet.symbolic.codegen`"


def test_codegen_check_flags_a_stale_file(tmp_path):
    f = tmp_path / "cf.py"
    f.write_text("stale\n")
    assert codegen.main(["--check", "--machine", "seed000", "--out", str(f)]) == 1
    assert codegen.main(["--machine", "seed000", "--out", str(f)]) == 0
    assert codegen.main(["--check", "--machine", "seed000", "--out", str(f)]) == 0
    assert f.read_text() == (ROOT / "drillrivet" / "generated" / "seed000_gantry.py").read_text()


def test_derived_formulas_are_the_corrected_eq14_and_eq16(derivation):
    """Compare with the corrected Eq. (14)/(16) written independently in this test."""
    e = {str(v): x for v, x in derivation.assignments}
    A2, B = sp.symbols("A2 B", real=True)
    px, py, pz = TARGET_POINT
    s = sp.symbols
    xw, yw, zw = s("O_w_x O_w_y O_w_z", real=True)
    xt, yt, zt = s("O_t_x O_t_y O_t_z", real=True)
    yA2, zA2 = s("P_A2_y P_A2_z", real=True)
    yA1, zA1, lT1 = s("P_A1_y", real=True), s("P_A1_z", real=True), s("l_T1", positive=True)
    Y2, A1, Zs = s("Y2 A1 Z", real=True)
    expected = {
        "X": px * sp.cos(B) + pz * sp.sin(B) + xw - xt,
        "Y2": py + yw - yA2 - (yt - yA2) * sp.cos(A2) - (zA2 - zt) * sp.sin(A2),
        "Z": -zw + zA2 - pz * sp.cos(B) + px * sp.sin(B) + (zt - zA2) * sp.cos(A2) + (yt - yA2) * sp.sin(A2),
        # with l_T2 = z_t - z_A2 (and y_t = y_A2) these are Eq. (16) corrected
        "Y1": yA2 + Y2 - lT1 * sp.sin(A1) - (zt - zA2) * sp.sin(A2) + (yt - yA2) * sp.cos(A2) - yA1,
        "Z5": zA2 + lT1 * sp.cos(A1) + (zt - zA2) * sp.cos(A2) + (yt - yA2) * sp.sin(A2) - zA1,
    }
    for k, v in expected.items():
        assert sp.simplify(e[k] - v) == 0, k
    dx, dy, dz = TARGET_NORMAL
    S = sp.Symbol("s", real=True)
    assert e["A2"] == sp.atan2(-dy, S * sp.Symbol("h", real=True))
    assert e["h"] == sp.sqrt(dx**2 + dz**2)
    assert sp.simplify(e["B"] - sp.atan2(-S * dx, S * dz)) == 0
    assert [str(c) for c in derivation.compatibility] == ["-O_t_x + P_A1_x"]


def test_three_address_form_equals_the_readable_form():
    """closed_form.inverse_into (buffers, folded constants) computes what inverse() computes."""
    from drillrivet.generated import seed000_gantry as closed_form
    from drillrivet.application.api import kinematics
    from drillrivet.runtime.solve import kernel_batch
    from drillrivet.models.machine import AXES, load_machine
    from drillrivet.application.workspace import sample_targets, wide_limits

    m = load_machine()
    params = kinematics(m).params
    rng = np.random.default_rng(7)
    P, O, _ = sample_targets(wide_limits(m), 5000, rng)
    for s in (1, -1):
        ref = closed_form.inverse(params, *P.T, *O.T, s)
        got = kernel_batch(P, O, kinematics(m).machine, s)
        for k, a in enumerate(AXES):
            assert np.allclose(got[:, k], ref[a], rtol=1e-13, atol=1e-10), a
