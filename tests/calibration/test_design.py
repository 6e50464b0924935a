"""calibration.design: the angle distribution, the design family, CRB propagation to the
drilling axis (against independent computations and a seeded Drake Monte Carlo), the
optimiser, and the outlier-policy study."""

import doctest
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.stats import norm, rice

from drillrivet.calibration import angles as AS, calibrate, design as D, measure_normal
from drillrivet.calibration import identifiability as I, optimise as O, studies as ST, sweeps as W
from drillrivet.calibration.beams import reading_jacobian, readings, tangent_basis
from drillrivet.calibration.example import (angle_deg, datum_point, design_planes,
                                            normal_error_nominal, nominal_rig, true_rig)
from drillrivet.calibration.planes import fit_plane_eigen


@pytest.fixture(scope="module")
def rig():
    return true_rig()


@pytest.mark.parametrize("name", ["angles", "uncertainty", "identifiability", "design",
                                  "optimise", "sweeps", "studies", "calibrate", "example",
                                  "montecarlo", "measurements", "beams", "goodness", "planes"])
def test_docstring_examples(name):
    import sys

    import drillrivet.calibration  # noqa: F401  (the package imports every module named)
    __import__(f"drillrivet.calibration.{name}")
    result = doctest.testmod(sys.modules[f"drillrivet.calibration.{name}"])
    assert result.attempted > 0 and result.failed == 0


# ----------------------------------------------------------------------------- angle law

def test_angle_quantiles_match_closed_forms():
    """Isotropic: Rayleigh; a degenerate direction: half-normal; isotropic with a bias: Rice."""
    s = 0.003
    for q in (0.5, 0.9, 0.95, 0.99):
        rayleigh = s * math.sqrt(-2 * math.log(1 - q))
        assert AS.angle_quantile_deg(s ** 2 * np.eye(2), q) == pytest.approx(math.degrees(rayleigh), rel=1e-6)
        assert AS.angle_quantile_deg(s ** 2 * np.eye(2), q, exact=True) == pytest.approx(
            math.degrees(rayleigh), rel=1e-9)
        half = s * norm.ppf(0.5 + q / 2)
        assert AS.angle_quantile_deg(np.diag([s ** 2, 0.0]), q) == pytest.approx(math.degrees(half), rel=1e-6)
        b = np.array([2.5 * s, 0.0])
        assert AS.angle_quantile_deg(s ** 2 * np.eye(2), q, bias=b) == pytest.approx(
            math.degrees(rice.ppf(q, 2.5, scale=s)), rel=1e-8)


def test_angle_cdf_matches_sampling_for_anisotropic_biased_3d_covariance():
    rng = np.random.default_rng(7)
    n = np.array([0.3, -0.2, 0.93]); n /= np.linalg.norm(n)
    T = tangent_basis(n)
    A = rng.normal(size=(2, 2)) * [1e-3, 3e-4]
    C2 = A @ A.T
    C3 = T.T @ C2 @ T                                   # rank 2, orthogonal to n
    b3 = T.T @ np.array([4e-4, -1e-4])
    x = rng.multivariate_normal(np.zeros(2), C2, 200_000) + T @ b3
    ang = np.hypot(x[:, 0], x[:, 1])
    for r in np.quantile(ang, [0.1, 0.5, 0.9, 0.99]):
        assert float(AS.angle_cdf(r, C3, b3)) == pytest.approx(np.mean(ang <= r), abs=4e-3)
    assert AS.angle_quantile_deg(C3, 0.95, bias=b3) == pytest.approx(
        math.degrees(np.quantile(ang, 0.95)), rel=0.01)
    # the tabulated quantile (no bias) equals the exact one
    for _ in range(50):
        A = rng.normal(size=(2, 2)) * [1.0, rng.uniform(0, 1) ** 2]
        C = A @ A.T
        assert AS.angle_quantile_deg(C, 0.95) == pytest.approx(AS.angle_quantile_deg(C, 0.95, exact=True),
                                                              rel=1e-5)


# ----------------------------------------------------------------------------- designs

