"""The curved-skin model (calibration/surface.py) against independent computations: behaviours
mutation testing found unchecked (issue 16). Small and fast: this is the first file of the
module's mutation subset.

The oracles are written here: a sphere's readings from the ray-sphere intersection, a
paraboloid's from Brent's method on its implicit equation in a frame built with ``np.cross``,
the fitted parameters' covariance from a finite-difference Jacobian of those readings (the
Gauss-Markov ``(J^T W J)^-1``), and the weighted least-squares minimum from scipy."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq, least_squares

from drillrivet.calibration.surface import (Curvature, model_parameters, paraboloid_readings,
                                            parse_curvature, principal_frame)
from drillrivet.calibration.surface_fit import fit_paraboloid
from drillrivet.foundation.errors import MeasurementError

SIGMA = 0.01
AT = (np.zeros(3), np.array([0.0, 0.0, -1.0]))


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _head(radii=(50.0, 25.0, 40.0, 30.0, 45.0, 20.0, 35.0), slant_deg=8.0, z=40.0):
    """Beams at unequal spot distances around the z axis, converging slightly toward it."""
    r = np.asarray(radii, float)
    t = np.linspace(0, 2 * np.pi, len(r), endpoint=False) + 0.1
    s, c = math.sin(math.radians(slant_deg)), math.cos(math.radians(slant_deg))
    o = np.c_[r * np.cos(t), r * np.sin(t), np.full(len(r), z)]
    u = np.c_[-s * np.cos(t), -s * np.sin(t), -np.full(len(r), c)]
    return o, u


def _sphere_L(o, u, P, n, k):
    """Ray-sphere readings: the sphere touching P with unit normal n (toward the beams) and
    curvature k (centre P - n / k), the root nearest the tangent plane's reading."""
    n = _unit(n)
    c = P - n / k
    out = []
    for oi, ui in zip(o, u):
        y = oi - c
        roots = np.roots([1.0, 2 * ui @ y, y @ y - 1 / k ** 2])
        assert np.isreal(roots).all(), "the beam misses the sphere"
        roots = roots.real
        out.append(roots[np.argmin(np.abs(roots - (n @ (P - oi)) / (n @ ui)))])
    return np.array(out)


def _frame(n, d1):
    e1 = _unit(np.asarray(d1, float) - (np.asarray(d1, float) @ n) * n)
    return e1, np.cross(n, e1)


def _paraboloid_L(o, u, P, n, k1, k2, d1, kn=0.0):
    """Readings on n.X + (k1 (e1.X)^2 + k2 (e2.X)^2 + kn (n.X)^2) / 2 = 0 (X = x - P): Brent's
    method on the implicit function around the tangent plane's reading."""
    n = _unit(n)
    e1, e2 = _frame(n, d1)
    out = []
    for oi, ui in zip(o, u):
        def f(L):
            X = oi + L * ui - P
            return X @ n + 0.5 * (k1 * (X @ e1) ** 2 + k2 * (X @ e2) ** 2 + kn * (X @ n) ** 2)
        L0 = (n @ (P - oi)) / (n @ ui)
        out.append(brentq(f, L0 - 0.3 * L0, L0 + 0.3 * L0, xtol=1e-13, rtol=1e-15))
    return np.array(out)


# --- Curvature, parse_curvature ----------------------------------------------------------------

