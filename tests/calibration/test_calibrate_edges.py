"""calibrate(): behaviours mutation testing found unchecked (issue 16), each against an
independent computation. Small and fast: the mutation run executes this file first, once per
mutant (the Drake programs here solve in tens of milliseconds)."""

import importlib
import math

import numpy as np
import pytest

from drillrivet.calibration import calibrate
from drillrivet.calibration.beams import tangent_basis
from drillrivet.calibration.calibrate import CalibrationOptions
from drillrivet.calibration.planes import fit_plane
from drillrivet.calibration.example import design_planes, nominal_rig, simulate, true_rig
from drillrivet.calibration.studies import design_points, noisy_points
from drillrivet.foundation.errors import (ConvergenceError, DesignNotIdentifiableError, MeasurementError,
                               PoorFitError)

calibrate_module = importlib.import_module("drillrivet.calibration.calibrate")

SIGMA, SIGMA_P = 0.01, 0.02
TO_USER = np.array([1, 1, 1, 180 / math.pi, 180 / math.pi])


def _readings(o, u, P):
    """Eq. 17-19 (corrected), written here: L_ki = (d_k - n_k . p_i) / (n_k . u_i)."""
    return (P[:, 3:4] - P[:, :3] @ o.T) / (P[:, :3] @ u.T)


# ---------------------------------------------------------------- options (no solve)

@pytest.mark.parametrize("what", ["sigma", "point_sigma"])
@pytest.mark.parametrize("value", [0, -0.01, math.nan, math.inf, True, 1j, "abc", 10 ** 400])
def test_a_noise_must_be_positive_finite_and_real(what, value):
    with pytest.raises(MeasurementError, match=f"{what} must be a positive noise in mm, got"):
        CalibrationOptions(**{what: value})


def test_noises_are_stored_as_floats_and_alpha_is_open():
    opt = CalibrationOptions(sigma=1, point_sigma=np.float32(0.5))
    assert type(opt.sigma) is float and opt.sigma == 1.0
    assert type(opt.point_sigma) is float and opt.point_sigma == 0.5
    assert CalibrationOptions().sigma is None and CalibrationOptions().point_sigma is None
    for alpha in (0.0, 1.0, -0.1, 1.5):
        with pytest.raises(MeasurementError, match="alpha must be in"):
            CalibrationOptions(alpha=alpha)
    assert CalibrationOptions(alpha=0.999).alpha == 0.999
    with pytest.raises(MeasurementError, match=r"unknown start 'x' \(known: closed-form, nominal\)"):
        CalibrationOptions(start="x")
    with pytest.raises(MeasurementError, match=r"unknown outliers 'x' \(known: none, seed, ksigma"):
        CalibrationOptions(outliers="x")
    with pytest.raises(MeasurementError, match=r"unknown solver 'x' \(known: snopt, ipopt\)"):
        CalibrationOptions(solver="x")


def test_options_are_frozen_and_keyword_only():
    import dataclasses

    with pytest.raises(TypeError):
        CalibrationOptions(0.01)
    opt = CalibrationOptions(sigma=0.01)
    with pytest.raises(dataclasses.FrozenInstanceError):
        opt.sigma = 0.02


# ---------------------------------------------------------------- the weight of the points

def test_next_log_weight_is_a_clipped_secant():
    """On x = log w with the gap g(x) = log f(w) - x: first x + g, then the secant through the
    last two gaps, which is exact for a linear gap, clipped to 3 |g|; a plain step when the
    two gaps are within 1e-12."""
    from drillrivet.calibration.calibrate import next_log_weight

    assert next_log_weight(0.7, -0.2, None) == pytest.approx(0.5, abs=1e-15)
    for a, b in ((0.5, 0.8), (-0.4, 0.5), (0.3, 2.0)):       # g = a - b x, root a / b
        x0, x1 = 0.0, a
        x2 = next_log_weight(x1, a - b * x1, (x0, a - b * x0))
        assert x2 == pytest.approx(a / b, rel=1e-12)
    for a in (0.5, -0.5):                                     # slope 0.1: a step of 10 g
        g1 = a - 0.1 * a
        assert next_log_weight(a, g1, (0.0, a)) == pytest.approx(a + 3 * g1, rel=1e-12)
    assert next_log_weight(1.0, 0.3, (0.5, 0.3 + 1e-13)) == 1.3
    assert next_log_weight(1.0, 1e-12, (0.0, 0.0)) == 1.0 + 1e-12


