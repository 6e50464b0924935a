"""Plane fit and outlier policies: behaviours mutation testing found unchecked (issue 16)."""

from itertools import combinations

import numpy as np
import pytest

from drillrivet.calibration.planes import (as_point_sets, fit_plane, fit_plane_eigen,
                                           fit_plane_ksigma, fit_plane_ransac,
                                           fit_plane_seed_loop, fit_planes)
from drillrivet.foundation.errors import DegenerateFitError


def _grid(n=6, z=0.0):
    x, y = np.meshgrid(np.linspace(-20, 20, n), np.linspace(-15, 15, n))
    return np.c_[x.ravel(), y.ravel(), np.full(n * n, z)]


def test_ksigma_on_exactly_planar_data_keeps_every_point():
    """Mutant: `>=` in the rejection test drops every point of an exact plane and raises."""
    p = _grid(z=5.0)
    fit = fit_plane(p, "ksigma")
    assert fit.n_inliers == len(p) and fit.n_rejected == 0 and fit.rounds == 0


@pytest.mark.parametrize("points, want", [
    ([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], [0, 0, 1.0]),
    ([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]][::-1], [0, 0, 1.0]),
    ([[0.8, 0, 0.6], [-0.8, 0, -0.6], [0, 1, 0], [0, -1, 0]], [-0.6, 0, 0.8]),
    ([[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0]], [0, 1.0, 0]),
])
def test_orientation_rule_for_a_plane_through_the_origin(points, want):
    """d = 0 exactly (centroid at the origin): the normal's largest component is made positive
    (mutant: the comparison flipped or the d == 0 case dropped)."""
    n, d, _ = fit_plane_eigen(points)
    assert d == 0.0
    assert np.allclose(n, want, atol=1e-12)


def test_orientation_rule_off_the_origin_and_toward_a_point():
    for z in (3.0, -3.0):
        n, d, _ = fit_plane_eigen(_grid(z=z))
        assert d > 0 and n @ [0, 0, 1] == pytest.approx(np.sign(z))
    # toward a point: above the plane z = 3, and below it but on the origin's side (z = 1),
    # where "toward the point" and "d >= 0" disagree
    for oz, want in ((10.0, 1.0), (1.0, -1.0), (-10.0, -1.0)):
        n, d, _ = fit_plane_eigen(_grid(z=3.0), orient=[0, 0, oz])
        assert n @ [0, 0, 1] == pytest.approx(want) and d == pytest.approx(3.0 * want)


def test_plane_fit_rms_against_independent_computation():
    rng = np.random.default_rng(7)
    p = _grid(8)
    p[:, 2] = 0.2 * p[:, 0] - 0.1 * p[:, 1] + 4 + rng.normal(0, 0.05, len(p))
    fit = fit_plane(p)
    # independent: total least squares through the centroid by SVD
    c = p.mean(axis=0)
    nrm = np.linalg.svd(p - c)[2][-1]
    r = (p - c) @ nrm
    assert fit.rms == pytest.approx(np.sqrt(np.mean(r ** 2)), rel=1e-10)
    assert abs(fit.normal @ nrm) == pytest.approx(1.0, abs=1e-12)


def _line_and_one_point(scale=1.0, jitter=1e-10, n=30):
    """n points on a line (length 100 scale) with a perpendicular jitter of ``jitter`` of its
    length, and one point 10 scale off the line, last: the set spans a plane."""
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0, 100, n))
    line = np.c_[t, 2 * t, 3 * t] / np.sqrt(14) + rng.normal(0, jitter * 100, (n, 3))
    return scale * np.r_[line, [[0, 10, -20 / 3]]]


def _samples_miss_the_last_point(n, iterations):
    """A seed whose random samples (numpy's stream, as documented) never hold point n - 1."""
    for seed in range(100):
        rng = np.random.default_rng(seed)
        if all(n - 1 not in rng.choice(n, 3, replace=False) for _ in range(iterations)):
            return seed
    raise AssertionError("no such seed")