def test_curvature_radius_and_its_standard_deviation():
    c = Curvature(2e-3, 2e-3, np.array([1.0, 0, 0]), "isotropic", 1e-5, 1e-5, kn=2e-3)
    assert c.radius_mm == pytest.approx(500.0)
    # first order: R = 1/k, dR = dk / k^2 (here 1e-5 / 4e-6 = 2.5 mm)
    assert c.std_radius_mm == pytest.approx(2.5)
    d = c.to_dict()
    assert d["radius_mm"] == pytest.approx(500.0) and d["std_radius_mm"] == pytest.approx(2.5)
    assert d["kn_per_mm"] == 2e-3 and d["d1"] == [1.0, 0.0, 0.0]
    flat = Curvature(0.0, 0.0, np.array([1.0, 0, 0]), "isotropic", 1e-5, 1e-5)
    assert flat.radius_mm == math.inf and flat.std_radius_mm is None
    assert flat.to_dict()["radius_mm"] is None
    cyl = Curvature(1e-3, 0.0, np.array([1.0, 0, 0]), "full", 1e-5, 1e-5, 0.1)
    assert cyl.radius_mm is None and cyl.std_radius_mm is None
    assert cyl.to_dict()["radius_mm"] is None
    assert Curvature(1e-3, 1e-3, np.array([1.0, 0, 0])).std_radius_mm is None   # not fitted
    concave = Curvature(-4e-3, -4e-3, np.array([1.0, 0, 0]), "isotropic", 2e-5, 2e-5)
    assert concave.radius_mm == pytest.approx(-250.0)
    assert concave.std_radius_mm == pytest.approx(2e-5 / 16e-6)


def test_parse_curvature_models_and_values():
    assert parse_curvature(None) == ("plane", None)
    for s in ("fit", "isotropic", "full"):
        assert parse_curvature(s) == (s, None)
    c = Curvature(1e-3, 5e-4, np.array([0.0, 1.0, 0.0]))
    assert parse_curvature(c) == ("given", c)
    model, s = parse_curvature({"radius": -500.0})
    assert model == "given" and (s.k1, s.k2, s.kn) == (-2e-3, -2e-3, -2e-3)
    assert s.d1.tolist() == [1.0, 0.0, 0.0]
    model, g = parse_curvature({"k1": 1e-3, "k2": -2e-4, "d1": [[3.0], [4.0], [0.0]]})
    assert model == "given" and (g.k1, g.k2, g.kn) == (1e-3, -2e-4, 0.0)
    assert g.d1 == pytest.approx([0.6, 0.8, 0.0])                  # unit, any shape of 3
    assert parse_curvature({"k1": 1e-3, "k2": 0, "d1": [0, 0, 5.0], "kn": 1e-3})[1].kn == 1e-3


@pytest.mark.parametrize("spec, match", [
    ("sphere", r"expected None, a mapping"),
    ([1e-3, 1e-3], r"got list"),
    ({"radius": "big"}, r"radius \(mm\) must be a number, got 'big'"),
    ({"radius": float("inf")}, r"radius \(mm\) must be finite"),
    ({"radius": 0.0}, r"radius 0 mm is no surface"),
    ({"k1": 1e-3, "k2": 0.0, "d1": [1, 0, 0], "k3": 1.0}, r"unknown \['k3'\]"),
    ({"k1": 1e-3, "d1": [1, 0, 0]}, r"missing \['k2'\]"),
    ({"k1": 1e-3, "k2": 0.0, "d1": "x"}, r"d1 must be 3 numbers"),
    ({"k1": 1e-3, "k2": 0.0, "d1": [1, 0]}, r"d1 must be 3 finite numbers"),
    ({"k1": 1e-3, "k2": 0.0, "d1": [1, float("nan"), 0]}, r"d1 must be 3 finite numbers"),
    ({"k1": 1e-3, "k2": 0.0, "d1": [0, 0, 0]}, r"not all zero"),
    ({"k1": 1e-3, "k2": float("nan"), "d1": [1, 0, 0]}, r"k2 \(1/mm\) must be finite"),
    ({"k1": None, "k2": 0.0, "d1": [1, 0, 0]}, r"k1 \(1/mm\) must be a number"),
    ({"k1": 1e-3, "k2": 0.0, "d1": [1, 0, 0], "kn": float("inf")}, r"kn \(1/mm\) must be finite"),
])
def test_bad_curvature_is_refused_naming_the_field(spec, match):
    with pytest.raises(MeasurementError, match=match):
        parse_curvature(spec)


def test_model_parameters():
    assert [model_parameters(m) for m in ("plane", "given", "isotropic", "full")] == [3, 3, 4, 6]