def test_start_weight_from_the_closed_form_and_the_plane_fits():
    """s0 = RMS reading residual at the start with N (K - 5) dof, sp0 = pooled plane-fit RMS
    with sum (M_k - 3) dof (both at least 1; by numpy here), w = s0 / sp0; given noises replace them;
    floors 1e-12 max(1, max L) and the clip [1e-6, 1e6]."""
    from drillrivet.calibration.calibrate import start_weight
    from drillrivet.calibration.planes import fit_plane
    from drillrivet.calibration.studies import perturbed_start

    truth = true_rig()
    P = design_planes(truth)
    X = design_points(truth, P, 5, seed=3)
    Y, _ = noisy_points(np.random.default_rng(8), X, P, SIGMA_P)
    fits = [fit_plane(y) for y in Y]
    L = simulate(truth, P, SIGMA, seed=8)
    o, u = perturbed_start(np.random.default_rng(8), truth.origins, truth.directions, 0.05, 0.05)
    K, N = L.shape
    r = L - _readings(o, u, P)
    s0 = math.sqrt(np.sum(r ** 2) / (N * (K - 5)))
    ss = [np.linalg.svd(y - y.mean(axis=0), compute_uv=False)[-1] ** 2 for y in Y]
    sp0 = math.sqrt(sum(ss) / sum(len(y) - 3 for y in Y))
    opt = CalibrationOptions
    assert start_weight(L, o, u, P, fits, opt()) == pytest.approx(s0 / sp0, rel=1e-9)
    assert start_weight(L, o, u, P, fits, opt(sigma=0.03)) == pytest.approx(0.03 / sp0, rel=1e-9)
    assert start_weight(L, o, u, P, fits, opt(point_sigma=0.04)) == pytest.approx(s0 / 0.04,
                                                                                 rel=1e-9)
    # exact readings at the truth: s0 is the floor, 1e-12 max L (here 57.6 mm)
    L0 = _readings(truth.origins, truth.directions, P)
    w = start_weight(L0, truth.origins, truth.directions, P, fits, opt(point_sigma=1e-8))
    assert w == pytest.approx(1e-12 * L0.max() / 1e-8, rel=1e-9)
    # readings below 1 mm: the floor is 1e-12 mm
    o1, u1 = np.zeros((1, 3)), np.array([[0, 0, 1.0]])
    P1 = np.array([[0, 0, -1.0, -z] for z in (0.3, 0.5, 0.6, 0.7, 0.8, 0.9)])
    L1 = _readings(o1, u1, P1)
    assert start_weight(L1, o1, u1, P1, fits, opt(point_sigma=1e-9)) == pytest.approx(1e-3)
    # one degree of freedom each: four points on one plane, five poses
    y = Y[0][:4]
    ss1 = np.linalg.svd(y - y.mean(axis=0), compute_uv=False)[-1] ** 2
    assert start_weight(L, o, u, P, [fit_plane(y)], opt(sigma=0.03)) == pytest.approx(
        0.03 / math.sqrt(ss1), rel=1e-9)
    r5 = L[:5] - _readings(o, u, P[:5])
    assert start_weight(L[:5], o, u, P[:5], fits, opt(point_sigma=0.04)) == pytest.approx(
        math.sqrt(np.sum(r5 ** 2) / 1) / 0.04, rel=1e-9)          # N (K - 5) = 0: 1 dof
    # the clip
    assert start_weight(L, o, u, P, fits, opt(point_sigma=1e-12)) == 1e6
    assert start_weight(L0, truth.origins, truth.directions, P, fits, opt()) == 1e-6


@pytest.fixture(scope="module")
def planes_case():
    truth = true_rig()
    P = design_planes(truth)
    return truth, P, simulate(truth, P, SIGMA, seed=4)