@pytest.mark.parametrize("scale", [1e-3, 1.0, 1e3])
def test_random_ransac_on_collinear_samples_raises_typed_error(scale):
    """The set spans a plane (one point off the line), but no random sample holds that point:
    every sample is collinear (to 1e-10 of its size, within COLLINEAR_TOL at any scale), which
    must raise DegenerateFitError, not a numpy error or a plane through a sliver."""
    p = _line_and_one_point(scale)
    seed = _samples_miss_the_last_point(len(p), 5)
    fit_plane_eigen(p)                                   # the whole set is not collinear
    with pytest.raises(DegenerateFitError, match="every 3-point sample of the 31 points is collinear"):
        fit_plane_ransac(p, iterations=5, seed=seed)
    # a jitter of 1e-4 of the length is a plane (of the jitter) for every sample
    q = _line_and_one_point(scale, jitter=1e-4)
    assert fit_plane_ransac(q, iterations=5, seed=seed).samples == 5


def test_seed_loop_with_exactly_three_points_left_does_not_raise():
    """Only fewer than 3 points left should raise (mutant: `<= 3`). These 5 points (found by a
    seeded search) lose two in the first round of the printed 2-sigma loop."""
    p = np.random.default_rng(1)
    p = np.c_[p.uniform(-10, 10, (5, 2)), p.normal(0, 1, 5)]
    fit = fit_plane(p, "seed")
    assert fit.n_inliers == 3 and fit.rounds == 1
    assert fit.rms == pytest.approx(0.0, abs=1e-12)       # three points define the plane


def test_ksigma_scale_has_n_minus_3_degrees_of_freedom():
    """sigma = sqrt(sum r^2 / (n - 3)): with k chosen between the two scales the decision of the
    largest residual differs (mutant: n or n - 1 in the denominator)."""
    rng = np.random.default_rng(11)
    p = _grid(3)                                         # 9 points
    p[:, 2] = rng.normal(0, 1.0, 9)
    fit0 = fit_plane(p)
    r = (p @ fit0.normal) - fit0.d
    s3 = np.sqrt(r @ r / (9 - 3))
    s0 = np.sqrt(r @ r / 9)
    worst = np.max(np.abs(r))
    k = worst / np.sqrt(s3 * s0)                         # between worst/s3 and worst/s0
    assert worst / s3 < k < worst / s0
    fit = fit_plane(p, "ksigma", k=k)
    assert fit.n_rejected == 0                           # with n - 3 the worst point stays


def test_ransac_exhaustive_and_random_sampling_are_observable():
    rng = np.random.default_rng(5)
    p = _grid(4)                                         # 16 points: C(16, 3) = 560 subsets
    p[:, 2] = rng.normal(0, 0.01, 16)
    p[0, 2] += 3.0
    exhaustive = fit_plane_ransac(p, iterations=1000)
    a = fit_plane_ransac(p, iterations=50, seed=1)
    b = fit_plane_ransac(p, iterations=50, seed=1)
    assert not exhaustive.inliers[0] and not a.inliers[0]
    assert np.array_equal(a.inliers, b.inliers) and a.normal.tolist() == b.normal.tolist()
    for fit in (exhaustive, a):
        assert fit.policy == "ransac" and fit.rounds == 1
    assert (exhaustive.sampling, exhaustive.samples) == ("exhaustive", 560)
    assert (a.sampling, a.samples) == ("random", 50)
    assert fit_plane(p).sampling is None


# ---------------------------------------------------------------- independent oracles

