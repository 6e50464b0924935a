"""Normal measurement: the seed's example, uncertainty propagation, fault detection/isolation."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from drillrivet.calibration import calibrate, measure_normal
from drillrivet.calibration.beams import readings, tangent_basis
from drillrivet.calibration.example import (PRINTED_NORMAL_CALIBRATED, PRINTED_NORMAL_NOMINAL,
                                            angle_deg, design_planes, nominal_rig, simulate,
                                            true_rig, verdict_numbers)
from drillrivet.calibration.normal import normal_gradients
from drillrivet.errors import FaultyReadingError, MeasurementError
from drillrivet.models.rig import load_rig, rig_from_arrays


def _head(n_beams, radius=60.0, tilt_deg=3.0, seed=0):
    """A ring of n beams around -z, slightly converging, 2 mm height scatter."""
    rng = np.random.default_rng(seed)
    ang = np.linspace(0, 2 * np.pi, n_beams, endpoint=False) + rng.uniform(0, 0.3, n_beams)
    o = np.c_[radius * np.cos(ang), radius * np.sin(ang), rng.uniform(-1, 1, n_beams)]
    u = np.c_[-np.sin(math.radians(tilt_deg)) * np.cos(ang),
              -np.sin(math.radians(tilt_deg)) * np.sin(ang),
              -np.full(n_beams, math.cos(math.radians(tilt_deg)))]
    return o, u


def _surface(tilt_deg=8.0, az_deg=30.0, height=-40.0):
    n = Rotation.from_rotvec(math.radians(tilt_deg) * np.array(
        [math.cos(math.radians(az_deg)), math.sin(math.radians(az_deg)), 0])).apply([0, 0, 1.0])
    return np.r_[n, n @ [0, 0, height]]


def test_seed_example_normals():
    """Table 1 values on the theoretical datum plane give the printed (0.545, 0.446, 0.710); the
    nominal values give 0.033 deg of error, not the printed 0.98 deg."""
    rig = load_rig()
    L = readings(rig.origins, rig.directions, rig.datum_plane[None])[0]
    m = measure_normal(rig, L)
    assert np.round(m.normal, 3).tolist() == list(PRINTED_NORMAL_CALIBRATED)
    assert m.normal @ (rig.origins.mean(0) - m.points.mean(0)) > 0     # toward the sensors
    np.testing.assert_allclose(m.points @ rig.datum_plane[:3], rig.datum_plane[3], atol=1e-12)
    nom = nominal_rig()
    m_nom = measure_normal(nom, L, check=False)
    err = angle_deg(m_nom.normal, rig.datum_plane[:3])
    printed = angle_deg(PRINTED_NORMAL_NOMINAL, PRINTED_NORMAL_CALIBRATED)
    assert printed == pytest.approx(0.98, abs=0.01)
    assert 0.02 < err < 0.05
    v = verdict_numbers()
    assert v["worst_both_deg"] < 0.05 < printed / 10       # the stated errors cannot give 1 deg
    assert v["shift_for_1deg_mm"] > 3.0 and v["tilt_for_1deg_deg"] > 15.0


def test_normal_gradients_match_finite_differences():
    rng = np.random.default_rng(1)
    Q = np.c_[rng.uniform(-50, 50, (6, 2)), rng.normal(0, 0.05, 6)]
    from drillrivet.calibration.planes import fit_plane_eigen
    n, _, _ = fit_plane_eigen(Q, orient=[0, 0, 100])
    G = normal_gradients(Q, n)
    h = 1e-6
    for j in range(len(Q)):
        for a in range(3):
            Qp, Qm = Q.copy(), Q.copy()
            Qp[j, a] += h
            Qm[j, a] -= h
            num = (fit_plane_eigen(Qp, orient=[0, 0, 100])[0]
                   - fit_plane_eigen(Qm, orient=[0, 0, 100])[0]) / (2 * h)
            np.testing.assert_allclose(G[j][:, a], num, atol=1e-8)


def test_uncertainty_matches_monte_carlo_of_reading_noise_and_calibration():
    """uncertainty_deg against a Monte Carlo over reading noise and calibration errors drawn
    from the rig's covariances (2000 trials, within 10 %)."""
    o, u = _head(5)
    plane = _surface()
    L = readings(o, u, plane[None])[0]
    rng = np.random.default_rng(2)
    A = rng.normal(size=(5, 5, 5))
    scale = np.diag([0.01, 0.01, 0.01, 2e-4, 2e-4])
    cov = np.array([scale @ (a @ a.T / 5 + np.eye(5)) @ scale for a in A])
    bases = tangent_basis(u)
    rig = rig_from_arrays(o, u, reading_sigma=0.005)
    from dataclasses import replace
    rig = replace(rig, beams=tuple(replace(b, covariance=c, basis=e)
                                   for b, c, e in zip(rig.beams, cov, bases)))
    m = measure_normal(rig, L)
    errs = []
    for _ in range(2000):
        x = np.array([rng.multivariate_normal(np.zeros(5), c) for c in cov])
        o2 = o + x[:, :3]
        u2 = u + np.einsum("nk,nkj->nj", x[:, 3:], bases)
        u2 /= np.linalg.norm(u2, axis=1, keepdims=True)
        # true geometry (o2, u2) reads the plane; the rig believes (o, u)
        Lt = readings(o2, u2, plane[None])[0] + rng.normal(0, 0.005, 5)
        mm = measure_normal((o, u), Lt, sigma=0.005, check=False)
        errs.append(angle_deg(mm.normal, plane[:3]))
    rms = math.sqrt(np.mean(np.square(errs)))
    assert rms == pytest.approx(m.uncertainty_deg, rel=0.10)
    # reading noise alone gives less
    assert measure_normal((o, u), L, sigma=0.005).uncertainty_deg < 0.9 * m.uncertainty_deg