def test_options_object_keywords_and_pose_labels(planes_case):
    truth, P, L = planes_case
    with pytest.raises(MeasurementError, match="unknown option 'bogus' "):
        calibrate(P, L, nominal_rig(), zzz=1, bogus=2)
    with pytest.raises(MeasurementError, match="options: expected CalibrationOptions, got str"):
        calibrate(P, L, nominal_rig(), "snopt")
    with pytest.raises(MeasurementError, match="poses: expected 11 labels, got 2"):
        calibrate(P, L, nominal_rig(), poses=["a", "b"])
    with pytest.raises(TypeError):                        # poses and options by keyword only
        calibrate(P, L, nominal_rig(), None, [str(k) for k in range(11)])
    res = calibrate(P, L, nominal_rig(), CalibrationOptions(sigma=SIGMA), alpha=0.01,
                    poses=[f"P{k}" for k in range(11)])
    assert (res.sigma, res.sigma_source, res.fit.alpha) == (SIGMA, "given", 0.01)
    assert res.poses == tuple(f"P{k}" for k in range(11))
    assert calibrate(P, L, nominal_rig(), CalibrationOptions(sigma=SIGMA)).poses \
        == tuple(str(k) for k in range(11))


# ---------------------------------------------------------------- planes: numbers and outputs

def test_sigma_residuals_rms_and_std_against_numpy(planes_case):
    truth, P, L = planes_case
    res = calibrate(P, L, nominal_rig())
    K, N = L.shape
    r = L - _readings(res.origins, res.directions, P)
    np.testing.assert_allclose(res.residuals, r, atol=1e-12)
    # estimated, reported, not adopted: the nominal rig's reading_sigma stays (issue 23)
    assert res.sigma_estimate.value == pytest.approx(math.sqrt(np.sum(r ** 2) / (N * (K - 5))),
                                                     rel=1e-9)
    assert res.sigma_estimate.dof == N * (K - 5) and not res.sigma_estimate.adopted
    assert res.sigma == nominal_rig().reading_sigma and res.sigma_source.startswith("nominal")
    assert res.rms == pytest.approx(math.sqrt(np.mean(r ** 2)), rel=1e-12)
    np.testing.assert_allclose(res.std_mm_deg, np.sqrt(np.einsum("nii->ni", res.covariances))
                               * TO_USER, rtol=1e-14)
    assert res.std_mm_deg[0, 3] == pytest.approx(math.degrees(math.sqrt(res.covariances[0, 3, 3])))
    assert res.rank.tolist() == [5] * N and res.step.shape == (N, 5)
    assert np.abs(res.step).max() < 1e-7 and res.covariances.shape == (N, 5, 5)


def test_to_dict_and_to_rig_carry_the_result(planes_case):
    truth, P, L = planes_case
    nominal = nominal_rig()
    res = calibrate(P, L, nominal)
    d = res.to_dict()
    assert (d["solver"], d["status"], d["datum"], d["sigma_mm"], d["sigma_source"]) == \
        ("snopt", res.status, "planes", res.sigma, res.sigma_source)
    assert d["sigma_estimate"]["value_mm"] == res.sigma_estimate.value
    assert d["rms_mm"] == res.rms and d["point_sigma_mm"] is None
    f = d["fit"]
    assert (f["passed"], f["statistic"], f["threshold"], f["dof"], f["alpha"]) == \
        (res.fit.passed, res.fit.statistic, res.fit.threshold, res.fit.dof, 1e-3)
    kk, ii = np.unravel_index(np.argmax(np.abs(res.residuals)), res.residuals.shape)
    assert (f["worst_beam"], f["worst_pose"]) == (res.names[ii], str(kk))
    assert f["worst_residual_mm"] == res.residuals[kk, ii] and f["sigma_mm"] == 0.01
    assert [p["pose"] for p in d["planes"]] == [str(k) for k in range(11)]
    assert all(p["plane"] == P[k].tolist() and set(p) == {"pose", "plane"}
               for k, p in enumerate(d["planes"]))
    for i, b in enumerate(d["beams"]):
        assert b["name"] == truth.names[i] and b["origin"] == res.origins[i].tolist()
        assert b["direction"] == res.directions[i].tolist() and b["jacobian_rank"] == 5
        assert b["condition"] == res.condition[i]
        assert b["residuals_mm"] == res.residuals[:, i].tolist()
        assert b["std_origin_mm"] == res.std_mm_deg[i, :3].tolist()
        assert b["std_tilt_deg"] == res.std_mm_deg[i, 3:].tolist()
    rig = res.to_rig("cal")
    info = rig.notes["calibration"]
    assert info == {"solver": "snopt", "planes": 11, "rms_mm": res.rms,
                    "sigma_source": res.sigma_source, "datum": "planes",
                    "sigma_estimate_mm": res.sigma_estimate.value,
                    "sigma_estimate_dof": res.sigma_estimate.dof,
                    "sigma_estimate_interval_mm": list(res.sigma_estimate.interval),
                    "sigma_estimate_adopted": False,
                    "fit_statistic": res.fit.statistic, "fit_dof": res.fit.dof,
                    "fit_threshold": res.fit.threshold, "fit_passed": True}
    assert rig.name == "cal" and rig.reading_sigma == res.sigma
    np.testing.assert_array_equal(rig.datum_plane, nominal.datum_plane)
    assert rig.mounting == nominal.mounting
    np.testing.assert_array_equal(rig.covariances, res.covariances)
    np.testing.assert_array_equal(np.array([b.basis for b in rig.beams]), res.bases)
    # from bare arrays: no datum plane, no mounting, no fit to report (no noise known)
    # the result is frozen; its repr is a one-line summary in mm (issue 23), no arrays
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        res.sigma = 1.0
    text = repr(res)
    assert text.startswith("CalibrationResult(4 beams, 11 poses, RMS residual") and "\n" not in text
    assert "origins=" not in text and "covariances=" not in text and "array(" not in text
    for hidden in ("planes", "jacobians", "fit", "poses", "plane_std", "inliers",
                   "datum_plane", "mounting"):
        assert f" {hidden}=" not in text and f"({hidden}=" not in text, hidden
    bare = calibrate(P, L, (truth.origins, truth.directions))
    assert bare.fit.passed is None
    rig = bare.to_rig()
    assert rig.datum_plane is None and rig.mounting is None
    assert "fit_passed" not in rig.notes["calibration"] and rig.name == "calibrated"