def _oracle_ransac(p, samples=None, threshold=None, k=3.0, power=2):
    """RANSAC written from the docstring alone, by brute force: a plane per non-collinear
    3-point sample (every subset unless ``samples``), the reweighted least-median-of-squares
    scale (Rousseeuw), then the sample with the most inliers and the least sum of squared
    distances (``power`` only to show that the tie-break matters)."""
    p = np.asarray(p, float)
    n = len(p)
    rows = []
    for i, j, m in (samples if samples is not None else combinations(range(n), 3)):
        a, b, c = p[i], p[j], p[m]
        nrm = np.cross(b - a, c - a)
        if np.linalg.norm(nrm) <= 1e-7 * max(np.linalg.norm(b - a), np.linalg.norm(c - a)) ** 2:
            continue
        rows.append(np.abs((p - a) @ (nrm / np.linalg.norm(nrm))))
    R = np.array(rows)
    info = {}
    if threshold is None:
        med = np.median(R ** 2, axis=1)
        b = int(np.argmin(med))
        s0 = 1.4826 * (1 + 5 / (n - 3)) * np.sqrt(med[b])
        w = R[b] <= 2.5 * s0
        robust = np.sqrt(np.sum(R[b, w] ** 2) / (w.sum() - 3))
        threshold = max(k * robust, 1e-9 * max(1.0, np.abs(p).max()))
        info = {"w": int(w.sum()), "s0": s0, "resid": R[b]}
    inl = R <= threshold
    count = inl.sum(axis=1)
    err = np.where(inl, R ** power, 0.0).sum(axis=1)
    best = min(range(len(R)), key=lambda s: (-count[s], err[s]))
    return inl[best], threshold, info


def _oracle_ksigma(p, k=3.0):
    """k-sigma rejection from the docstring: SVD plane, RMS with n - 3 dof, drop |r| > k sigma."""
    keep = np.ones(len(p), bool)
    rounds = 0
    while keep.sum() > 3:
        q = p[keep]
        c = q.mean(axis=0)
        r = (q - c) @ np.linalg.svd(q - c, full_matrices=False)[2][-1]
        drop = np.abs(r) > k * np.sqrt(r @ r / (len(q) - 3))
        if not drop.any():
            break
        keep[np.flatnonzero(keep)[drop]] = False
        rounds += 1
    return keep, rounds


def _oracle_seed_rounds(p, factor=2.0):
    """The printed loop from Sect. 1.1: |d_i|, their std (n - 1), drop > 2 sigma: the round in
    which fewer than 3 points would be left (or None) and the points kept."""
    keep = np.ones(len(p), bool)
    rounds = 0
    while True:
        q = p[keep]
        c = q.mean(axis=0)
        di = np.abs((q - c) @ np.linalg.svd(q - c, full_matrices=False)[2][-1])
        drop = di > factor * np.std(di, ddof=1)
        if not drop.any():
            return None, keep
        rounds += 1
        if keep.sum() - drop.sum() < 3:
            return rounds, keep
        keep[np.flatnonzero(keep)[drop]] = False


