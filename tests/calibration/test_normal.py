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
from drillrivet.foundation.errors import FaultyReadingError, MeasurementError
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


def test_seed_verdict_numbers():
    """The stated calibration errors cannot give the printed 1 deg (a study of ~8 s: out of the
    mutation subsets, which test_seed_example_normals's fast part serves)."""
    printed = angle_deg(PRINTED_NORMAL_NOMINAL, PRINTED_NORMAL_CALIBRATED)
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
    rig = rig.with_covariances(cov, bases)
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
    ("pair", [40.0] * 4, {"sigma": 0.0}, "positive finite number"),
    ("pair", [40.0] * 4, {"sigma": -1.0}, "positive finite number"),
    ("seed", [34.0] * 4, {"sigma": float("nan")}, "positive finite number"),
    ("seed", [34.0, 34.0, 0.0, 34.0], {}, "positive finite"),
    ("seed", [1e200] * 4, {}, "not a rangefinder reading"),
    ("seed", [34.0] * 4, {"sigma": 1e300}, "below 1e"),
    ("seed", [[34.0, 34.0], [34.0, 34.0]], {}, "shape"),
    ("seed", np.full(4, 34.0 + 0j), {}, "complex"),
    ("seed", [34.0] * 4, {"alpha": 0.0}, "alpha"),
    ("seed", [34.0] * 4, {"alpha": 1.0}, "alpha"),
    ("seed", [34.0] * 4, {"curvature": "fit"}, "at least 5 beams, the rig has 4"),
    ("seed", [34.0] * 4, {"curvature": {"k1": 1e-3}}, "missing"),
    ("seed", [34.0] * 4, {"curvature": {"radius": 0}}, "radius 0"),
    ("seed", [34.0] * 4, {"curvature": "sphere"}, "expected None"),
    ("seed", [34.0] * 4, {"at": ([0, 0, 0], [0, 0, 0])}, "direction non-zero"),
    ("pair2", [40.0] * 2, {"sigma": 0.01}, "at least 3 beams"),
    ("seed", [34.0] * 4, {"alpha": 2.0}, "alpha"),
])
def test_bad_inputs_raise(rig, L, kw, match):
    o, u = _head(4)
    r = {"seed": load_rig(), "pair": (o, u), "pair2": (o[:2], u[:2])}[rig]
    with pytest.raises(MeasurementError, match=match):
        measure_normal(r, L, **kw)


# --- curved skins -----------------------------------------------------------------------------
# The surfaces below are written here independently of the estimator: an exact paraboloid with
# vertex P, unit normal n (toward the beams) and principal directions e1, e2, and the reading
# of a ray found by bracketing and Brent's method on the implicit function.

from scipy.optimize import brentq

from drillrivet.calibration.normal import tool_line
from drillrivet.calibration.normal_fit import NOT_PLANE
from drillrivet.foundation.errors import SurfaceModelError


def _frame(n, d1):
    e1 = np.asarray(d1, float) - (np.asarray(d1, float) @ n) * n
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1)


def _ray_surface(o, u, P, n, k1, k2, d1):
    """Readings of rays o + L u on n.(x-P) + (k1 (e1.(x-P))^2 + k2 (e2.(x-P))^2)/2 = 0: the first
    sign change of the implicit function along the ray, refined by brentq."""
    e1, e2 = _frame(n, d1)

    def f(L, i):
        x = o[i] + np.multiply.outer(L, u[i]) - P
        return x @ n + 0.5 * (k1 * (x @ e1) ** 2 + k2 * (x @ e2) ** 2)

    out = []
    grid = np.linspace(1e-3, 400.0, 4001)
    for i in range(len(o)):
        vals = f(grid, i)
        j = int(np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0])
        out.append(brentq(lambda L: float(f(L, i)), grid[j], grid[j + 1], xtol=1e-14, rtol=1e-15,
                          maxiter=200))
    return np.array(out)


def _ray_sphere(o, u, P, n, R):
    """Readings of rays on the sphere of radius R (> 0 convex: centre P - R n) touching P with
    normal n: the root of |o + L u - c|^2 = R^2 nearest the tangent plane's reading."""
    c = P - R * n
    out = []
    for oi, ui in zip(o, u):
        y = oi - c
        roots = np.roots([1.0, 2 * ui @ y, y @ y - R * R]).real
        out.append(roots[np.argmin(np.abs(roots - (n @ (P - oi)) / (n @ ui)))])
    return np.array(out)


def _tilted(axis_dir, tilt_deg, az_deg):
    """``axis_dir`` tilted by ``tilt_deg`` about a horizontal axis at azimuth ``az_deg``."""
    a = np.asarray(axis_dir, float)
    t1, t2 = tangent_basis(a)
    k = math.cos(math.radians(az_deg)) * t1 + math.sin(math.radians(az_deg)) * t2
    return Rotation.from_rotvec(math.radians(tilt_deg) * k).apply(a)