def test_five_poses_leave_no_sigma_and_no_covariance(planes_case):
    truth, P, L = planes_case
    L5 = simulate(truth, P[[0, 3, 5, 7, 9]])
    res = calibrate(P[[0, 3, 5, 7, 9]], L5, nominal_rig())
    assert res.sigma is None and res.covariances is None and res.std_mm_deg is None
    assert res.sigma_source.startswith("unknown")
    assert "std_origin_mm" not in res.to_dict()["beams"][0]
    rig = res.to_rig()
    assert rig.covariances is None and rig.reading_sigma is None


def test_one_beam_on_six_poses_has_one_dof_for_sigma():
    """N (K - 5) = 1: sigma is the residual itself (1 dof), and there are covariances."""
    from drillrivet.calibration.studies import perturbed_start

    truth = true_rig()
    P = design_planes(truth)[[0, 2, 3, 6, 7, 10]]
    o, u = truth.origins[:1], truth.directions[:1]
    L = simulate(truth, P, SIGMA, seed=1)[:, :1]
    o0, u0 = perturbed_start(np.random.default_rng(1), o, u, 1.0, 1.0)
    res = calibrate(P, L, (o0, u0))
    r = L - _readings(res.origins, res.directions, P)
    assert res.sigma_source == "residuals" and res.covariances.shape == (1, 5, 5)
    assert res.sigma == pytest.approx(math.sqrt(np.sum(r ** 2) / 1), rel=1e-6)


def test_without_the_design_check_the_rank_at_the_optimum_is_checked(planes_case):
    truth, P, _ = planes_case
    P4 = P[[0, 3, 5, 7]]
    with pytest.raises(DesignNotIdentifiableError, match="fewer than 5"):
        calibrate(P4, simulate(truth, P4), nominal_rig())
    with pytest.raises(DesignNotIdentifiableError, match="at the optimum") as e:
        calibrate(P4, simulate(truth, P4), nominal_rig(), check=False)
    assert e.value.rank == 4 and e.value.beam == "LR1"


def test_a_poor_fit_raises_unless_accepted(planes_case):
    truth, P, L = planes_case
    bad = L.copy()
    bad[3, 2] += 0.2                                      # 20 sigma on one reading
    with pytest.raises(PoorFitError, match="calibration rejected") as e:
        calibrate(P, bad, nominal_rig(), sigma=SIGMA)
    assert (e.value.beam, e.value.pose) == ("LR3", "3")
    res = calibrate(P, bad, nominal_rig(), sigma=SIGMA, accept_poor_fit=True)
    assert res.fit.passed is False and res.fit.statistic > res.fit.threshold