def _noisy_plane(seed, n, noise=0.05, tails=(), gross=()):
    """n points near z = 0.1 x - 0.2 y + 5 (a 40 x 30 patch), the first ones moved by ``tails``
    (in units of ``noise``) and then ``gross`` (mm) along z."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform([-20, -15], [20, 15], (n, 2))
    z = 0.1 * xy[:, 0] - 0.2 * xy[:, 1] + 5 + rng.normal(0, noise, n)
    off = np.r_[np.asarray(tails, float) * noise, np.asarray(gross, float)]
    z[:len(off)] += off
    return np.c_[xy, z]


# ---------------------------------------------------------------- RANSAC against the oracle

@pytest.mark.parametrize("seed, n, tails, gross", [
    (1, 14, (2.0, 2.6, 3.2, 3.8, 4.6), (3.0, -4.0)),
    (2, 12, (2.2, 2.9, 3.5, 4.2, 5.5, 7.0), (6.0,)),
    (3, 13, (1.8, 2.4, 3.0, 4.0, 5.0, 6.0, 8.0), ()),
    (5, 8, (2.5, 3.5, 5.0), ()),                         # few points: 5 / (n - 3) matters
    (1, 8, (2.0, 2.5, 3.0, 4.0), ()),
])
def test_ransac_threshold_is_the_reweighted_lmeds_scale(seed, n, tails, gross):
    """The inlier distance equals k times Rousseeuw's reweighted LMedS scale computed by brute
    force over every 3-point subset; points in the tails near 2.5 s0 make the reweighting
    (its factor, the 5 / (n - 3) correction, the m - 3 dof) decide who is in."""
    p = _noisy_plane(seed, n, tails=tails, gross=gross)
    want, thr, info = _oracle_ransac(p)
    fit = fit_plane_ransac(p, iterations=1000)
    assert fit.sampling == "exhaustive"
    assert fit.threshold == pytest.approx(thr, rel=1e-9)
    assert fit.inliers.tolist() == want.tolist()
    # fit_plane's ransac uses k = 3 by default, and passes k through
    assert fit_plane(p, "ransac", iterations=1000).threshold == pytest.approx(thr, rel=1e-9)
    assert fit_plane(p, "ransac", k=2.0, iterations=1000).threshold == pytest.approx(
        _oracle_ransac(p, k=2.0)[1], rel=1e-9)


def test_ransac_reweighted_scale_with_four_points_in_the_window():
    """Six points, four near a plane and two far: the reweighting keeps 4 (one residual
    besides the sample's three), so its m - 3 = 1 dof is the whole scale."""
    p = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [10, 10, 0.02], [5, 5, 9], [2, 7, -8.0]])
    want, thr, info = _oracle_ransac(p)
    assert info["w"] == 4
    fit = fit_plane_ransac(p)
    assert fit.threshold == pytest.approx(thr, rel=1e-9)
    assert fit.inliers.tolist() == want.tolist()


#: (seed, n, noise = threshold) where the most-inliers samples tie (found by a seeded search)
TIES = [(6, 8, 1.0), (30, 8, 0.3), (17, 10, 0.3), (12, 10, 1.0)]


@pytest.mark.parametrize("seed, n, thr", TIES)
def test_ransac_consensus_ties_go_to_the_least_squared_error(seed, n, thr):
    """With a given threshold, among the samples with the most inliers the one with the least
    sum of squared distances wins (brute force)."""
    p = _noisy_plane(seed, n, noise=thr)
    want, _, _ = _oracle_ransac(p, threshold=thr)
    fit = fit_plane_ransac(p, threshold=thr)
    assert fit.inliers.tolist() == want.tolist() and fit.threshold == thr


def test_the_tie_break_cases_have_teeth():
    """In those cases a sum of absolute, or of cubed, distances would pick another set."""
    differ = {1: 0, 3: 0}
    for seed, n, thr in TIES:
        p = _noisy_plane(seed, n, noise=thr)
        want = _oracle_ransac(p, threshold=thr)[0].tolist()
        for power in differ:
            differ[power] += _oracle_ransac(p, threshold=thr, power=power)[0].tolist() != want
    assert differ[1] and differ[3], differ


def test_ransac_random_samples_are_numpys_documented_stream():
    """Random sampling draws ``iterations`` samples of 3 distinct points from
    ``numpy.random.default_rng(seed)`` (defaults 300 and 0): the oracle run on the same samples
    gives the same threshold and consensus set."""
    p = _noisy_plane(4, 40, tails=(2.5, 3.0, 3.5, 4.5), gross=(2.0, -3.0, 4.0))
    for kw, seed, its in ((dict(), 0, 300), (dict(seed=5, iterations=40), 5, 40)):
        rng = np.random.default_rng(seed)
        samples = [rng.choice(40, 3, replace=False) for _ in range(its)]
        want, thr, _ = _oracle_ransac(p, samples=samples)
        fit = fit_plane_ransac(p, **kw)
        assert (fit.sampling, fit.samples) == ("random", its)
        assert fit.threshold == pytest.approx(thr, rel=1e-9)
        assert fit.inliers.tolist() == want.tolist()
    # the stream matters: another seed's samples give another scale
    assert fit_plane_ransac(p, seed=1).threshold != fit_plane_ransac(p).threshold


