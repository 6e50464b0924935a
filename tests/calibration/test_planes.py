"""Plane fitting (Eq. 1-15) and the three outlier policies, incl. the printed Eq. (16) loop."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.stats import norm

from drillrivet.calibration.planes import (fit_plane, fit_plane_eigen, fit_plane_ksigma,
                                           fit_plane_ransac, fit_plane_seed_loop,
                                           plane_residuals)
from drillrivet.foundation.errors import DegenerateFitError


def _plane_points(rng, n, normal, d, noise, half=50.0):
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    e1 = np.cross(normal, [1.0, 0, 0] if abs(normal[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    uv = rng.uniform(-half, half, (n, 2))
    return d * normal + uv[:, :1] * e1 + uv[:, 1:] * e2 + rng.normal(0, noise, (n, 1)) * normal


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n=st.integers(3, 60))
def test_eigen_fit_equals_svd_total_least_squares(seed, n):
    """Independent computation: SVD of the centred points; Eq. (13): lambda_min = sum d_i^2."""
    rng = np.random.default_rng(seed)
    pts = rng.normal(0, 30, (n, 3)) * [1, 1, 0.2] + rng.normal(0, 100, 3)
    normal, d, lam = fit_plane_eigen(pts)
    c = pts.mean(axis=0)
    v = np.linalg.svd(pts - c)[2][-1]
    assert abs(abs(normal @ v) - 1) < 1e-9
    assert d >= 0                                        # the seed's convention d >= 0
    assert abs(normal @ c - d) < 1e-9 * (1 + abs(d))    # Eq. (6): through the centroid
    r = plane_residuals(np.r_[normal, d], pts)
    assert lam[0] == pytest.approx(r @ r, rel=1e-9, abs=1e-9)


def test_exact_plane_is_recovered_and_orientation_can_be_chosen():
    rng = np.random.default_rng(1)
    n0 = np.array([0.545, 0.446, 0.710]) / np.linalg.norm([0.545, 0.446, 0.710])
    pts = _plane_points(rng, 30, n0, 2.645, 0.0)
    fit = fit_plane(pts)
    np.testing.assert_allclose(fit.normal, n0, atol=1e-12)
    assert fit.d == pytest.approx(2.645, abs=1e-10)
    flipped = fit_plane(pts, orient=[0, 0, -100])
    np.testing.assert_allclose(flipped.normal, -n0, atol=1e-12)
    assert flipped.d == pytest.approx(-2.645, abs=1e-10)


@pytest.mark.parametrize("pts, what", [
    ([[0, 0, 0], [1, 1, 1]], "at least 3"),
    ([[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]], "collinear"),
    ([[5, 5, 5]] * 4, "coincide"),
    ([[0, 0, 0], [1, 0, float("nan")], [0, 1, 0]], "not finite"),
    ([[0, 0], [1, 0], [0, 1]], "shape"),
])
@pytest.mark.parametrize("policy", ["none", "seed", "ksigma", "ransac"])
def test_degenerate_point_sets_raise(pts, what, policy):
    with pytest.raises(DegenerateFitError, match=what):
        fit_plane(pts, policy)


def test_unknown_policy_raises():
    with pytest.raises(DegenerateFitError, match="unknown outlier policy"):
        fit_plane([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "magic")


def test_printed_loop_first_round_drops_the_half_normal_tail():
    """As printed, d_i = |r_i| and sigma = std(d_i): for Gaussian r the first round drops
    P(|r| > 2 sqrt(1 - 2/pi) s) = 22.8 % of clean points (computed from the normal CDF)."""
    rng = np.random.default_rng(2)
    pts = _plane_points(rng, 40000, [0, 0, 1], 0.0, 0.01)
    normal, d, _ = fit_plane_eigen(pts)
    di = np.abs(plane_residuals(np.r_[normal, d], pts))
    dropped = np.mean(di > 2 * np.std(di, ddof=1))
    expected = 2 * norm.sf(2 * math.sqrt(1 - 2 / math.pi))
    assert expected == pytest.approx(0.228, abs=5e-4)
    assert dropped == pytest.approx(expected, abs=0.006)     # 3 binomial sigma at n = 40000


def test_printed_loop_erodes_clean_data_to_a_handful_of_points():
    """The printed loop never settles on clean Gaussian data: it ends with <= 4 of 200 points
    or fails for leaving < 3, while the k = 3 reading keeps >= 97 %."""
    rng = np.random.default_rng(3)
    ends = []
    for _ in range(20):
        pts = _plane_points(rng, 200, [0.3, -0.2, 1.0], 5.0, 0.01)
        try:
            ends.append(fit_plane_seed_loop(pts).n_inliers)
        except DegenerateFitError as e:
            assert "would leave" in str(e)
            ends.append(0)
        assert fit_plane_ksigma(pts).n_inliers >= 194
    assert max(ends) <= 4
    assert ends.count(0) >= 5                   # most runs end in the typed error


def test_printed_loop_error_when_fewer_than_three_points_would_remain():
    # coplanar points: all d_i = 0, sigma = 0, nothing exceeds 2 sigma: kept
    pts = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0.0], [10, 10, 0.0]])
    assert fit_plane_seed_loop(pts).n_inliers == 4
    # a square with alternating heights: all |d_i| = h, so sigma = 0 and every point is
    # "beyond 2 sigma": the printed loop would drop all four
    h = 0.01
    pts = np.array([[0, 0, h], [10, 0, -h], [10, 10, h], [0, 10, -h]])
    with pytest.raises(DegenerateFitError, match="would leave 0 of 4 points after round 1"):
        fit_plane_seed_loop(pts)
    # the conventional reading has no redundancy to judge with and keeps them
    assert fit_plane_ksigma(pts).n_inliers == 4


def test_ksigma_removes_gross_outliers_and_recovers_the_plane():
    rng = np.random.default_rng(4)
    n0 = np.array([0.2, -0.1, 1.0]) / np.linalg.norm([0.2, -0.1, 1.0])
    pts = _plane_points(rng, 300, n0, 12.0, 0.005)
    bad = rng.choice(300, 10, replace=False)
    pts[bad] += n0 * rng.uniform(0.5, 2.0, (10, 1))
    fit = fit_plane_ksigma(pts)
    assert not fit.inliers[bad].any()
    assert fit.n_inliers >= 285
    assert math.degrees(math.acos(min(1, fit.normal @ n0))) < 0.005
    assert fit.d == pytest.approx(12.0, abs=0.003)
    with pytest.raises(DegenerateFitError, match="positive"):
        fit_plane_ksigma(pts, k=0)


def test_ransac_handles_40_percent_outliers_and_is_seeded():
    rng = np.random.default_rng(5)
    n0 = np.array([0.545, 0.446, 0.710]) / np.linalg.norm([0.545, 0.446, 0.710])
    pts = _plane_points(rng, 200, n0, 2.645, 0.005)
    bad = np.arange(80)
    pts[bad] += rng.uniform(-3, 3, (80, 3))
    # ordinary least squares is ruined, k-sigma rejection starting from it is not enough
    assert math.degrees(math.acos(min(1, abs(fit_plane(pts).normal @ n0)))) > 0.2
    fit = fit_plane_ransac(pts, seed=7)
    again = fit_plane_ransac(pts, seed=7)
    np.testing.assert_array_equal(fit.inliers, again.inliers)
    good = np.abs(plane_residuals(np.r_[n0, 2.645], pts)) < 0.02
    assert fit.inliers[80:].mean() > 0.98
    assert np.count_nonzero(fit.inliers[:80] & ~good[:80]) == 0
    assert math.degrees(math.acos(min(1, abs(fit.normal @ n0)))) < 0.01
    with_threshold = fit_plane_ransac(pts, threshold=0.02, seed=7)
    assert with_threshold.inliers[80:].mean() > 0.99


def test_ransac_exhaustive_on_small_sets_and_exact_data():
    pts = np.array([[0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1], [0.5, 0.5, 3.0]])
    fit = fit_plane_ransac(pts)
    assert fit.inliers.tolist() == [True, True, True, True, False]
    np.testing.assert_allclose(fit.normal, [0, 0, 1], atol=1e-12)
