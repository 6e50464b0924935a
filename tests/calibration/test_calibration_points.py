"""Calibration from measured datum-plane points (beams and planes estimated together), the
goodness-of-fit gate, and the calibration API's edges (read-only arrays, units, errors).

The Monte Carlo checks here are small (seeded, tens of trials, loose bounds); the >= 200-trial
runs are ``python -m drillrivet.calibration.montecarlo --points 30`` (docs/seed001.md)."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from drillrivet.calibration import calibrate, fit_plane
from drillrivet.calibration.beams import tangent_basis
from drillrivet.calibration.example import design_planes, nominal_rig, simulate, true_rig
from drillrivet.calibration.studies import (design_points, monte_carlo, noisy_points,
                                            perturbed_start)
from drillrivet.foundation.errors import ConvergenceError, DegenerateFitError, MeasurementError, PoorFitError

SIGMA, SIGMA_P = 0.01, 0.02


def _angles(A, B):
    return np.arctan2(np.linalg.norm(np.cross(A, B), axis=1), np.einsum("ij,ij->i", A, B))


@pytest.fixture(scope="module")
def case():
    truth = true_rig()
    P = design_planes(truth)
    return truth, P, design_points(truth, P, 20, seed=5)


def test_points_exactly_on_the_planes_recover_beams_and_planes(case):
    truth, P, X = case
    L = simulate(truth, P)
    o0, u0 = perturbed_start(np.random.default_rng(1), truth.origins, truth.directions, 1.0, 2.0)
    for start in ("closed-form", "nominal"):
        res = calibrate(X, L, (o0, u0), start=start)
        assert np.abs(res.origins - truth.origins).max() <= 1e-6
        assert _angles(res.directions, truth.directions).max() <= 1e-8
        assert np.abs(res.planes - P).max() < 1e-9
        assert res.inliers is not None and all(m.all() for m in res.inliers)
        assert res.to_dict()["datum"] == "points"


def test_a_pose_without_three_non_collinear_points_is_a_typed_error_naming_it(case):
    truth, P, X = case
    L = simulate(truth, P)
    poses = [f"P{k + 1}" for k in range(len(P))]
    few = list(X)
    few[3] = X[3][:2]
    with pytest.raises(DegenerateFitError, match="datum pose P4: a plane needs at least 3 points"):
        calibrate(few, L, nominal_rig(), poses=poses)
    line = list(X)
    a, b = X[6][0], X[6][1]
    line[6] = np.array([a + s * (b - a) for s in np.linspace(0, 1, 7)])
    with pytest.raises(DegenerateFitError, match="datum pose P7: .*collinear"):
        calibrate(line, L, nominal_rig(), poses=poses)
    with pytest.raises(MeasurementError, match="datum pose 2: expected an \\(M, 3\\)"):
        calibrate([X[0], X[1], X[2][:, :2]] + list(X[3:]), L, nominal_rig())


def _joint_crb_oracle(truth, P, X, sigma, sigma_p):
    """Independent joint CRB: central finite differences of the plain whitened residuals in
    the test's own parameters (beam: origin and u(t) = (u + E^T t)/|.|; plane: rotation
    vector of its normal about its tangent basis and d)."""
    o, u = np.array(truth.origins), np.array(truth.directions)
    N, K = len(o), len(P)
    E = tangent_basis(u)
    F = tangent_basis(P[:, :3])

    def r(theta):
        out = []
        planes = []
        for k in range(K):
            y = theta[5 * N + 3 * k:5 * N + 3 * k + 3]
            n = Rotation.from_rotvec(F[k].T @ y[:2]).apply(P[k, :3])
            planes.append((n, P[k, 3] + y[2]))
        for n, d in planes:
            for i in range(N):
                p = o[i] + theta[5 * i:5 * i + 3]
                w = u[i] + E[i].T @ theta[5 * i + 3:5 * i + 5]
                w = w / np.linalg.norm(w)
                out.append(-(d - n @ p) / (n @ w) / sigma)
        for (n, d), Xk in zip(planes, X):
            out.extend((Xk @ n - d) / sigma_p)
        return np.array(out)

    h = 1e-6
    th = np.zeros(5 * N + 3 * K)
    J = np.array([(r(th + h * e) - r(th - h * e)) / (2 * h) for e in np.eye(len(th))]).T
    C = np.linalg.inv(J.T @ J)
    return np.array([C[5 * i:5 * i + 5, 5 * i:5 * i + 5] for i in range(N)])


def test_joint_covariance_equals_the_independent_crb_and_includes_the_planes(case):
    truth, P, X = case
    L = simulate(truth, P)                                # noise-free: the optimum is the truth
    res = calibrate(X, L, nominal_rig(), sigma=SIGMA, point_sigma=SIGMA_P)
    C = _joint_crb_oracle(truth, P, X, SIGMA, SIGMA_P)
    np.testing.assert_allclose(res.covariances, C, rtol=1e-5, atol=1e-12)
    exact = calibrate(P, L, nominal_rig(), sigma=SIGMA)
    assert np.all(res.std_mm_deg > exact.std_mm_deg)     # the planes' uncertainty is included
    # units of to_dict(): mm and degrees
    d = res.to_dict()
    np.testing.assert_allclose(d["beams"][2]["std_tilt_deg"], res.std_mm_deg[2, 3:], rtol=1e-15)
    np.testing.assert_allclose(res.std_mm_deg[:, 3:], np.degrees(np.sqrt(
        np.einsum("nii->ni", res.covariances)[:, 3:])), rtol=1e-15)
    # each plane from its points alone (first order, a, b, c, d): the joint estimate, which
    # also has the readings, is at most that uncertain
    for k, (plane, Xk) in enumerate(zip(P, X)):
        F = tangent_basis(plane[:3])
        J = np.c_[Xk @ F.T, -np.ones(len(Xk))] / SIGMA_P          # d(n . x - d)/d(s, d)
        A = np.zeros((4, 3))
        A[:3, :2], A[3, 2] = F.T, 1.0
        alone = np.sqrt(np.diag(A @ np.linalg.inv(J.T @ J) @ A.T))
        assert np.all(res.plane_std[k] <= alone * (1 + 1e-9))
        assert np.all(res.plane_std[k] > 0.3 * alone)


def test_small_monte_carlo_joint_meets_the_crb_and_beats_the_two_step_estimate(case):
    """30 trials: each parameter's RMS within 45 % of the independent joint CRB, their mean
    within 12 %, and the joint estimate's normalised mean-square error below the two-step one's."""
    truth, P, X = case
    C = _joint_crb_oracle(truth, P, X, SIGMA, SIGMA_P)
    bound = np.sqrt(np.einsum("nii->ni", C)) * np.array([1, 1, 1, 180 / math.pi, 180 / math.pi])
    out = monte_carlo(truth, P, SIGMA, trials=30, seed=7, nominal=nominal_rig(), points=X,
                      point_sigma=SIGMA_P, two_step=True, measure=False)
    assert out["failures"] == 0
    ratio = np.sqrt(np.mean(out["param_error"] ** 2, axis=0)) / bound
    assert np.all(np.abs(ratio - 1) < 0.45), ratio
    assert abs(np.mean(ratio) - 1) < 0.12
    joint = np.mean((out["param_error"] / bound) ** 2)
    two = np.mean((out["two_step_error"] / bound) ** 2)
    assert joint < two


def test_ransac_with_ten_percent_gross_outliers_keeps_the_clean_accuracy(case):
    truth, P, X = case
    kw = dict(nominal=nominal_rig(), points=X, point_sigma=SIGMA_P, measure=False, seed=2)
    clean = monte_carlo(truth, P, SIGMA, trials=8, **kw)
    dirty = monte_carlo(truth, P, SIGMA, trials=8, outlier_fraction=0.1, outliers="ransac", **kw)
    naive = monte_carlo(truth, P, SIGMA, trials=4, outlier_fraction=0.1, **kw)

    def rms(o):
        return float(np.sqrt(np.mean(o["param_error"] ** 2)))

    assert dirty["failures"] == 0
    assert rms(dirty) < 1.15 * rms(clean)                 # paired: the same Gaussian noise
    assert rms(naive) > 3 * rms(clean)                    # without a policy they do harm


def test_ransac_rejects_the_outliers_in_calibrate(case):
    truth, P, X = case
    rng = np.random.default_rng(9)
    Y, bad = noisy_points(rng, X, P, SIGMA_P, 0.1)
    L = simulate(truth, P, SIGMA, seed=9)
    res = calibrate(Y, L, nominal_rig(), sigma=SIGMA, point_sigma=SIGMA_P, outliers="ransac")
    for m, b in zip(res.inliers, bad):
        assert not (m & b).any()                          # every outlier rejected
        assert m[~b].mean() > 0.9
    assert res.fit.passed
    with pytest.raises(PoorFitError):                     # kept, the outliers fail the test
        calibrate(Y, L, nominal_rig(), sigma=SIGMA, point_sigma=SIGMA_P)


# ----------------------------------------------------------------------------- the gate

@pytest.mark.parametrize("datum", ["planes", "points"])
def test_pure_noise_readings_fail_the_goodness_of_fit_test(case, datum):
    truth, P, X = case
    L = np.random.default_rng(0).uniform(20.0, 50.0, (len(P), 4))
    D = P if datum == "planes" else X
    with pytest.raises(PoorFitError) as e:
        calibrate(D, L, nominal_rig())
    err = e.value
    assert err.statistic > err.threshold and err.dof > 10 and err.alpha == 1e-3
    assert err.beam in truth.names and err.pose in {str(j) for j in range(len(P))}
    assert f"beam '{err.beam}' on pose {err.pose}" in str(err) and "chi-square" in str(err)
    res = calibrate(D, L, nominal_rig(), accept_poor_fit=True)
    assert res.fit.passed is False and res.fit.statistic == pytest.approx(err.statistic)
    # the worst reading named is the largest residual
    kk, ii = np.unravel_index(np.argmax(np.abs(res.residuals)), res.residuals.shape)
    assert (res.names[ii], res.poses[kk]) == (err.beam, err.pose)


def test_honest_noise_passes_the_test_at_its_false_alarm_rate(case):
    truth, P, X = case
    stats = []
    for seed in range(20):
        res = calibrate(P, simulate(truth, P, SIGMA, seed=seed), nominal_rig(), sigma=SIGMA)
        stats.append(res.fit.statistic / res.fit.dof)
        assert res.fit.passed and res.fit.sigma_source == "given"
    assert 0.7 < np.mean(stats) < 1.3                    # chi-square / dof has mean 1
    res = calibrate(P, simulate(truth, P, SIGMA, seed=1), nominal_rig())
    assert res.fit.sigma_source == "of the nominal rig" and res.fit.passed
    res = calibrate(P, simulate(truth, P, SIGMA, seed=1), (truth.origins, truth.directions))
    assert res.fit.passed is None and "no reading noise known" in res.fit.describe()


# ----------------------------------------------------------------------------- API edges

def test_read_only_rig_arrays_are_accepted(case):
    truth, P, X = case
    o, u = truth.origins, truth.directions
    assert not o.flags.writeable and not u.flags.writeable
    o0, u0 = perturbed_start(np.random.default_rng(0), o, u)
    Pf = P.copy()
    Pf.flags.writeable = False
    Xf = []
    for x in X:
        x = x.copy()
        x.flags.writeable = False
        Xf.append(x)
    L = simulate(truth, P)
    L.flags.writeable = False
    for datum in (Pf, Xf):
        res = calibrate(datum, L, truth)
        assert np.abs(res.origins - o).max() < 1e-6


def test_convergence_error_names_solver_and_status():
    e = ConvergenceError("snopt stopped", solver="snopt", status="kIterationLimit")
    assert (e.solver, e.status, str(e)) == ("snopt", "kIterationLimit", "snopt stopped")
    assert ConvergenceError("x").solver is None


def test_two_step_start_is_the_eigen_fit_of_each_plane(case):
    """The joint program starts from fit_plane (the seed's eigenvalue method) of each pose."""
    truth, P, X = case
    Y, _ = noisy_points(np.random.default_rng(4), X, P, SIGMA_P)
    fits = np.array([fit_plane(x, orient=truth.origins.mean(axis=0)).plane for x in Y])
    L = simulate(truth, P, SIGMA, seed=4)
    res = calibrate(Y, L, nominal_rig(), sigma=SIGMA, point_sigma=SIGMA_P)
    two = calibrate(fits, L, nominal_rig(), sigma=SIGMA, accept_poor_fit=True)   # see below
    moved = np.abs(res.planes - fits).max()
    assert 0 < moved < 5 * res.plane_std.max()            # the readings refine the planes
    assert np.abs(res.origins - two.origins).max() < 5 * res.std_mm_deg[:, :3].max()