def test_random_samples_are_three_distinct_points():
    """Four points in general position, one random sample: always a plane through 3 of them
    (a sample with a repeated point would be degenerate)."""
    p = np.array([[0, 0, 0], [10, 0, 1], [0, 10, 2], [10, 10, -3.0]])
    for seed in range(10):
        fit = fit_plane_ransac(p, iterations=1, seed=seed)
        assert fit.sampling == "random" and fit.n_inliers == 3 and fit.rounds == 1
        assert fit.rms == pytest.approx(0.0, abs=1e-12)


def test_exhaustive_when_the_subsets_are_exactly_iterations():
    p = _noisy_plane(5, 6)                               # C(6, 3) = 20 subsets
    assert (fit_plane_ransac(p, iterations=20).sampling, fit_plane_ransac(p, iterations=20).samples) \
        == ("exhaustive", 20)
    assert (fit_plane_ransac(p, iterations=19).sampling, fit_plane_ransac(p, iterations=19).samples) \
        == ("random", 19)


def test_inlier_threshold_is_inclusive():
    """An explicit threshold: a point at exactly that distance is an inlier."""
    g = _grid(3)
    p = np.r_[g, [[0, 0, 0.5]]]
    assert fit_plane_ransac(p, threshold=0.5).n_inliers == 10
    assert fit_plane_ransac(p, threshold=0.4999).n_inliers == 9


@pytest.mark.parametrize("scale, off, inlier", [(0.05, 1.5e-9, False), (0.05, 0.5e-9, True),
                                                (10.0, 5e-8, True), (10.0, 6e-7, False)])
def test_exact_data_threshold_floor_is_relative(scale, off, inlier):
    """On exact data the robust scale is rounding: the inlier distance is its floor,
    1e-9 max(1, max |x|) (1e-9 mm below unit coordinates, 2e-7 mm at 200 mm)."""
    g = _grid(3) * scale
    p = np.r_[g, [[0.1 * scale, 0.2 * scale, off]]]
    fit = fit_plane_ransac(p)
    assert fit.threshold == pytest.approx(1e-9 * max(1.0, np.abs(p).max()), rel=1e-12)
    assert bool(fit.inliers[-1]) is inlier and fit.n_inliers == 9 + inlier


@pytest.mark.parametrize("s, t", [(1e-4, 0.0), (1e4, 0.0), (1.0, 3e4), (1e3, -5e5)])
def test_ransac_is_invariant_to_scale_and_translation(s, t):
    """Sample degeneracy and scales are relative: scaling and moving the points gives the
    same consensus set, the same normal and a scaled threshold."""
    p = _noisy_plane(6, 10, noise=0.2, tails=(3.0, 4.0), gross=(2.5,))
    ref = fit_plane_ransac(p)
    fit = fit_plane_ransac(s * p + t)
    assert fit.inliers.tolist() == ref.inliers.tolist()
    assert abs(fit.normal @ ref.normal) == pytest.approx(1.0, abs=1e-9)
    assert fit.threshold == pytest.approx(s * ref.threshold, rel=1e-6)


def test_repeated_points_do_not_break_ransac():
    """A point measured three times: the sample of its three copies is degenerate and skipped."""
    p = _noisy_plane(7, 13, noise=0.05, tails=(3.0,), gross=(1.0,))
    p = np.r_[p, p[2:3], p[2:3]]
    want, thr, _ = _oracle_ransac(p)
    fit = fit_plane_ransac(p, iterations=1000)
    assert np.isfinite(fit.threshold) and fit.threshold == pytest.approx(thr, rel=1e-9)
    assert fit.inliers.tolist() == want.tolist()


def test_ransac_with_exactly_three_inliers_and_round_counts():
    p = np.array([[0, 0, 0], [10, 0, 1], [0, 10, 2], [10, 10, -3.0]])
    fit = fit_plane_ransac(p)                            # every subset: a plane through 3
    assert fit.n_inliers == 3 and fit.rounds == 1
    exact = fit_plane_ransac(_grid(3, z=2.0))
    assert exact.n_inliers == 9 and exact.rounds == 0 and exact.n_rejected == 0
    assert fit_plane(_noisy_plane(8, 10)).rounds == 0