# ---------------------------------------------------------------- fault injection: solver

def _shifted_solve(monkeypatch, fn):
    real = calibrate_module.solve

    def solve(pb, solver):
        o, u, P, status, t, ev = real(pb, solver)
        return (*fn(o.copy(), u.copy(), P.copy()), status, t, ev)

    monkeypatch.setattr(calibrate_module, "solve", solve)


@pytest.mark.parametrize("factor, short", [(4.0, True), (0.25, False)])
def test_a_solution_short_of_the_optimum_is_refused(planes_case, monkeypatch, factor, short):
    """The solver's answer moved (fault injection) by ``factor`` times the step tolerance,
    1e-3 standard deviations of the parameter (the origin's x of LR3; a tilt of LR2): 4 times
    is refused naming the beam, a quarter is accepted."""
    truth, P, L = planes_case
    ref = calibrate(P, L, nominal_rig(), sigma=SIGMA)
    sx = math.sqrt(ref.covariances[2, 0, 0])
    st = math.sqrt(ref.covariances[1, 3, 3])

    def move_x(o, u, Q):
        o[2, 0] += factor * 1e-3 * sx
        return o, u, Q

    def tilt(o, u, Q):
        v = u[1] + factor * 1e-3 * st * ref.bases[1, 0]
        u[1] = v / np.linalg.norm(v)
        return o, u, Q

    for fn, beam in ((move_x, "LR3"), (tilt, "LR2")):
        with monkeypatch.context() as m:
            _shifted_solve(m, fn)
            if short:
                with pytest.raises(ConvergenceError,
                                   match=f"snopt stopped short of the optimum for beam '{beam}': "
                                         "status kSolutionFound"):
                    calibrate(P, L, nominal_rig(), sigma=SIGMA)
            else:
                calibrate(P, L, nominal_rig(), sigma=SIGMA)


def test_the_step_tolerance_floors_are_absolute(planes_case, monkeypatch):
    """Noise-free readings: the standard deviations vanish and the floors decide, 1e-7 mm and
    1e-9 rad: a 1e-5 mm shift or a 1e-7 rad tilt is refused."""
    truth, P, _ = planes_case
    L = simulate(truth, P)

    def move(o, u, Q):
        o[0, 1] += 1e-5
        return o, u, Q

    def tilt(o, u, Q):
        v = u[3] + 1e-7 * tangent_basis(u[3])[0]
        u[3] = v / np.linalg.norm(v)
        return o, u, Q

    for fn, beam in ((move, "LR1"), (tilt, "LR4")):
        with monkeypatch.context() as m:
            _shifted_solve(m, fn)
            with pytest.raises(ConvergenceError, match=f"for beam '{beam}'"):
                calibrate(P, L, nominal_rig())


def test_the_closed_form_start_is_the_default(planes_case):
    """Noise-free readings from 30 mm / 30 deg off: the closed-form start is exact, so the
    result is the truth to rounding; the solver alone (start="nominal") gets within its
    tolerance (1e-10 mm here)."""
    from drillrivet.calibration.studies import perturbed_start

    truth, P, _ = planes_case
    L = simulate(truth, P)
    o0, u0 = perturbed_start(np.random.default_rng(0), truth.origins, truth.directions, 30, 30)
    assert np.abs(calibrate(P, L, (o0, u0)).origins - truth.origins).max() < 1e-11
    err = np.abs(calibrate(P, L, (o0, u0), start="nominal").origins - truth.origins).max()
    assert 1e-11 < err < 1e-8


def test_beams_parallel_to_a_plane_are_refused(planes_case, monkeypatch):
    truth, P, L = planes_case

    def turn(o, u, Q):
        v = np.cross(Q[2, :3], [1.0, 0, 0])
        u[0] = v / np.linalg.norm(v)
        return o, u, Q

    _shifted_solve(monkeypatch, turn)
    with pytest.raises(ConvergenceError, match="parallel to a datum plane"):
        calibrate(P, L, nominal_rig())


# ---------------------------------------------------------------- points: the joint program