def _ring(n_beams, radius=50.0, slant_deg=10.0, standoff=40.0, seed=0):
    """n beams around -z converging toward the axis, origins at z = standoff (ring slightly
    irregular, for generic tests)."""
    rng = np.random.default_rng(seed)
    ang = np.linspace(0, 2 * np.pi, n_beams, endpoint=False) + rng.uniform(0, 0.2, n_beams)
    s, c = math.sin(math.radians(slant_deg)), math.cos(math.radians(slant_deg))
    o = np.c_[(radius + standoff * math.tan(math.radians(slant_deg))) * np.cos(ang),
              (radius + standoff * math.tan(math.radians(slant_deg))) * np.sin(ang),
              np.full(n_beams, standoff) + rng.uniform(-1, 1, n_beams)]
    u = np.c_[-s * np.cos(ang), -s * np.sin(ang), -np.full(n_beams, c)]
    return o, u


SURFACES = {  # k1, k2 (1/mm), sign as measure_normal's: > 0 bends away from the beams
    "convex sphere": (1 / 800, 1 / 800),
    "concave sphere": (-1 / 1200, -1 / 1200),
    "cylinder": (1 / 600, 0.0),
    "saddle": (1 / 900, -1 / 1500),
    "ellipsoidal": (1 / 700, 1 / 2500),
}


@pytest.mark.parametrize("surface", list(SURFACES))
@pytest.mark.parametrize("tilt_deg, az_deg", [(0.0, 0.0), (4.0, 70.0), (10.0, 200.0)])
def test_noise_free_exact_on_paraboloids(surface, tilt_deg, az_deg):
    """Curvature given: the normal where the tool axis meets the skin within 1e-6 deg and the
    point within 1e-6 mm, on seed 001's head (tool axis from its mounting) and a 6-beam head."""
    k1, k2 = SURFACES[surface]
    rig = load_rig()
    p, a = tool_line(rig)
    heads = [(rig, (rig.origins, rig.directions), p + 1.5 * a, -a)]
    o6, u6 = _ring(6, seed=1)
    heads.append(((o6, u6), (o6, u6), np.array([0.0, 0.0, 2.0]), np.array([0, 0, 1.0])))
    for head, (o, u), P, n_axis in heads:
        n = _tilted(n_axis, tilt_deg, az_deg)
        d1 = tangent_basis(n)[0] + 0.3 * tangent_basis(n)[1]
        L = _ray_surface(np.asarray(o), np.asarray(u), P, n, k1, k2, d1)
        at = None if head is rig else (np.zeros(3), np.array([0, 0, -1.0]))
        m = measure_normal(head, L, sigma=0.01, curvature={"k1": k1, "k2": k2, "d1": d1}, at=at)
        assert angle_deg(m.normal, n) < 1e-6, (surface, angle_deg(m.normal, n))
        assert np.linalg.norm(m.point - P) < 1e-6
        assert m.model == "given" and m.curvature.k1 == k1
        assert m.statistic < 1e-6                      # noise-free: the model fits exactly


def test_plane_model_on_a_curved_skin_says_so():
    """Seed 001's head on a sphere of 2 m: the plane model does not fit; the message says a curved
    surface may be the cause (4 beams: a fault cannot be excluded), and the curvature fixes it."""
    rig = load_rig()
    p, a = tool_line(rig)
    L = _ray_sphere(rig.origins, rig.directions, p, -a, 2000.0)
    with pytest.raises(SurfaceModelError, match=NOT_PLANE.replace("?", r"\?")):
        measure_normal(rig, L)
    plane = measure_normal(rig, L, check=False)
    assert angle_deg(plane.normal, -a) > 0.5            # the plane's bias at the tool point
    m = measure_normal(rig, L, curvature={"radius": 2000.0})
    assert not m.fault_detected and angle_deg(m.normal, -a) < 1e-6
    # six beams on a sphere: no single exclusion fits a plane; one curvature does, named
    o, u = _ring(6, seed=2)
    o[:, :2] *= np.array([0.5, 1.0, 0.8, 1.0, 0.6, 0.9])[:, None]       # spots at unequal radii
    L = _ray_sphere(o, u, np.zeros(3), np.array([0, 0, 1.0]), 400.0)
    with pytest.raises(SurfaceModelError, match="one isotropic curvature fits them"):
        measure_normal((o, u), L, sigma=0.01)