@pytest.mark.parametrize("kw, match", [
    (dict(threshold=0.0), "threshold must be positive"),
    (dict(threshold=-1.0), "threshold must be positive"),
    (dict(threshold=float("nan")), "threshold must be positive"),
    (dict(k=0.0), "k must be positive"),
    (dict(k=-3.0), "k must be positive"),
    (dict(iterations=0), "iterations must be a positive integer"),
    (dict(iterations=2.5), "iterations must be a positive integer"),
    (dict(iterations=True), "iterations must be a positive integer"),
])
def test_ransac_options_are_validated(kw, match):
    with pytest.raises(DegenerateFitError, match=match):
        fit_plane_ransac(_noisy_plane(9, 8), **kw)
    assert fit_plane_ransac(_noisy_plane(9, 8), iterations=1).samples == 1
    p = _noisy_plane(9, 8)                                 # k in (0, 1] is a valid factor
    assert fit_plane_ransac(p, k=0.5).threshold == pytest.approx(_oracle_ransac(p, k=0.5)[1])


# ---------------------------------------------------------------- k-sigma and the seed loop

def test_ksigma_default_k_is_3_and_rounds_are_counted():
    """Against the oracle loop: a point at 3.5 sigma goes with k = 3 (not with k = 4)."""
    p = _noisy_plane(11, 40, noise=0.05, tails=(3.6, -3.4, 6.0), gross=(1.0, -2.0))
    keep, rounds = _oracle_ksigma(p, 3.0)
    assert rounds >= 2 and keep.tolist() != _oracle_ksigma(p, 4.0)[0].tolist()
    for fit in (fit_plane_ksigma(p), fit_plane(p, "ksigma")):
        assert fit.inliers.tolist() == keep.tolist() and fit.rounds == rounds


def test_ksigma_small_k_and_the_last_three_points():
    """Four points: sigma has one dof (|r_i| <= sigma), so only k < 1 rejects. k between the
    two largest |r_i| / sigma drops one (3 left: a fit); between the 2nd and 3rd, two (an
    error naming 2 of 4 after round 1)."""
    p = np.array([[0, 0, 0], [10, 0, 0.3], [0, 10, -0.1], [10, 10, 0.5]])
    c = p.mean(axis=0)
    r = (p - c) @ np.linalg.svd(p - c)[2][-1]
    q = np.sort(np.abs(r) / np.linalg.norm(r))[::-1]
    assert q[0] > q[1] > q[2]
    fit = fit_plane_ksigma(p, k=(q[0] + q[1]) / 2)
    assert fit.n_inliers == 3 and fit.rounds == 1
    with pytest.raises(DegenerateFitError,
                       match=r"-sigma rejection would leave 2 of 4 points after round 1:"):
        fit_plane_ksigma(p, k=(q[1] + q[2]) / 2)
    # k = 0.5 on an exact plane: nothing to reject (k in (0, 1] is a valid factor)
    assert fit_plane_ksigma(_grid(z=5.0), k=0.5).n_rejected == 0


def test_ksigma_on_three_points_warns_nothing():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = fit_plane_ksigma([[0, 0, 0], [1, 0, 0.1], [0, 1, 0.2]])
    assert fit.n_inliers == 3 and fit.rounds == 0


def test_ksigma_scale_is_not_n_minus_4():
    """The other side of the n - 3 dof: k between worst / s(n-3) and worst / s(n-4) drops the
    worst point with n - 3 (the larger n - 4 scale would keep it)."""
    rng = np.random.default_rng(11)
    p = _grid(3)
    p[:, 2] = rng.normal(0, 1.0, 9)
    fit0 = fit_plane(p)
    r = (p @ fit0.normal) - fit0.d
    s3, s4 = np.sqrt(r @ r / 6), np.sqrt(r @ r / 5)
    worst = int(np.argmax(np.abs(r)))
    k = abs(r[worst]) / np.sqrt(s3 * s4)
    assert abs(r[worst]) / s4 < k < abs(r[worst]) / s3
    assert not fit_plane(p, "ksigma", k=k).inliers[worst]