def _joint_jacobian(o, u, P, X, sigma, sigma_p):
    """Whitened Jacobian of the plain residuals by central differences, in the test's own
    parameters (beam: origin and (u + E^T t)/|.|; plane: (n + F^T s)/|.| and d, so that
    dn = F^T ds)."""
    N, K = len(o), len(P)
    E = tangent_basis(u).reshape(N, 2, 3)
    F = tangent_basis(P[:, :3]).reshape(K, 2, 3)
    Xs, idx = np.concatenate(X), np.repeat(np.arange(K), [len(x) for x in X])

    def r(th):
        xb, y = th[:5 * N].reshape(N, 5), th[5 * N:].reshape(K, 3)
        m = P[:, :3] + np.einsum("kt,ktj->kj", y[:, :2], F)
        n, d = m / np.linalg.norm(m, axis=1, keepdims=True), P[:, 3] + y[:, 2]
        w = u + np.einsum("nt,ntj->nj", xb[:, 3:], E)
        w = w / np.linalg.norm(w, axis=1, keepdims=True)
        ell = (d[:, None] - n @ (o + xb[:, :3]).T) / (n @ w.T)
        return np.r_[-ell.ravel() / sigma, (np.einsum("ij,ij->i", Xs, n[idx]) - d[idx]) / sigma_p]

    h = 1e-6
    th = np.zeros(5 * N + 3 * K)
    return np.array([(r(th + h * e) - r(th - h * e)) / (2 * h) for e in np.eye(len(th))]).T, F


@pytest.fixture(scope="module")
def points_case():
    truth = true_rig()
    P = design_planes(truth)
    X = design_points(truth, P, 4, seed=5)
    return truth, P, X


def test_joint_covariances_and_plane_std_equal_the_crb(points_case):
    """Exact points, noise-free readings, both noises given: the optimum is the truth and the
    reported covariances (beams) and plane standard deviations are the CRB there."""
    truth, P, X = points_case
    L = simulate(truth, P)
    poses = [f"P{k + 1}" for k in range(len(P))]
    res = calibrate(X, L, nominal_rig(), sigma=SIGMA, point_sigma=SIGMA_P, poses=poses)
    J, F = _joint_jacobian(truth.origins, truth.directions, P, X, SIGMA, SIGMA_P)
    C = np.linalg.inv(J.T @ J)
    N, K = 4, len(P)
    want = np.array([C[5 * i:5 * i + 5, 5 * i:5 * i + 5] for i in range(N)])
    np.testing.assert_allclose(res.covariances, want, rtol=1e-5, atol=1e-14)
    std = np.zeros((K, 4))
    for k in range(K):
        c = C[5 * N + 3 * k:5 * N + 3 * k + 3, 5 * N + 3 * k:5 * N + 3 * k + 3]
        std[k, :3] = np.sqrt(np.diag(F[k].T @ c[:2, :2] @ F[k]))   # dn = F^T s
        std[k, 3] = math.sqrt(c[2, 2])
    np.testing.assert_allclose(res.plane_std, std, rtol=1e-5)
    assert res.point_sigma == SIGMA_P and res.sigma == SIGMA
    np.testing.assert_allclose(res.planes, P, atol=1e-9)
    # both noises known: the test covers all rows, dof = residuals - parameters
    R = K * N + sum(len(x) for x in X)
    assert res.fit.dof == pytest.approx(R - (5 * N + 3 * K), rel=1e-9)
    d = res.to_dict()
    assert d["datum"] == "points" and d["point_sigma_mm"] == SIGMA_P
    assert [p["plane_std"] for p in d["planes"]] == res.plane_std.tolist()
    assert all(p["points_used"] == 4 and p["points_rejected"] == 0 for p in d["planes"])
    assert res.to_rig().notes["calibration"]["datum"] == "points"
    # the solver alone from the nominal values: the same optimum and covariances
    nom = calibrate(X, L, nominal_rig(), sigma=SIGMA, point_sigma=SIGMA_P, start="nominal")
    np.testing.assert_allclose(nom.covariances, res.covariances, rtol=1e-6)