@pytest.mark.parametrize("n_beams", [5, 6])
def test_single_gross_reading_isolated_under_the_curved_model(n_beams):
    o, u = _ring(n_beams, seed=n_beams)
    n = _tilted([0, 0, 1.0], 6.0, 30.0)
    k = {"k1": 1 / 700, "k2": 1 / 3000, "d1": [1.0, 0.4, 0]}
    L0 = _ray_surface(o, u, np.zeros(3), n, k["k1"], k["k2"], k["d1"])
    rng = np.random.default_rng(n_beams)
    at = (np.zeros(3), np.array([0, 0, -1.0]))
    for j in range(n_beams):
        L = L0 + rng.normal(0, 0.005, n_beams)
        L[j] += 0.3
        m = measure_normal((o, u), L, sigma=0.005, curvature=k, at=at)
        assert m.excluded == (f"L{j + 1}",) and m.statistic <= m.threshold
        assert abs(m.residuals[j]) > 0.2
        assert angle_deg(m.normal, n) < 5 * m.uncertainty_deg


def _mc(head, L0, n_true, trials, sigma, rng, **kw):
    errs, alarms, meas = [], 0, None
    for _ in range(trials):
        L = L0 + rng.normal(0, sigma, len(L0))
        try:
            meas = measure_normal(head, L, sigma=sigma, **kw)
        except FaultyReadingError:
            alarms += 1
            continue
        alarms += bool(meas.fault_detected)          # a false alarm that "isolated" a beam
        errs.append(angle_deg(meas.normal, n_true))
    return np.array(errs), alarms


def test_curved_uncertainty_matches_monte_carlo():
    """Seed 001's head on a 1 m sphere, radius given (an exact sphere model); a 6-beam head with the curvature fitted
    (isotropic): the RMS angle error of 500 noisy measurements within 10 % of uncertainty_deg."""
    rng = np.random.default_rng(7)
    rig = load_rig()
    p, a = tool_line(rig)
    n = _tilted(-a, 3.0, 40.0)
    L0 = _ray_sphere(rig.origins, rig.directions, p, n, 1000.0)
    ref = measure_normal(rig, L0, curvature={"radius": 1000.0})
    errs, _ = _mc(rig, L0, n, 500, 0.01, rng, curvature={"radius": 1000.0}, check=False)
    assert math.sqrt(np.mean(errs ** 2)) == pytest.approx(ref.uncertainty_deg, rel=0.10)
    o, u = _ring(6, radius=45.0, seed=3)
    n = _tilted([0, 0, 1.0], 5.0, 10.0)
    L0 = _ray_sphere(o, u, np.zeros(3), n, 1500.0)
    at = (np.zeros(3), np.array([0, 0, -1.0]))
    ref = measure_normal((o, u), L0, sigma=0.01, curvature="fit", at=at)
    assert ref.model == "isotropic"
    given = measure_normal((o, u), L0, sigma=0.01, curvature={"radius": 1500.0}, at=at)
    assert ref.uncertainty_deg > 1.05 * given.uncertainty_deg    # the fitted curvature costs
    errs, _ = _mc((o, u), L0, n, 500, 0.01, rng, curvature="fit", at=at, check=False)
    assert math.sqrt(np.mean(errs ** 2)) == pytest.approx(ref.uncertainty_deg, rel=0.10)


def test_false_alarm_rate_on_clean_curved_data():
    """Curvature given, clean readings: the fault test fires at alpha (within +-50 %)."""
    o, u = _ring(6, seed=4)
    n = _tilted([0, 0, 1.0], 8.0, 100.0)
    L0 = _ray_surface(o, u, np.zeros(3), n, 1 / 500, -1 / 2000, [0.2, 1, 0])
    rng = np.random.default_rng(8)
    trials, alpha = 1000, 0.05
    _, alarms = _mc((o, u), L0, n, trials, 0.01, rng, at=(np.zeros(3), np.array([0, 0, -1.0])),
                    curvature={"k1": 1 / 500, "k2": -1 / 2000, "d1": [0.2, 1, 0]}, alpha=alpha)
    assert 0.5 * alpha < alarms / trials < 1.5 * alpha, alarms / trials