def test_seed_loop_error_carries_the_round_of_the_oracle():
    h = 0.01                                             # every |d_i| = h: all 4 dropped
    square = np.array([[0, 0, h], [10, 0, -h], [10, 10, h], [0, 10, -h]])
    rng = np.random.default_rng(1)                       # the doctest's: 2 of 1000 in round 13
    clean = np.c_[rng.uniform(-50, 50, (1000, 2)), rng.normal(0, 0.01, 1000)]
    for p in (square, clean):
        want, _ = _oracle_seed_rounds(p)
        assert want is not None
        with pytest.raises(DegenerateFitError, match=f"after round {want}:") as e:
            fit_plane(p, "seed")
        assert e.value.rounds == want


# ---------------------------------------------------------------- eigen fit: tolerances, sign

def _tetrahedron(spread, centre):
    v = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1.0]]) / np.sqrt(3)
    return np.asarray(centre, float) + spread * v


@pytest.mark.parametrize("centre", [(0.3, 0.2, 0.1), (400.0, -700.0, 1000.0)])
def test_coincidence_tolerance_is_1e_10_of_the_coordinates(centre):
    """Points coincide when their RMS spread along the principal axis (SVD) is at most 1e-10
    times max(1, max |x|): 0.8 of that raises, 1.25 of it is a plane."""
    ref = max(1.0, np.abs(centre).max() + 1e-6)
    for f, coincide in ((0.8, True), (1.25, False)):
        p = _tetrahedron(1.0, centre)
        c = p.mean(axis=0)
        rms = np.linalg.svd(p - c, compute_uv=False)[0] / 2      # sqrt(lam_max / n), n = 4
        p = c + (p - c) * (f * 1e-10 * ref / rms)
        if coincide:
            with pytest.raises(DegenerateFitError, match="coincide"):
                fit_plane_eigen(p)
        else:
            fit_plane_eigen(p)


@pytest.mark.parametrize("scale", [0.01, 1.0, 100.0])
def test_collinearity_tolerance_is_relative(scale):
    """Points are collinear when the second singular value of the centred points is at most
    1e-7 of the first: 0.8 of that raises, 1.25 of it is a plane, at any scale."""
    t = np.linspace(-50, 50, 6)
    base = np.c_[t, 0.5 * t, -0.2 * t]
    off = np.array([1, -1, 1, -1, 1, -1.0])[:, None] * np.array([0, 0.2, 0.5]) / np.sqrt(0.29)
    for f, collinear in ((0.8, True), (1.25, False)):
        e = 1.0
        for _ in range(3):                                # scale the offset onto the ratio
            p = scale * (base + e * off)
            s = np.linalg.svd(p - p.mean(axis=0), compute_uv=False)
            e *= f * 1e-7 / (s[1] / s[0])
        p = scale * (base + e * off)
        if collinear:
            with pytest.raises(DegenerateFitError, match="collinear"):
                fit_plane_eigen(p)
        else:
            fit_plane_eigen(p)


def _through_origin(rng):
    v1, v2 = rng.normal(size=(2, 3))
    return np.array([v1, -v1, v2, -v2])