def test_make_design_geometry(rig):
    n0, c0 = rig.datum_plane[:3], datum_point(rig)
    for K, tilt, off in ((6, 8.0, 10.0), (7, 12.0, 4.0), (12, 3.0, 0.0)):
        P = D.make_design(K, tilt, off, rig)
        assert P.shape == (K, 4)
        np.testing.assert_allclose(np.linalg.norm(P[:, :3], axis=1), 1.0, atol=1e-12)
        tilted = P[: 2 * (K // 2)]
        np.testing.assert_allclose([angle_deg(n, n0) for n in tilted[:, :3]], tilt, atol=1e-9)
        np.testing.assert_allclose(tilted[:, 3] - tilted[:, :3] @ c0, np.tile([-off, off], K // 2),
                                   atol=1e-9)                          # offsets about the pivot
        if K % 2:
            np.testing.assert_allclose(P[-1], np.r_[n0, n0 @ c0], atol=1e-12)
        tangential = (tilted[::2, :3] - (tilted[::2, :3] @ n0)[:, None] * n0) @ tangent_basis(n0).T
        az = np.sort(np.degrees(np.arctan2(tangential[:, 1], tangential[:, 0])) % 360)
        np.testing.assert_allclose(np.diff(az), 360 / (K // 2), atol=1e-7)   # evenly spread


def test_feasibility_reports_readings_and_incidence(rig):
    P = D.make_design(8, 9.0, 12.0, rig)
    f = D.feasibility(rig, P, (5.0, 100.0), 40.0)
    L = readings(rig.origins, rig.directions, P)
    inc = max(angle_deg(-u, n) for n in P[:, :3] for u in rig.directions)
    assert f["min_reading_mm"] == pytest.approx(L.min()) and f["max_reading_mm"] == pytest.approx(L.max())
    assert f["max_incidence_deg"] == pytest.approx(inc)
    assert f["margin"] == pytest.approx(min(L.min() - 5.0, 100.0 - L.max(), 40.0 - inc))


# ----------------------------------------------------------------------------- metrics

def test_rank_and_condition_equal_calibrate_and_check_design(rig):
    """design_metrics' rank/condition at the truth equal calibrate()'s at the (noise-free)
    optimum; the degenerate family members are the ones check_design rejects."""
    P = D.make_design(8, 9.0, 10.0, rig)
    m = D.design_metrics(rig, P, 0.01)
    res = calibrate(P, readings(rig.origins, rig.directions, P), nominal_rig(), sigma=0.01)
    assert res.rank.tolist() == m.rank.tolist() == [5] * 4
    np.testing.assert_allclose(m.condition, res.condition, rtol=1e-6)
    np.testing.assert_allclose(np.sqrt(np.einsum("nii->ni", res.covariances)[:, :3]),
                               m.param_std[:, :3], rtol=1e-6)
    row = m.as_row()
    assert row["min rank"] == 5 and row["max condition"] == pytest.approx(res.condition.max(), rel=1e-6)
    for P, rank in ((D.make_design(6, 0.0, 10.0, rig), 2), (D.make_design(5, 10.0, 10.0, rig), 4),
                    (D.make_design(6, 10.0, 0.0, rig), 3)):
        d = I.diagnose(rig, P)
        svd = []
        for o, u in zip(rig.origins, rig.directions):          # independent: SVD of J
            J = reading_jacobian(o, u, P)
            sv = np.linalg.svd(J / np.linalg.norm(J, axis=0), compute_uv=False)
            svd.append(int(np.sum(sv > 1e-8 * sv[0])))
        assert not d["identifiable"] and d["ranks"].tolist() == svd == [rank] * 4
        assert d["rank_reported"] == rank
        m = D.design_metrics(rig, P, 0.01)
        assert m.rank.tolist() == svd and m.axis_error_deg == math.inf
    assert I.diagnose(rig, design_planes(rig))["identifiable"]


def test_normal_covariances_against_finite_differences(rig):
    """C_meas and C_cal from the library's gradients against central differences of the eigen
    fit's normal (readings and beam parameters perturbed one at a time)."""
    P = D.make_design(10, 9.0, 10.0, rig)
    sigma = 0.02
    cov, bases = I.parameter_crb(rig, P, sigma)[:2]
    surf = D.envelope(rig)[7]                         # a tilted, shifted surface
    Cm, Cc = D.normal_covariances(rig, cov, bases, sigma, surf)
    o, u = np.array(rig.origins), np.array(rig.directions)
    L = readings(o, u, surf[None])[0]

    def normal(o_, u_, L_):
        return fit_plane_eigen(o_ + L_[:, None] * u_, orient=o.mean(axis=0))[0]

    h = 1e-6
    JL = np.array([(normal(o, u, L + h * e) - normal(o, u, L - h * e)) / (2 * h) for e in np.eye(4)]).T
    np.testing.assert_allclose(Cm, sigma ** 2 * JL @ JL.T, rtol=1e-5, atol=1e-14)
    Cc_fd = np.zeros((3, 3))
    for i in range(4):
        cols = []
        for k in range(5):
            res = []
            for sgn in (1, -1):
                o2, u2 = o.copy(), u.copy()
                if k < 3:
                    o2[i, k] += sgn * h
                else:                                  # u(t) = (u + t e_k) / |...|
                    w = u[i] + sgn * h * bases[i][k - 3]
                    u2[i] = w / np.linalg.norm(w)
                res.append(normal(o2, u2, L))          # the calibrated values are off, the readings true
            cols.append((res[0] - res[1]) / (2 * h))
        Jp = np.array(cols).T
        Cc_fd += Jp @ cov[i] @ Jp.T
    np.testing.assert_allclose(Cc, Cc_fd, rtol=1e-4, atol=1e-14)


def test_normal_rms_equals_measure_normal_uncertainty(rig):
    P = design_planes(rig)
    sigma = 0.01
    m = D.design_metrics(rig, P, sigma)
    rig_cov = replace(rig.with_covariances(m.param_cov, m.bases), reading_sigma=sigma)
    surf = D.envelope(rig)[11]
    L = readings(rig.origins, rig.directions, surf[None])[0]
    mm = D.design_metrics(rig, P, sigma, surfaces=surf)
    assert mm.normal_rms_deg[0] == pytest.approx(measure_normal(rig_cov, L, check=False).uncertainty_deg,
                                                 rel=1e-9)


def test_crb_and_axis_error_match_a_seeded_drake_monte_carlo(rig):
    """The design's CRB (parameters) and predicted drilling-axis error against a seeded
    Monte Carlo of calibrate + measure_normal (loose tolerances for 150 trials)."""
    P = D.make_design(8, 9.0, 11.0, rig)
    S = D.envelope(rig, 5.0, 5.0, azimuths=2)
    sigma = 0.02
    m = D.design_metrics(rig, P, sigma, surfaces=S)
    out = ST.monte_carlo(rig, P, sigma, trials=150, seed=11, nominal=nominal_rig(), surfaces=S)
    assert out["failures"] == 0 and out["param_error"].shape == (150, 4, 5)
    ratio = np.sqrt(np.mean(out["param_error"] ** 2, axis=0)) / m.param_std
    assert np.all(np.abs(ratio - 1) < 0.3), ratio
    assert abs(np.mean(ratio) - 1) < 0.06
    rms = np.sqrt(np.mean(out["axis_error_deg"] ** 2, axis=0))
    np.testing.assert_allclose(rms, m.normal_rms_deg, rtol=0.15)
    np.testing.assert_allclose(np.quantile(out["axis_error_deg"], 0.95, axis=0), m.axis_deg, rtol=0.25)
    np.testing.assert_allclose(np.quantile(out["floor_error_deg"], 0.95, axis=0), m.floor_deg, rtol=0.25)
    np.testing.assert_allclose(out["reported_deg"].mean(axis=0), m.normal_rms_deg, rtol=0.05)


def test_axis_error_scaling_floor_and_max_sigma(rig):
    P = design_planes(rig)
    a1, a3 = D.axis_error_deg(rig, P, 0.01), D.axis_error_deg(rig, P, 0.03)
    assert a3 == pytest.approx(3 * a1, rel=1e-9)
    floor = D.axis_error_deg(rig, None, 0.01)
    assert floor < a1 < 1.2 * floor                     # a good design costs little over the floor
    s = D.max_sigma_for(rig, P, 0.5, surfaces=D.envelope(rig))
    assert D.design_metrics(rig, P, s, surfaces=D.envelope(rig)).axis_error_deg == pytest.approx(0.5, rel=1e-9)
    assert D.max_sigma_for(rig, None) > D.max_sigma_for(rig, P)


def test_nominal_bias_is_the_nominal_values_error(rig):
    nom = nominal_rig()
    surf = D.envelope(rig)[5]
    b = W.nominal_bias(rig, nom, surf)
    _, ang = normal_error_nominal(rig, nom, surf)
    assert math.degrees(np.linalg.norm(b)) == pytest.approx(ang, rel=1e-9)
    assert abs(b @ surf[:3]) < 1e-12
    # tiny noise: the error quantile is the bias itself; large noise: the bias hardly matters
    assert D.axis_error_deg(rig, None, 1e-6, bias=b, surface=surf) == pytest.approx(ang, rel=1e-3)
    big = D.axis_error_deg(rig, None, 1.0, surface=surf)
    assert D.axis_error_deg(rig, None, 1.0, bias=b, surface=surf) == pytest.approx(big, rel=0.01)


# ----------------------------------------------------------------------------- optimisation

def test_optimiser_beats_an_independent_brute_force_grid(rig):
    S = D.envelope(rig, 5.0, 5.0, azimuths=3)
    study = O.optimise_design(rig, 0.01, 0.5, n_poses=[6], surfaces=S, grid=5)
    c = study.choices[0]
    assert c.feasibility["margin"] >= -1e-6
    best = math.inf
    for t in np.linspace(0, 30, 31):
        for o in np.linspace(0, 25, 26):
            P = D.make_design(6, t, o, rig)
            if D.feasibility(rig, P)["margin"] >= 0:
                best = min(best, D.design_metrics(rig, P, 0.01, surfaces=S).axis_error_deg)
    assert c.axis_error_deg <= best * (1 + 1e-3)
    assert c.axis_error_deg == pytest.approx(
        D.design_metrics(rig, D.make_design(6, c.tilt_deg, c.offset_mm, rig), 0.01,
                         surfaces=S).axis_error_deg, rel=1e-12)


def test_recommendation_is_the_fewest_poses_meeting_the_target(rig):
    S = D.envelope(rig, 5.0, 5.0, azimuths=2)
    study = O.optimise_design(rig, 1.0, 0.5, n_poses=[6, 8, 12], surfaces=S, grid=4)
    errs = [c.axis_error_deg for c in study.choices]
    assert errs[0] > errs[-1] > study.floor_deg
    target = 0.5 * (errs[0] + errs[-1])
    s2 = O.optimise_design(rig, 1.0, target, n_poses=[6, 8, 12], surfaces=S, grid=4)
    expect = next(c.n_poses for c in s2.choices if c.axis_error_deg <= target)
    assert s2.recommended.n_poses == expect > 6
    assert O.optimise_design(rig, 1.0, 0.9 * study.floor_deg, n_poses=[6, 12], surfaces=S,
                             grid=3).recommended is None
    # linear in sigma: the recommendation for another noise
    c = study.recommend_for(0.5 / errs[0] * 0.999)
    assert c is not None and c.n_poses == 6
    assert study.recommend_for(0.5 / study.floor_deg * 1.001) is None


def test_progress_goes_to_stderr(rig, capsys):
    O.optimise_design(rig, 0.01, 0.5, n_poses=[6], surfaces=rig.datum_plane, grid=2, progress=True)
    cap = capsys.readouterr()
    assert "design (poses)" in cap.err and cap.out == ""
    O.optimise_design(rig, 0.01, 0.5, n_poses=[6], surfaces=rig.datum_plane, grid=2)
    assert capsys.readouterr().err == ""


# ----------------------------------------------------------------------------- helpers

def test_quantile_interval_covers_the_true_quantile():
    rng = np.random.default_rng(3)
    true_q = -math.log(0.05)                              # exponential(1): p95
    hits = sum(lo <= true_q <= hi for lo, hi in
               (AS.quantile_interval(rng.exponential(size=300), 0.95)[1:] for _ in range(400)))
    assert 0.91 <= hits / 400 <= 0.99


def test_installation_error_sweep_matches_example_verdict(rig):
    r = W.installation_error_sweep(rig, [0.1, 3.1015625869633126], [0.5], axes=72)
    assert r["shift_error_deg"][1] == pytest.approx(1.0, abs=1e-6)     # example.shift_for_angle
    assert 0.009 < r["tilt_error_deg"][0] < 0.0096


def test_policy_study_on_clean_and_contaminated_points():
    rows = {(r["outliers"], r["policy"]): r for r in
            W.policy_study(fractions=(0.0, 0.1, 0.3), n_points=60, trials=25, seed=4)}
    assert rows[0.0, "seed"]["failed"] > 0.5                # the printed loop erodes clean data
    assert rows[0.0, "seed"]["good points dropped"] > 0.8
    assert rows[0.0, "ksigma"]["failed"] == 0 and rows[0.0, "ksigma"]["median kept"] >= 59
    clean = rows[0.0, "none"]["median error (deg)"]
    assert rows[0.1, "none"]["median error (deg)"] > 10 * clean
    for frac, p in ((0.1, "ksigma"), (0.1, "ransac"), (0.3, "ransac")):
        assert rows[frac, p]["median error (deg)"] < 2 * clean
        assert rows[frac, p]["outliers kept"] < 0.05 and rows[frac, p]["failed"] == 0