def test_fit_recovers_a_sphere_radius():
    """8 beams (two rings of 4, spot radii 30 and 60 mm), sphere of R = 1 m, sigma = 0.01 mm:
    the fitted curvature is unbiased, its stated standard deviation matches the Monte Carlo
    spread within 20 %; 7+ beams fit the full curvature of a cylinder (k1, k2, direction of k1).
    (A single ring cannot: its spots all lie at one radius, so a sphere's sagitta is a constant
    that the point on the tool axis absorbs.)"""
    o, u = _ring(8, radius=60.0, slant_deg=15.0, seed=5)
    o[::2, :2] *= 0.5
    at = (np.zeros(3), np.array([0, 0, -1.0]))
    n = _tilted([0, 0, 1.0], 2.0, 0.0)
    L0 = _ray_sphere(o, u, np.zeros(3), n, 1000.0)
    m0 = measure_normal((o, u), L0, sigma=0.01, curvature="isotropic", at=at)
    assert m0.curvature.radius_mm == pytest.approx(1000.0, rel=1e-9)
    rng = np.random.default_rng(9)
    k = [measure_normal((o, u), L0 + rng.normal(0, 0.01, 8), sigma=0.01, curvature="isotropic",
                        at=at, check=False).curvature.k1 for _ in range(300)]
    assert np.std(k) == pytest.approx(m0.curvature.std_k1, rel=0.2)
    assert abs(np.mean(k) - 1e-3) < 4 * np.std(k) / math.sqrt(len(k))
    # full curvature of a cylinder, k1 along d1
    d1 = np.array([math.cos(0.5), math.sin(0.5), 0.0])
    L = _ray_surface(o, u, np.zeros(3), n, 1 / 800, 0.0, d1)
    m = measure_normal((o, u), L, sigma=0.01, curvature="fit", at=at)
    assert m.model == "full"
    assert m.curvature.k1 == pytest.approx(1 / 800, rel=1e-8) and abs(m.curvature.k2) < 1e-10
    assert abs(abs(m.curvature.d1 @ _frame(n, d1)[0]) - 1) < 1e-10
    assert angle_deg(m.normal, n) < 1e-6
    with pytest.raises(MeasurementError, match="at least 7 beams, the rig has 6"):
        measure_normal((o[:6], u[:6]), L[:6], sigma=0.01, curvature="full", at=at)


def test_bare_pair_without_sigma_warns_and_returns_the_normal():
    o, u = _ring(5, seed=6)
    L = _ray_surface(o, u, np.zeros(3), np.array([0, 0, 1.0]), 1 / 900, 1 / 900, [1, 0, 0])
    with pytest.warns(UserWarning, match="fault test is skipped"):
        m = measure_normal((o, u), L, curvature={"k1": 1 / 900, "k2": 1 / 900, "d1": [1, 0, 0]})
    assert m.uncertainty_deg is None and m.covariance is None and m.statistic is None
    # the paraboloid's normal where the mean line meets it (1.3 mm from the vertex, where the
    # osculating paraboloid differs from the test surface at third order)
    x, y, _ = m.point
    assert np.hypot(x, y) > 1.0
    assert angle_deg(m.normal, [x / 900, y / 900, 1.0]) < 1e-3 and m.points.shape == (5, 3)
    with pytest.warns(UserWarning):
        p = measure_normal((o, u), L)
    assert p.uncertainty_deg is None and p.point is not None


def test_curved_uncertainty_with_calibration_covariance_matches_monte_carlo():
    """Curvature given on a 5-beam head whose beams carry calibration covariances: the RMS angle
    error over draws of reading noise and calibration errors within 10 % of uncertainty_deg."""
    o, u = _ring(5, seed=11)
    n = _tilted([0, 0, 1.0], 4.0, 60.0)
    k = {"k1": 1 / 800, "k2": 1 / 2000, "d1": [1.0, 0.3, 0.0]}
    at = (np.zeros(3), np.array([0, 0, -1.0]))
    rng = np.random.default_rng(12)
    A = rng.normal(size=(5, 5, 5))
    scale = np.diag([0.01, 0.01, 0.01, 2e-4, 2e-4])
    cov = np.array([scale @ (m @ m.T / 5 + np.eye(5)) @ scale for m in A])
    bases = tangent_basis(u)
    rig = rig_from_arrays(o, u, reading_sigma=0.005)
    rig = rig.with_covariances(cov, bases)
    L0 = _ray_surface(o, u, np.zeros(3), n, k["k1"], k["k2"], k["d1"])
    ref = measure_normal(rig, L0, curvature=k, at=at)
    noise_only = measure_normal((o, u), L0, sigma=0.005, curvature=k, at=at)
    assert ref.uncertainty_deg > 1.1 * noise_only.uncertainty_deg
    errs = []
    for _ in range(500):
        x = np.array([rng.multivariate_normal(np.zeros(5), c) for c in cov])
        o2 = o + x[:, :3]
        u2 = u + np.einsum("nk,nkj->nj", x[:, 3:], bases)
        u2 /= np.linalg.norm(u2, axis=1, keepdims=True)
        L = _ray_surface(o2, u2, np.zeros(3), n, k["k1"], k["k2"], k["d1"]) + rng.normal(0, 0.005, 5)
        m = measure_normal((o, u), L, sigma=0.005, curvature=k, at=at, check=False)
        errs.append(angle_deg(m.normal, n))
    assert math.sqrt(np.mean(np.square(errs))) == pytest.approx(ref.uncertainty_deg, rel=0.10)