# --- principal_frame ---------------------------------------------------------------------------

def test_principal_frame_is_d1_projected_and_n_cross_e1():
    rng = np.random.default_rng(1)
    for _ in range(5):
        n, d1 = _unit(rng.normal(size=3)), rng.normal(size=3)
        E = principal_frame(n, d1)
        e1, e2 = _frame(n, d1)
        np.testing.assert_allclose(E, [e1, e2], atol=1e-12)


@pytest.mark.parametrize("scale", [1e-8, 1.0, 1e8])
def test_principal_frame_tolerance_is_relative_to_the_length_of_d1(scale):
    """d1 is a direction: 1e-5 rad off the normal has a tangent component, 1e-7 rad has none
    (the 1e-6 tolerance), whatever its length."""
    n = np.array([0.0, 0.0, 1.0])
    ok = principal_frame(n, scale * np.array([1e-5, 0.0, 1.0]))
    np.testing.assert_allclose(ok, [[1, 0, 0], [0, 1, 0]], atol=1e-9)
    with pytest.raises(MeasurementError, match="d1 is along the surface normal"):
        principal_frame(n, scale * np.array([0.0, 1e-7, 1.0]))


# --- readings ----------------------------------------------------------------------------------

def test_paraboloid_readings_match_brent_on_the_implicit_surface():
    """Tilted normal, d1 off the axes, unequal spots; pure paraboloid, a cylinder made exact by
    kn = k1, a saddle and a concave sphere (kn = k)."""
    o, u = _head()
    P = np.array([1.0, -2.0, -3.0])
    n = _unit([0.1, -0.05, 1.0])
    d1 = np.array([1.0, 0.4, 0.2])
    for k1, k2, kn in [(1 / 300, 1 / 900, 0.0), (1 / 250, 0.0, 1 / 250), (1 / 400, -1 / 700, 0.0),
                       (-1 / 500, -1 / 500, -1 / 500)]:
        L = paraboloid_readings(o, u, P, n, k1, k2, d1, kn=kn)
        np.testing.assert_allclose(L, _paraboloid_L(o, u, P, n, k1, k2, d1, kn), rtol=0, atol=1e-9)
    # a sphere with kn = k is exact: the ray-sphere intersection
    np.testing.assert_allclose(paraboloid_readings(o, u, P, 2.0 * n, 1 / 200, 1 / 200, d1, kn=1 / 200),
                               _sphere_L(o, u, P, n, 1 / 200), rtol=0, atol=1e-9)


def test_paraboloid_readings_refuse_a_beam_that_misses_or_meets_behind():
    o = np.array([[0.0, 0, 40.0], [60.0, 0, 40.0]])
    u = np.tile([0.0, 0.0, -1.0], (2, 1))
    # a sphere of radius 50: the beam 60 mm off the axis misses it
    with pytest.raises(MeasurementError, match="beam 1 does not meet the surface"):
        paraboloid_readings(o, u, [0, 0, 0], [0, 0, 1.0], 0.02, 0.02, [1, 0, 0], kn=0.02)
    # the plane above the beams: behind them
    with pytest.raises(MeasurementError, match="beam 0 does not meet"):
        paraboloid_readings(o, u, [0, 0, 50.0], [0, 0, 1.0], 0.0, 0.0, [1, 0, 0])
    # a beam 0.5 mm above the plane reads 0.5 mm; a beam tangent to a sphere (R = 64 mm, the
    # numbers exact in binary) touches it at its equator
    assert paraboloid_readings(o[:1], u[:1], [0, 0, 39.5], [0, 0, 1.0], 0.0, 0.0, [1, 0, 0]).tolist() == [0.5]
    k = 1 / 64
    assert paraboloid_readings([[64.0, 0, 40.0]], [[0, 0, -1.0]], [0, 0, 0], [0, 0, 1.0], k, k, [1, 0, 0],
                               kn=k).tolist() == [104.0]
    # a beam starting on the surface reads 0: no reading
    with pytest.raises(MeasurementError, match="beam 0 does not meet"):
        paraboloid_readings(o, u, [0, 0, 40.0], [0, 0, 1.0], 0.0, 0.0, [1, 0, 0])


