"""Issue 23: a reading noise estimated by ``calibrate`` is flagged, not silently adopted.

Seed 001's example with a true noise of 0.01 mm (the nominal rig's reading_sigma) on 11 datum
planes: the residuals leave 4 x (11 - 5) = 24 degrees of freedom for the estimate. The
calibrated rig keeps the nominal 0.01 mm unless asked, so the normal's uncertainty measured
with it equals the one from a calibration given sigma = 0.01 mm.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from drillrivet.calibration import calibrate, measure_normal
from drillrivet.calibration.beams import readings
from drillrivet.calibration.result import SigmaEstimate
from drillrivet.calibration.example import design_planes, nominal_rig, simulate, true_rig
from drillrivet.calibration.measurements import write_measurements
from drillrivet.cli.main import main
from drillrivet.models.rig import load_rig

NOISE = 0.01


@pytest.fixture(scope="module")
def case():
    truth, nominal, P = true_rig(), nominal_rig(), design_planes()
    L = simulate(truth, P, noise=NOISE, seed=5)
    Ls = readings(truth.origins, truth.directions, truth.datum_plane[None])[0]
    return truth, nominal, P, L, Ls


def test_the_normal_uncertainty_after_a_sigma_less_calibration_is_the_nominal_one(case):
    truth, nominal, P, L, Ls = case
    free = calibrate(P, L, nominal)                               # no sigma
    given = calibrate(P, L, nominal, sigma=nominal.reading_sigma)
    adopted = calibrate(P, L, nominal, adopt_estimated_sigma=True)
    e = free.sigma_estimate
    assert e is not None and not e.adopted and e.dof == 4 * (len(P) - 5)
    assert free.sigma == nominal.reading_sigma and given.sigma_estimate is None
    np.testing.assert_allclose(free.covariances, given.covariances, rtol=1e-12)
    u_free = measure_normal(free.to_rig(), Ls).uncertainty_deg
    u_given = measure_normal(given.to_rig(), Ls).uncertainty_deg
    u_result = measure_normal(free, Ls).uncertainty_deg            # the result as a rig
    assert u_free == pytest.approx(u_given, rel=1e-12) and u_result == pytest.approx(u_given, rel=1e-12)
    # adopting scales reading noise and calibration covariance together: u ~ sigma
    u_adopt = measure_normal(adopted.to_rig(), Ls).uncertainty_deg
    assert adopted.sigma == pytest.approx(e.value, rel=1e-12) and adopted.sigma_estimate.adopted
    assert u_adopt / u_given == pytest.approx(e.value / nominal.reading_sigma, rel=1e-9)
    assert free.to_rig().reading_sigma == nominal.reading_sigma
    assert adopted.to_rig().reading_sigma == pytest.approx(e.value, rel=1e-15)


def test_without_a_nominal_sigma_the_estimate_is_used_and_said(case):
    truth, nominal, P, L, Ls = case
    res = calibrate(P, L, (nominal.origins, nominal.directions))
    assert res.sigma_estimate.adopted and res.sigma == res.sigma_estimate.value
    assert "used: the nominal rig gives no reading_sigma" in res.sigma_estimate.describe()


def test_the_interval_covers_sigma_95_percent():
    """Independent check of the chi-square interval: for s = sigma sqrt(chi2_dof / dof) (the
    estimate's law) the interval contains sigma in 95 % of 40 000 draws, for several dof."""
    rng = np.random.default_rng(3)
    for dof in (3, 11, 24, 200):
        s = NOISE * np.sqrt(rng.chisquare(dof, 40_000) / dof)
        lo, hi = SigmaEstimate.of(1.0, dof, adopted=False, nominal=NOISE).interval   # per unit
        inside = np.mean((s * lo <= NOISE) & (NOISE <= s * hi))
        assert abs(inside - 0.95) < 0.005, (dof, inside)
        # equal tails: 2.5 % above and 2.5 % below
        assert abs(np.mean(s * hi < NOISE) - 0.025) < 0.003


def test_the_issue_example_numbers():
    """0.0072 mm from 11 dof (the issue's case; relative sd of s ~ 1/sqrt(2 dof) = 21 %)."""
    e = SigmaEstimate.of(0.0072, 11, adopted=False, nominal=0.01)
    assert e.interval == pytest.approx((0.0072 * math.sqrt(11 / 21.920049), 0.0072 * math.sqrt(11 / 3.815748)),
                                       rel=1e-6)   # chi2(11) quantiles 0.975, 0.025 (tables)
    text = e.describe()
    assert "0.0072 mm (11 degrees of freedom, 95 % chi-square interval 0.0051-0.01222 mm)" in text
    assert "NOT adopted: the nominal reading_sigma 0.01 mm is kept" in text


def test_cli_states_the_estimate_and_keeps_the_nominal(case, tmp_path, capsys):
    truth, nominal, P, L, Ls = case
    meas = write_measurements(tmp_path / "meas.csv", P, L)
    nom = nominal.dump(tmp_path / "nominal.yaml")
    out = tmp_path / "cal.yaml"
    assert main(["calibrate", str(meas), "--rig", str(nom), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    res = calibrate(P, L, nominal)
    e = res.sigma_estimate
    assert (f"reading sigma estimated from the residuals: {e.value:.4g} mm ({e.dof} degrees of "
            f"freedom, 95 % chi-square interval") in text
    assert "NOT adopted: the nominal reading_sigma 0.01 mm is kept" in text
    cal = load_rig(out)
    assert cal.reading_sigma == 0.01
    assert "NOT adopted" in out.read_text()
    assert cal.notes["calibration"]["sigma_estimate_dof"] == e.dof
    # normal with the written rig == normal with a calibration given the nominal sigma
    given = calibrate(P, L, nominal, sigma=0.01).to_rig()
    assert measure_normal(cal, Ls).uncertainty_deg == pytest.approx(
        measure_normal(given, Ls).uncertainty_deg, rel=1e-9)
    out2 = tmp_path / "cal2.yaml"
    assert main(["calibrate", str(meas), "--rig", str(nom), "--out", str(out2),
                 "--adopt-estimated-sigma", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["sigma_estimate"]["adopted"] is True and d["sigma_mm"] == pytest.approx(e.value)
    assert load_rig(out2).reading_sigma == pytest.approx(e.value, rel=1e-12)