def test_orientation_rules_for_either_raw_eigenvector_sign():
    """d = 0: the largest component positive; orient on the plane: the d rule; orient at 0.5 on
    either side, and planes at d = +-0.5: the normal toward orient / d >= 0. The cases cover
    both signs of numpy's raw eigenvector (so that a flipped rule is seen)."""
    rng = np.random.default_rng(2)
    raw = set()
    for _ in range(8):
        p = _through_origin(rng)
        n, d, _ = fit_plane_eigen(p)
        assert d == 0.0 and n[np.argmax(np.abs(n))] > 0
        vec = np.linalg.eigh((p - p.mean(axis=0)).T @ (p - p.mean(axis=0)))[1][:, 0]
        raw.add(bool(vec[np.argmax(np.abs(vec))] > 0))
    assert raw == {True, False}
    for _ in range(6):
        R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        g = _grid(4) @ R.T                                 # a plane through the origin's side
        nrm = R[:, 2]
        for h in (0.5, -0.5, 3.0):
            p = g + h * nrm
            n, d, _ = fit_plane_eigen(p)
            assert d == pytest.approx(abs(h), abs=1e-9) and d > 0
            c = p.mean(axis=0)
            assert np.array_equal(fit_plane_eigen(p, orient=c)[0], n)      # on the plane
            for side in (0.5, -0.5):
                m, e, _ = fit_plane_eigen(p, orient=c + side * nrm)
                assert m @ nrm == pytest.approx(np.sign(side), abs=1e-9)


# ---------------------------------------------------------------- API: frozen, keywords, datum

def test_plane_fit_is_immutable():
    import dataclasses

    fit = fit_plane(_grid(3))
    with pytest.raises(dataclasses.FrozenInstanceError):
        fit.d = 1.0


@pytest.mark.parametrize("call", [
    lambda p: fit_plane(p, "ksigma", 2.0),
    lambda p: fit_plane_seed_loop(p, 2.0),
    lambda p: fit_plane_ksigma(p, 3.0),
    lambda p: fit_plane_ransac(p, 3.0),
])
def test_options_are_keyword_only(call):
    with pytest.raises(TypeError):
        call(_noisy_plane(12, 8))


def test_as_point_sets_reads_points_and_leaves_planes():
    X = np.random.default_rng(0).normal(size=(2, 5, 3))
    got = as_point_sets(X)
    assert len(got) == 2 and all(np.array_equal(g, x) for g, x in zip(got, X))
    got = as_point_sets((X[0].tolist(), X[1][:4]))
    assert [g.shape for g in got] == [(5, 3), (4, 3)] and np.array_equal(got[0], X[0])
    for planes in (np.array([[0, 0, 1.0, 5]] * 6), [[0, 0, 1.0, 5]] * 6, np.zeros((2, 5, 2)),
                   np.zeros((2, 2, 5, 3)), [], "planes", None):
        assert as_point_sets(planes) is None


@pytest.mark.parametrize("bad, shape", [
    (np.zeros((4, 2)), r"points, got shape \(4, 2\)"), (np.zeros(3), r"points, got shape \(3,\)"),
    (np.zeros((2, 4, 3)), r"points, got shape \(2, 4, 3\)"), ([[1, 2, 3], [1, 2]], r"points$"),
    ([["a", "b", "c"]] * 3, r"points$"), ([[object(), 1, 2]] * 3, r"points$"),
])
def test_as_point_sets_names_a_malformed_pose(bad, shape):
    from drillrivet.foundation.errors import MeasurementError

    with pytest.raises(MeasurementError, match=r"datum pose 1: expected an \(M, 3\) array of " + shape):
        as_point_sets([np.zeros((3, 3)), bad, np.zeros((3, 3))])


def test_fit_planes_fits_each_pose_and_names_a_degenerate_one():
    a, b = _grid(3, z=1.0), _noisy_plane(13, 8)
    fits = fit_planes([a, b], ["P1", "P2"], "ksigma", orient=[0, 0, -50])
    assert len(fits) == 2 and all(f.policy == "ksigma" for f in fits)
    assert np.allclose(fits[0].plane, [0, 0, -1, -1], atol=1e-12)
    assert fits[1].normal[2] < 0                           # toward orient
    with pytest.raises(DegenerateFitError, match="datum pose P2: the 3 points are collinear"):
        fit_planes([a, [[0, 0, 0], [1, 1, 1], [2, 2, 2.0]]], ["P1", "P2"])