def test_stopped_short_names_the_plane_of_a_pose(points_case, monkeypatch):
    """A plane's offset (pose P4) or the first pose's normal moved: the error names the pose."""
    truth, P, X = points_case

    def move(o, u, Q):
        Q[3, 3] += 1e-3
        return o, u, Q

    def tilt(o, u, Q):
        v = Q[0, :3] + 1e-4 * tangent_basis(Q[0, :3])[0]
        Q[0, :3] = v / np.linalg.norm(v)
        return o, u, Q

    for fn, pose in ((move, "P4"), (tilt, "P1")):
        with monkeypatch.context() as m:
            _shifted_solve(m, fn)
            with pytest.raises(ConvergenceError,
                               match=f"stopped short of the optimum for plane of pose {pose}:"):
                calibrate(X, simulate(truth, P), nominal_rig(), sigma=SIGMA, point_sigma=SIGMA_P,
                          poses=[f"P{k + 1}" for k in range(len(P))])


@pytest.mark.parametrize("given", [{}, {"sigma": SIGMA}, {"point_sigma": SIGMA_P}])
def test_estimated_noises_are_the_variance_components(points_case, given):
    """Noisy points and readings with a noise estimated: at the result, each estimated noise
    is its group's residual sum of squares over its share of the degrees of freedom (the
    trace of I - H over its rows, from the oracle Jacobian) to the loop's 1 %; the pooled
    sigma is the whitened residual over R - P dof."""
    truth, P, X = points_case
    Y, _ = noisy_points(np.random.default_rng(4), X, P, SIGMA_P)
    L = simulate(truth, P, SIGMA, seed=4)
    res = calibrate(Y, L, nominal_rig(), **given)
    K, N = L.shape
    rl = L - _readings(res.origins, res.directions, res.planes)
    rp = np.concatenate([x @ q[:3] - q[3] for x, q in zip(Y, res.planes)])
    # an estimated reading noise is reported (sigma_estimate), the nominal one kept (issue 23)
    s = res.sigma if "sigma" in given else res.sigma_estimate.value
    sp = res.point_sigma
    R, npar = K * N + len(rp), 5 * N + 3 * K
    if not given:                                         # sigma_p = sigma / w: both pooled
        assert s == pytest.approx(math.sqrt((rl.ravel() @ rl.ravel() + (s / sp) ** 2 * rp @ rp)
                                            / (R - npar)), rel=1e-6)
    J, _ = _joint_jacobian(res.origins, res.directions, res.planes, Y, s, sp)
    h = np.einsum("ij,jk,ik->i", J, np.linalg.inv(J.T @ J), J)
    s_l = math.sqrt(rl.ravel() @ rl.ravel() / np.sum(1 - h[:K * N]))
    s_p = math.sqrt(rp @ rp / np.sum(1 - h[K * N:]))
    if "sigma" in given:                                 # the loop stops within 1 %
        assert s == SIGMA and sp == pytest.approx(s_p, rel=0.0101)
    elif "point_sigma" in given:                         # w = s_l / sigma_p, sigma pooled
        w = s_l / SIGMA_P
        assert sp == SIGMA_P and s == pytest.approx(
            math.sqrt((rl.ravel() @ rl.ravel() + w ** 2 * rp @ rp) / (R - npar)), rel=0.02)
    else:
        assert s / sp == pytest.approx(s_l / s_p, rel=0.0101)
    assert res.sigma_source == ("given" if "sigma" in given else
                                "nominal (the rig's reading_sigma; estimate not adopted)")


def test_outlier_policy_reaches_the_plane_fits(points_case):
    truth, P, X = points_case
    X = design_points(truth, P, 8, seed=6)
    Y, bad = noisy_points(np.random.default_rng(2), X, P, SIGMA_P, 0.125, outlier_mm=(2.0, 3.0))
    L = simulate(truth, P, SIGMA, seed=2)
    res = calibrate(Y, L, nominal_rig(), sigma=SIGMA, point_sigma=SIGMA_P, outliers="ransac")
    assert all(not (m & b).any() for m, b in zip(res.inliers, bad))       # outliers rejected
    assert [m.tolist() for m in res.inliers] == [fit_plane(y, "ransac").inliers.tolist() for y in Y]
    d = res.to_dict()
    assert [(p["points_used"], p["points_rejected"]) for p in d["planes"]] == \
        [(int(m.sum()), int((~m).sum())) for m in res.inliers]