@pytest.mark.parametrize("n_beams", [5, 6, 8])
def test_single_fault_is_isolated_with_five_or_more_beams(n_beams):
    o, u = _head(n_beams, seed=n_beams)
    plane = _surface()
    rng = np.random.default_rng(n_beams)
    L0 = readings(o, u, plane[None])[0]
    for j in range(n_beams):
        L = L0 + rng.normal(0, 0.005, n_beams)
        L[j] += 0.3
        m = measure_normal((o, u), L, sigma=0.005)
        assert m.fault_detected and m.excluded == (f"L{j + 1}",)
        assert not m.used[j] and m.used.sum() == n_beams - 1
        assert m.residuals[j] == pytest.approx(-0.3 * abs(u[j] @ plane[:3]), abs=0.03)
        assert angle_deg(m.normal, plane[:3]) < 5 * m.uncertainty_deg
        assert m.statistic <= m.threshold


def test_fault_with_four_beams_is_detected_not_used():
    rig = load_rig()
    L = readings(rig.origins, rig.directions, rig.datum_plane[None])[0]
    ok = measure_normal(rig, L)
    assert not ok.fault_detected and ok.statistic <= ok.threshold and ok.dof == 1
    bad = L.copy()
    bad[2] += 0.2
    with pytest.raises(FaultyReadingError, match="cannot be isolated") as e:
        measure_normal(rig, bad)
    assert e.value.statistic > e.value.threshold
    assert e.value.beams == rig.names
    # with the check off the reading is used as is
    assert measure_normal(rig, bad, check=False).excluded == ()


def test_two_faults_among_six_beams_are_reported():
    o, u = _head(6, seed=3)
    L = readings(o, u, _surface()[None])[0]
    L[[1, 4]] += [0.4, -0.5]
    with pytest.raises(FaultyReadingError, match="more than one|cannot be isolated"):
        measure_normal((o, u), L, sigma=0.005)


def test_false_alarm_rate_is_alpha():
    """On clean data the chi-square test fires with probability alpha (binomial, 3 sigma)."""
    o, u = _head(4, seed=4)
    L0 = readings(o, u, _surface()[None])[0]
    rng = np.random.default_rng(5)
    trials, alarms = 3000, 0
    for _ in range(trials):
        try:
            measure_normal((o, u), L0 + rng.normal(0, 0.01, 4), sigma=0.01, alpha=0.05)
        except FaultyReadingError:
            alarms += 1
    sd = math.sqrt(trials * 0.05 * 0.95)
    assert abs(alarms - 0.05 * trials) < 3 * sd


def test_three_beams_no_redundancy():
    o, u = _head(3)
    plane = _surface()
    m = measure_normal((o, u), readings(o, u, plane[None])[0], sigma=0.01)
    assert m.statistic is None and m.dof == 0
    assert angle_deg(m.normal, plane[:3]) < 1e-10


def test_calibration_result_is_accepted_as_rig():
    truth, nominal = true_rig(), nominal_rig()
    P = design_planes()
    cal = calibrate(P, simulate(truth, P, 0.01, seed=4), nominal)
    L = readings(truth.origins, truth.directions, truth.datum_plane[None])[0]
    m = measure_normal(cal, L)
    assert m.sigma == cal.sigma
    # the calibration covariance adds to the reading noise (reading noise alone: a bare pair)
    bare = measure_normal((cal.origins, cal.directions), L, sigma=cal.sigma)
    assert m.uncertainty_deg > 1.02 * bare.uncertainty_deg
    assert angle_deg(m.normal, truth.datum_plane[:3]) < 5 * m.uncertainty_deg


@pytest.mark.parametrize("rig, L, kw, match", [
    ("seed", [34.0] * 3, {}, "expected 4 readings"),
    ("seed", [34.0, 34.0, float("nan"), 34.0], {}, "positive finite"),
    ("seed", [34.0, 34.0, -1.0, 34.0], {}, "positive finite"),
    ("pair", [40.0] * 4, {}, "reading noise unknown"),
    ("pair2", [40.0] * 2, {"sigma": 0.01}, "at least 3 beams"),
    ("seed", [34.0] * 4, {"alpha": 2.0}, "alpha"),
])
def test_bad_inputs_raise(rig, L, kw, match):
    o, u = _head(4)
    r = {"seed": load_rig(), "pair": (o, u), "pair2": (o[:2], u[:2])}[rig]
    with pytest.raises(MeasurementError, match=match):
        measure_normal(r, L, **kw)