# --- fit_paraboloid ----------------------------------------------------------------------------

def _tangent(n):
    """An orthonormal pair perpendicular to the unit n (np.cross, independent of the library)."""
    t = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    t = _unit(t)
    return t, np.cross(n, t)


def _sphere_model(o, u, n0):
    """Readings of the sphere (t, alpha, beta, k): the point a0 + t a on the AT line, the normal
    n0 tilted by (alpha, beta) in its tangent plane, curvature k (an exact sphere)."""
    b0, b1 = _tangent(n0)

    def L(th):
        n = _unit(n0 + th[1] * b0 + th[2] * b1)
        return _sphere_L(o, u, AT[0] + th[0] * AT[1], n, th[3])
    return L, np.array([b0, b1])


def _fd_jacobian(f, th, steps):
    J = []
    for k, h in enumerate(steps):
        tp, tm = th.copy(), th.copy()
        tp[k] += h
        tm[k] -= h
        J.append((f(tp) - f(tm)) / (2 * h))
    return np.array(J).T


N_TRUE = _unit([0.08, -0.05, 1.0])
K_TRUE = 1 / 400


def test_isotropic_fit_is_the_weighted_least_squares_optimum_with_its_gauss_markov_covariance():
    o, u = _head()
    rng = np.random.default_rng(5)
    P = AT[0] + 3.0 * AT[1]
    L = _sphere_L(o, u, P, N_TRUE, K_TRUE) + rng.normal(0, SIGMA, len(o))
    fit = fit_paraboloid(o, u, L, line=AT, model="isotropic", sigma=SIGMA)
    model, B = _sphere_model(o, u, N_TRUE)
    opt = least_squares(lambda th: (L - model(th)) / SIGMA, [3.0, 0, 0, K_TRUE], x_scale=[1, 1e-3, 1e-3, 1e-5],
                        xtol=1e-15, ftol=1e-15, gtol=1e-15)
    n_opt = _unit(N_TRUE + opt.x[1] * B[0] + opt.x[2] * B[1])
    assert fit.point == pytest.approx(AT[0] + opt.x[0] * AT[1], abs=1e-7)
    assert fit.normal == pytest.approx(n_opt, abs=1e-9)
    assert fit.curvature.k1 == pytest.approx(opt.x[3], rel=1e-7)
    assert fit.curvature.source == "isotropic" and fit.curvature.kn == fit.curvature.k1
    assert fit.statistic == pytest.approx(2 * opt.cost, rel=1e-6)
    assert fit.dof == len(o) - 4
    np.testing.assert_allclose(fit.residuals, L - model(opt.x), atol=1e-9)
    # perpendicular residuals: the signed distance of each spot from the sphere (first order)
    c = fit.point - fit.normal / fit.curvature.k1
    Q = o + L[:, None] * u
    np.testing.assert_allclose(fit.perpendicular, np.linalg.norm(Q - c, axis=1) - 1 / fit.curvature.k1,
                               atol=1e-6)
    # Gauss-Markov: (J^T J)^-1 of the whitened readings at the optimum
    J = _fd_jacobian(lambda th: model(th) / SIGMA, opt.x, [1e-4, 1e-6, 1e-6, 1e-8])
    C = np.linalg.inv(J.T @ J)
    assert fit.curvature.std_k1 == pytest.approx(math.sqrt(C[3, 3]), rel=1e-4)
    assert fit.curvature.std_k2 == fit.curvature.std_k1
    Cn = B.T @ C[1:3, 1:3] @ B
    np.testing.assert_allclose(fit.normal_covariance, Cn, rtol=0, atol=1e-4 * np.trace(Cn))
    np.testing.assert_allclose(fit.point_covariance, C[0, 0] * np.outer(AT[1], AT[1]),
                               rtol=0, atol=1e-4 * C[0, 0])
    # the parameters are (t along the line, two normal increments, k): t's and k's block
    Ct = fit.theta_covariance
    np.testing.assert_allclose(Ct[np.ix_([0, 3], [0, 3])], C[np.ix_([0, 3], [0, 3])], rtol=1e-4)
    assert abs(C[0, 3]) > 0.1 * math.sqrt(C[0, 0] * C[3, 3])      # t and k correlate here


def test_isotropic_fit_weights_the_calibration_covariance_as_an_equivalent_reading_error():
    """Each beam's calibration covariance (origin and direction about its basis) adds the
    variance of the reading a perturbed beam would give on the surface: j C j^T with j the
    reading's derivative w.r.t. the beam (finite differences of the ray-sphere reading)."""
    o, u = _head()
    N = len(o)
    rng = np.random.default_rng(6)
    P = AT[0] + 3.0 * AT[1]
    L = _sphere_L(o, u, P, N_TRUE, K_TRUE) + rng.normal(0, SIGMA, N)
    bases = np.array([_tangent(ui) for ui in u])
    scale = np.array([0.02, 0.01, 0.03, 3e-4, 1e-4])
    cov = np.array([np.diag((scale * rng.uniform(0.5, 2.0, 5)) ** 2) for _ in range(N)])
    fit = fit_paraboloid(o, u, L, line=AT, model="isotropic", sigma=SIGMA, calibration=(cov, bases))
    v = np.empty(N)
    for i in range(N):
        def reading(d, i=i):
            ui = _unit(u[i] + d[3:] @ bases[i])
            return _sphere_L((o[i] + d[:3])[None], ui[None], fit.point, fit.normal, fit.curvature.k1)[0]
        j = _fd_jacobian(lambda d: np.array([reading(d)]), np.zeros(5), [1e-4] * 3 + [1e-7] * 2)[0]
        v[i] = SIGMA ** 2 + j @ cov[i] @ j
    assert np.ptp(v) > 0.5 * v.min()                     # the weights differ from beam to beam
    model, B = _sphere_model(o, u, N_TRUE)
    w = 1 / np.sqrt(v)
    opt = least_squares(lambda th: (L - model(th)) * w, [3.0, 0, 0, K_TRUE], x_scale=[1, 1e-3, 1e-3, 1e-5],
                        xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert fit.curvature.k1 == pytest.approx(opt.x[3], rel=1e-5)
    assert fit.statistic == pytest.approx(2 * opt.cost, rel=1e-4)
    J = _fd_jacobian(lambda th: model(th) * w, opt.x, [1e-4, 1e-6, 1e-6, 1e-8])
    assert fit.curvature.std_k1 == pytest.approx(math.sqrt(np.linalg.inv(J.T @ J)[3, 3]), rel=1e-3)


def test_unweighted_fit_without_sigma_has_no_statistic_and_the_same_optimum():
    o, u = _head()
    rng = np.random.default_rng(7)
    L = _sphere_L(o, u, AT[0] + 3.0 * AT[1], N_TRUE, K_TRUE) + rng.normal(0, SIGMA, len(o))
    a = fit_paraboloid(o, u, L, line=AT, model="isotropic")
    b = fit_paraboloid(o, u, L, line=AT, model="isotropic", sigma=SIGMA)
    assert a.statistic is None and a.normal_covariance is None and a.point_covariance is None
    assert a.theta_covariance is None and a.curvature.std_k1 is None
    assert a.normal == pytest.approx(b.normal, abs=1e-10) and a.curvature.k1 == pytest.approx(b.curvature.k1)
    assert a.normal @ u.mean(axis=0) < 0                  # toward the beams, from the default start


def test_a_model_with_as_many_beams_as_parameters_fits_exactly_and_fewer_is_refused():
    o, u = _head(radii=(50.0, 20.0, 35.0, 28.0))
    L = _sphere_L(o, u, AT[0] + 3.0 * AT[1], N_TRUE, K_TRUE)
    fit = fit_paraboloid(o, u, L, line=AT, model="isotropic", sigma=SIGMA)
    assert fit.dof == 0 and fit.curvature.k1 == pytest.approx(K_TRUE, rel=1e-8)
    assert fit.normal == pytest.approx(N_TRUE, abs=1e-10)
    with pytest.raises(MeasurementError, match="the full surface model has 6 parameters, the rig has 4 beams"):
        fit_paraboloid(o, u, L, line=AT, model="full", sigma=SIGMA)


def test_full_fit_orders_the_curvatures_and_states_their_gauss_markov_deviations():
    """A saddle whose larger curvature is across d1: the fit reports k1 >= k2 with d1 along the
    larger one; std_k1, std_k2 and std_d1_deg are those of (J^T J)^-1 of the paraboloid
    readings (Brent) in (t, alpha, beta, k1, k2, angle of d1)."""
    o, u = _head(radii=(50.0, 25.0, 40.0, 30.0, 45.0, 20.0, 35.0, 48.0))
    P = AT[0] + 3.0 * AT[1]
    e1, e2 = _frame(N_TRUE, [1.0, 0.3, 0.0])
    kx, ky = -1 / 900, 1 / 300                                  # along e1, along e2
    L = _paraboloid_L(o, u, P, N_TRUE, kx, ky, e1)
    fit = fit_paraboloid(o, u, L, line=AT, model="full", sigma=SIGMA)
    c = fit.curvature
    assert (c.k1, c.k2) == pytest.approx((ky, kx), rel=1e-7) and c.source == "full"
    assert abs(c.d1 @ e2) == pytest.approx(1.0, abs=1e-9)
    assert fit.normal == pytest.approx(N_TRUE, abs=1e-10) and fit.point == pytest.approx(P, abs=1e-8)
    b0, b1 = _tangent(N_TRUE)

    def model(th):
        n = _unit(N_TRUE + th[1] * b0 + th[2] * b1)
        d1 = math.cos(th[5]) * e2 + math.sin(th[5]) * e1
        return _paraboloid_L(o, u, AT[0] + th[0] * AT[1], n, th[3], th[4], d1) / SIGMA
    J = _fd_jacobian(model, np.array([3.0, 0, 0, ky, kx, 0.0]), [1e-4, 1e-6, 1e-6, 1e-8, 1e-8, 1e-5])
    C = np.linalg.inv(J.T @ J)
    assert c.std_k1 == pytest.approx(math.sqrt(C[3, 3]), rel=1e-3)
    assert c.std_k2 == pytest.approx(math.sqrt(C[4, 4]), rel=1e-3)
    assert c.std_d1_deg == pytest.approx(math.degrees(math.sqrt(C[5, 5])), rel=1e-3)


def test_strongly_curved_fits_converge_from_a_flat_start():
    """A small sphere (R = 60 mm, spots up to 50 mm: sagittas up to 27 mm) and a strongly curved
    saddle, started from the flat surface: the isotropic fit reaches the weighted least-squares
    optimum (scipy, started at the truth) and the full fit the noise-free truth."""
    o, u = _head()
    rng = np.random.default_rng(9)
    P = AT[0] + 3.0 * AT[1]
    k = 1 / 60
    L = _sphere_L(o, u, P, N_TRUE, k) + rng.normal(0, SIGMA, len(o))
    fit = fit_paraboloid(o, u, L, line=AT, model="isotropic", sigma=SIGMA)
    model, B = _sphere_model(o, u, N_TRUE)
    opt = least_squares(lambda th: (L - model(th)) / SIGMA, [3.0, 0, 0, k], x_scale=[1, 1e-3, 1e-3, 1e-5],
                        xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert fit.curvature.k1 == pytest.approx(opt.x[3], rel=1e-9)
    assert fit.point == pytest.approx(AT[0] + opt.x[0] * AT[1], abs=1e-9)
    assert fit.statistic == pytest.approx(2 * opt.cost, rel=1e-9)
    c = fit.point - fit.normal / fit.curvature.k1         # spots far from the tangent plane
    Q = o + L[:, None] * u
    np.testing.assert_allclose(fit.perpendicular, np.linalg.norm(Q - c, axis=1) - 1 / fit.curvature.k1,
                               atol=1e-5)
    o8, u8 = _head(radii=(50.0, 25.0, 40.0, 30.0, 45.0, 20.0, 35.0, 48.0))
    e1, _ = _frame(N_TRUE, [1.0, 0.3, 0.0])
    L8 = _paraboloid_L(o8, u8, P, N_TRUE, 1 / 70, -1 / 90, e1)
    full = fit_paraboloid(o8, u8, L8, line=AT, model="full", sigma=SIGMA)
    assert (full.curvature.k1, full.curvature.k2) == pytest.approx((1 / 70, -1 / 90), rel=1e-9)
    assert full.normal == pytest.approx(N_TRUE, abs=1e-11)


def test_perpendicular_residuals_are_distances_from_a_paraboloid():
    """Curvature given (a pure paraboloid, no kn): each spot's perpendicular residual is its
    signed distance from the surface (the nearest surface point found by scipy; first order in
    the residual), positive on the beams' side."""
    from scipy.optimize import minimize

    o, u = _head()
    P = AT[0] + 3.0 * AT[1]
    e1, e2 = _frame(N_TRUE, [1.0, 0.3, 0.0])
    k1, k2 = 1 / 150, 1 / 600
    L = _paraboloid_L(o, u, P, N_TRUE, k1, k2, e1)
    L[2] += 0.3
    L[5] -= 0.2
    curv = Curvature(k1, k2, e1)
    fit = fit_paraboloid(o, u, L, line=AT, model="given", curvature=curv, sigma=SIGMA)

    def surface(x, E, n):
        return fit.point + x[0] * E[0] + x[1] * E[1] - 0.5 * (k1 * x[0] ** 2 + k2 * x[1] ** 2) * n
    E = _frame(fit.normal, e1)
    dist = []
    for q in o + L[:, None] * u:
        x = minimize(lambda x: np.sum((q - surface(x, E, fit.normal)) ** 2),
                     [(q - fit.point) @ E[0], (q - fit.point) @ E[1]], method="BFGS",
                     options={"gtol": 1e-12}).x
        y = surface(x, E, fit.normal)
        grad = fit.normal + (k1 * x[0] * E[0] + k2 * x[1] * E[1])   # side of the normal there
        dist.append(np.sign((q - y) @ grad) * np.linalg.norm(q - y))
    np.testing.assert_allclose(fit.perpendicular, dist, atol=2e-5)
    assert abs(fit.perpendicular[2]) > 0.05 and fit.curvature is curv and fit.dof == len(o) - 3


def test_results_are_frozen_and_a_given_curvature_is_a_pure_paraboloid_by_default():
    import dataclasses

    c = Curvature(1e-3, 5e-4, np.array([1.0, 0, 0]))
    assert c.kn == 0.0 and c.source == "given" and c.std_k1 is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.k1 = 0.0
    o, u = _head()
    fit = fit_paraboloid(o, u, _paraboloid_L(o, u, AT[0] + 3.0 * AT[1], N_TRUE, 1e-3, 5e-4, [1.0, 0, 0]),
                         line=AT, model="given", curvature=c, sigma=SIGMA)
    assert fit.statistic < 1e-9                          # no fourth-order term: exact
    with pytest.raises(dataclasses.FrozenInstanceError):
        fit.dof = 0


def test_plane_model_of_the_fit_is_the_weighted_plane_and_options_are_keyword_only():
    """model='plane' (no curvature): the plane through the spots on the readings' scale (beams at
    equal slant: equal weights, so the least-squares plane of the spot heights); the line's
    direction may have any length."""
    o, u = _head(slant_deg=0.0)
    rng = np.random.default_rng(13)
    L = 43.0 + 0.05 * o[:, 0] / 50 + rng.normal(0, SIGMA, len(o))
    fit = fit_paraboloid(o, u, L, line=(AT[0], 4.0 * AT[1]), model="plane", sigma=SIGMA)
    Q = o + L[:, None] * u
    A = np.c_[np.ones(len(o)), Q[:, :2]]
    c, *_ = np.linalg.lstsq(A, Q[:, 2], rcond=None)
    assert fit.normal == pytest.approx(_unit([-c[1], -c[2], 1.0]), abs=1e-9)
    assert fit.point == pytest.approx([0.0, 0.0, c[0]], abs=1e-9)
    assert fit.curvature is None and fit.dof == len(o) - 3
    with pytest.raises(TypeError):
        fit_paraboloid(o, u, L, AT, "plane")
    with pytest.raises(MeasurementError, match="surface model: expected one of plane, given, isotropic, full"):
        fit_paraboloid(o, u, L, line=AT, model="sphere")


def test_a_given_radius_smaller_than_the_spots_reach_is_refused():
    """A 30 mm sphere cannot hold spots 50 mm from the tool axis: the fit says a beam misses it."""
    from drillrivet.calibration.normal import measure_normal

    o, u = _head()
    L = _sphere_L(o, u, AT[0] + 3.0 * AT[1], N_TRUE, 1 / 400)
    with pytest.raises(MeasurementError, match="a beam misses the fitted surface"):
        measure_normal((o, u), L, sigma=SIGMA, curvature={"radius": 30.0}, at=AT)


def test_the_line_is_a_line_whatever_point_and_direction_length_describe_it():
    """The tool axis given by a point 400 mm up the line and a direction of length 3: the same
    surface point, normal and curvature, and the first parameter's variance stays in mm^2 along
    the line (a strongly curved sphere, R = 60 mm, from the flat start)."""
    o, u = _head()
    rng = np.random.default_rng(14)
    L = _sphere_L(o, u, AT[0] + 3.0 * AT[1], N_TRUE, 1 / 60) + rng.normal(0, SIGMA, len(o))
    ref = fit_paraboloid(o, u, L, line=AT, model="isotropic", sigma=SIGMA)
    far = fit_paraboloid(o, u, L, line=(AT[0] - 400.0 * AT[1], 3.0 * AT[1]), model="isotropic", sigma=SIGMA)
    assert far.point == pytest.approx(ref.point, abs=1e-9)
    assert far.normal == pytest.approx(ref.normal, abs=1e-11)
    assert far.curvature.k1 == pytest.approx(ref.curvature.k1, rel=1e-9)
    assert far.theta_covariance[0, 0] == pytest.approx(ref.theta_covariance[0, 0], rel=1e-6)
    np.testing.assert_allclose(far.point_covariance, ref.point_covariance, rtol=1e-6, atol=1e-15)


@pytest.mark.parametrize("R, n", [(-64.0, [0.03, -0.27, 1.0]), (86.0, [0.64, -0.08, 1.0])])
def test_a_tilted_small_sphere_from_a_far_start_needs_the_damping(R, n):
    """A sphere of 64 or 86 mm (concave, convex) tilted by 15 or 33 degrees, the line given by a
    point 450 mm up it: plain Gauss-Newton steps overshoot (a beam leaves the surface); the
    damped iterations reach the weighted least-squares optimum (scipy, started at the truth)."""
    o, u = _head()
    n = _unit(n)
    rng = np.random.default_rng(15)
    L = _sphere_L(o, u, AT[0], n, 1 / R) + rng.normal(0, SIGMA, len(o))
    fit = fit_paraboloid(o, u, L, line=(AT[0] - 450.0 * AT[1], AT[1]), model="isotropic", sigma=SIGMA)
    model, _ = _sphere_model(o, u, n)
    opt = least_squares(lambda th: (L - model(th)) / SIGMA, [0.0, 0, 0, 1 / R], x_scale=[1, 1e-3, 1e-3, 1e-5],
                        xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert fit.curvature.k1 == pytest.approx(opt.x[3], rel=1e-8)
    assert fit.statistic == pytest.approx(2 * opt.cost, rel=1e-8)
