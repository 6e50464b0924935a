"""Beam model, identifiability, self-calibration in Drake, scipy cross-check, Monte Carlo vs CRB.

The joint calibration from datum-plane points and the goodness-of-fit gate are in
``tests/calibration/test_calibration_points.py``."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from drillrivet.calibration import calibrate, check_design
from drillrivet.calibration.beams import (intersect, length, reading_jacobian, readings,
                                          seed_reading, surface_points, tangent_basis)
from drillrivet.calibration.example import design_planes, nominal_rig, simulate, true_rig
from drillrivet.calibration.studies import perturbed_start
from drillrivet.foundation.errors import (DesignNotIdentifiableError, MeasurementError,
                               NotIdentifiableError)
from drillrivet.models.rig import load_rig


def _angle(a, b):
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b)))


def _random_beam(rng):
    p = rng.uniform(-100, 100, 3)
    u = rng.normal(size=3)
    return p, u / np.linalg.norm(u)


def _planes_for(rng, p, u, K, max_tilt_deg=30.0, L_range=(20.0, 60.0)):
    """K planes in front of the beam: normal within max_tilt of -u, reading in L_range."""
    out = []
    for _ in range(K):
        ax = np.cross(u, rng.normal(size=3))
        ax /= np.linalg.norm(ax)
        n = Rotation.from_rotvec(math.radians(rng.uniform(5, max_tilt_deg)) * ax).apply(-u)
        q = p + rng.uniform(*L_range) * u
        out.append(np.r_[n, n @ q])
    return np.array(out)


def _perturb(rng, o, u, mm=3.0, deg=5.0):
    return perturbed_start(rng, o, u, mm, deg)


def seed_jacobian(origin, mnq, planes) -> np.ndarray:
    """Oracle: Jacobian (K, 6) of seed 001's readings (Eq. 18-19 as printed, un-normalised
    ``(m, n, q)``) w.r.t. ``(x, y, z, m, n, q)`` by Drake forward-mode autodiff; for K = 6 the
    coefficient matrix of the Newton system of Eq. (21)."""
    from pydrake.forwarddiff import jacobian

    P = np.asarray(planes, float)

    def f(x):
        p, m = x[:3], x[3:]
        t = (P[:, 3] - P[:, :3] @ p) / (P[:, :3] @ m)
        q = t[:, None] * m[None, :]                            # Q - P, Eq. (18)
        return np.array([(q[k] @ q[k]) ** 0.5 for k in range(len(P))])   # Eq. (19)

    return jacobian(f, np.r_[np.asarray(origin, float), np.asarray(mnq, float)])


def beam_jacobian_autodiff(origin, direction, planes, basis=None) -> np.ndarray:
    """Oracle: the (K, 5) reading Jacobian by Drake autodiff of the plain formula."""
    from pydrake.forwarddiff import jacobian

    P = np.asarray(planes, float)
    u = np.asarray(direction, float)
    E = tangent_basis(u) if basis is None else np.asarray(basis, float)

    def f(x):
        p, t = x[:3], x[3:]
        w = u + E.T @ t
        w = w / (w @ w) ** 0.5
        return (P[:, 3] - P[:, :3] @ p) / (P[:, :3] @ w)

    return jacobian(f, np.r_[np.asarray(origin, float), 0.0, 0.0])


def _angles_between(A, B):
    return [_angle(a, b) for a, b in zip(A, B)]


# ---------------------------------------------------------------- beam model (Eq. 17-19)

@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), scale=st.floats(0.01, 100.0))
def test_reading_is_the_ray_plane_distance(seed, scale):
    rng = np.random.default_rng(seed)
    p, u = _random_beam(rng)
    plane = _planes_for(rng, p, u, 1)[0]
    L = readings(p[None], u[None], plane[None])[0, 0]
    Q = intersect(p, u, plane)                           # Eq. (18), all three coordinates
    assert abs(plane[:3] @ Q - plane[3]) < 1e-9           # Q is on the plane
    assert length(p, Q) == pytest.approx(L, rel=1e-12)   # Eq. (19)
    np.testing.assert_allclose(surface_points(p[None], u[None], [L])[0], Q, atol=1e-9)
    # the seed's un-normalised form gives the same reading for any scale of (m, n, q)
    assert seed_reading(p, scale * u, plane) == pytest.approx(L, rel=1e-12)


def test_parallel_beam_and_plane_behind_are_errors():
    p, u = np.zeros(3), np.array([0, 0, -1.0])
    with pytest.raises(MeasurementError, match="parallel"):
        readings(p[None], u[None], [[1.0, 0, 0, 5]])
    with pytest.raises(MeasurementError, match="behind"):
        readings(p[None], u[None], [[0, 0, 1.0, 5]])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_analytic_jacobian_equals_drake_autodiff(seed):
    rng = np.random.default_rng(seed)
    p, u = _random_beam(rng)
    P = _planes_for(rng, p, u, 7)
    J = reading_jacobian(p, u, P)
    Jad = beam_jacobian_autodiff(p, u, P)
    np.testing.assert_allclose(J, Jad, rtol=1e-10, atol=1e-10)


# ---------------------------------------------------------------- identifiability

@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), scale=st.floats(0.2, 5.0))
def test_seed_newton_system_is_singular_for_every_plane_set(seed, scale):
    """Eq. (20-21): the 6x6 matrix of dL/d(x, y, z, m, n, q) on 6 planes (Drake autodiff of the
    printed Eq. 18-19) annihilates (0, 0, 0, m, n, q); the 5-parameter Jacobian has rank 5."""
    rng = np.random.default_rng(seed)
    p, u = _random_beam(rng)
    P = _planes_for(rng, p, u, 6)
    m = scale * u
    A = seed_jacobian(p, m, P)
    assert A.shape == (6, 6)
    assert np.linalg.norm(A @ np.r_[0, 0, 0, m]) < 1e-12 * np.linalg.norm(A) * np.linalg.norm(m)
    s = np.linalg.svd(A, compute_uv=False)
    assert s[-1] < 1e-12 * s[0]                          # singular: no Newton step exists
    assert s[-2] > 1e-6 * s[0]                            # ... and only that one direction
    J5 = reading_jacobian(p, u, P)
    assert np.linalg.matrix_rank(J5, tol=1e-8 * np.linalg.norm(J5, 2)) == 5


def test_scaling_the_seed_direction_leaves_readings_unchanged():
    rig = load_rig()
    P = design_planes()
    for i in range(4):
        for s in (0.5, 1.0, 3.0):
            L = [seed_reading(rig.origins[i], s * rig.directions[i], pl) for pl in P]
            np.testing.assert_allclose(L, readings(rig.origins, rig.directions, P)[:, i],
                                       rtol=1e-13)


def test_origin_along_the_beam_is_lost_only_with_re_zeroed_readings():
    """With an unknown zero offset c per beam, (p + s u, c + s) reproduces every reading:
    the Jacobian on (p, tilts, c) has rank 5 of 6 and null vector (u, 0, 0, 1)."""
    rig = load_rig()
    P = design_planes()
    p, u = rig.origins[0], rig.directions[0]
    J = reading_jacobian(p, u, P)
    assert np.linalg.matrix_rank(J) == 5
    Jc = np.c_[J, np.ones(len(P))]                       # L_measured = L + c
    assert np.linalg.matrix_rank(Jc) == 5
    assert np.linalg.norm(Jc @ np.r_[u, 0, 0, 1]) < 1e-12
    # moving the origin along the beam changes every absolute reading by the same -s
    L0 = readings(p[None], u[None], P)[:, 0]
    L1 = readings((p + 0.7 * u)[None], u[None], P)[:, 0]
    np.testing.assert_allclose(L1, L0 - 0.7, atol=1e-12)


def _beam_design(kind):
    rig = true_rig()
    o, u = np.array(rig.origins), np.array(rig.directions)
    n0 = np.array(rig.datum_plane[:3])
    if kind == "four":
        P = design_planes()[[0, 3, 5, 7]]
    elif kind == "translations":
        P = np.array([np.r_[n0, off] for off in (-10, -5, 0, 5, 10, 15)])
    elif kind == "coplanar_normals":
        v = tangent_basis(n0)[0]                         # every normal orthogonal to v
        w = np.cross(v, n0)
        P = np.array([np.r_[math.cos(a) * n0 + math.sin(a) * w, off]
                      for a, off in zip(np.radians([-20, -10, 0, 10, 20, 15, -15]),
                                        (-8, 0, 8, 3, -3, 6, -6))])
    elif kind == "through_point":
        c = o[1] + 34.0 * u[1]                            # a point of beam LR2
        P = []
        for k in range(9):
            ax = tangent_basis(n0)[0] * math.cos(k) + tangent_basis(n0)[1] * math.sin(k)
            n = Rotation.from_rotvec(math.radians(4 + k) * ax).apply(n0)
            P.append(np.r_[n, n @ c])
        P = np.array(P)
    return P, readings(o, u, P), rig


@pytest.mark.parametrize("kind, lacks, rank, beam", [
    ("four", "fewer than 5 datum-plane poses (4 given", 4, None),
    ("translations", "pure translations of one plane", 2, None),
    ("coplanar_normals", "normals do not span 3-D", 4, None),
    ("through_point", "pass through one point", 3, "LR2"),
])
def test_degenerate_designs_raise_naming_what_is_missing_and_the_rank(kind, lacks, rank, beam):
    P, L, rig = _beam_design(kind)
    nominal = nominal_rig()
    with pytest.raises(DesignNotIdentifiableError) as e:
        calibrate(P, L, nominal)
    err = e.value
    assert isinstance(err, NotIdentifiableError)
    assert lacks in str(err)
    assert err.rank == rank and f"Jacobian rank {rank} of 5" in str(err)
    assert err.beam == beam
    # the rank named is the true one: the Jacobian at the truth (independent SVD rank)
    i = 1 if beam else 0
    J = reading_jacobian(rig.origins[i], rig.directions[i], P)
    assert np.linalg.matrix_rank(J, tol=1e-9 * np.linalg.norm(J, 2)) == rank


def test_five_planes_suffice_and_the_seed_design_is_identifiable():
    """The seed asks for 6 planes; 5 generic ones determine a beam (no residual left, so no
    covariance without a known sigma)."""
    rng = np.random.default_rng(11)
    p, u = _random_beam(rng)
    P = _planes_for(rng, p, u, 5)
    L = readings(p[None], u[None], P)
    o0, u0 = _perturb(rng, p[None], u[None], 2.0, 3.0)
    res = calibrate(P, L, (o0, u0))
    assert np.abs(res.origins[0] - p).max() < 1e-6
    assert _angle(res.directions[0], u) < 1e-8
    assert res.covariances is None and "K = 5" in res.sigma_source
    assert calibrate(P, L, (o0, u0), sigma=0.01).covariances.shape == (1, 5, 5)
    check_design(design_planes(), simulate(true_rig(), design_planes()), nominal_rig())


# ---------------------------------------------------------------- recovery and optimum

@pytest.mark.parametrize("solver", ["snopt", "ipopt"])
def test_noise_free_recovery_from_3mm_5deg_off(solver):
    """The solver itself starts 3 mm / 5 deg off (start="nominal": no closed-form start) and
    reaches the truth."""
    rng = np.random.default_rng(42)
    truth = true_rig()
    P = design_planes()
    L = simulate(truth, P)
    for _ in range(3 if solver == "snopt" else 1):
        o0, u0 = _perturb(rng, np.array(truth.origins), np.array(truth.directions))
        np.testing.assert_allclose(np.linalg.norm(o0 - truth.origins, axis=1), 3.0, rtol=1e-12)
        np.testing.assert_allclose(np.degrees(_angles_between(u0, truth.directions)), 5.0,
                                   rtol=1e-9)
        res = calibrate(P, L, (o0, u0), start="nominal", solver=solver)
        assert np.abs(res.origins - truth.origins).max() < 1e-6
        assert max(_angles_between(res.directions, truth.directions)) < 1e-8
        np.testing.assert_allclose(np.linalg.norm(res.directions, axis=1), 1.0, atol=1e-15)
        assert res.rank.tolist() == [5, 5, 5, 5]
        assert np.abs(res.residuals).max() < 1e-8


def test_noise_free_recovery_on_a_random_five_beam_rig():
    rng = np.random.default_rng(7)
    axis = np.array([0.1, -0.2, -1.0]) / np.linalg.norm([0.1, -0.2, -1.0])
    E = tangent_basis(axis)
    o = rng.uniform(-40, 40, (5, 2)) @ E + rng.uniform(-5, 5, (5, 1)) * axis
    u = axis + rng.normal(0, 0.05, (5, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    P = _planes_for(rng, np.zeros(3), axis, 10, 20.0, (40.0, 70.0))
    L = readings(o, u, P)
    o0, u0 = _perturb(rng, o, u)
    res = calibrate(P, L, (o0, u0))
    assert np.abs(res.origins - o).max() < 1e-6
    assert max(_angle(a, b) for a, b in zip(res.directions, u)) < 1e-8


def _scipy_optimum(P, L, o0, u0):
    """Independent reference: scipy least_squares (TRF, finite differences) on a rotation-vector
    chart of each direction."""
    O, U = [], []
    for i in range(len(o0)):
        E = tangent_basis(u0[i])

        def unit(x, i=i, E=E):
            return Rotation.from_rotvec(E.T @ x[3:]).apply(u0[i])

        def fun(x, i=i):
            u = unit(x)
            return (P[:, 3] - P[:, :3] @ x[:3]) / (P[:, :3] @ u) - L[:, i]

        sol = least_squares(fun, np.r_[o0[i], 0, 0], method="trf", jac="3-point",
                            x_scale=[1, 1, 1, 0.01, 0.01], xtol=1e-15, ftol=1e-15, gtol=1e-15,
                            max_nfev=20000)
        O.append(sol.x[:3])
        U.append(unit(sol.x))
    return np.array(O), np.array(U)


def test_drake_optimum_equals_scipy_on_noisy_data():
    truth, nominal = true_rig(), nominal_rig()
    P = design_planes()
    L = simulate(truth, P, noise=0.01, seed=5)
    res = calibrate(P, L, nominal)
    O, U = _scipy_optimum(P, L, np.array(nominal.origins), np.array(nominal.directions))
    assert np.abs(res.origins - O).max() < 1e-6
    assert max(_angle(a, b) for a, b in zip(res.directions, U)) < 1e-8
    # and the noisy optimum is not the truth (the test has teeth)
    assert np.abs(res.origins - truth.origins).max() > 1e-3


def test_ipopt_reaches_the_same_optimum():
    truth, nominal = true_rig(), nominal_rig()
    P = design_planes()
    L = simulate(truth, P)
    a = calibrate(P, L, nominal, solver="ipopt")
    assert a.solver == "ipopt"
    assert np.abs(a.origins - truth.origins).max() < 1e-6


def test_covariance_is_sigma2_inverse_normal_matrix_at_the_optimum():
    truth, nominal = true_rig(), nominal_rig()
    P = design_planes()
    L = simulate(truth, P, noise=0.01, seed=9)
    res = calibrate(P, L, nominal)
    K, N = L.shape
    model = readings(res.origins, res.directions, P)
    sigma = math.sqrt(np.sum((L - model) ** 2) / (N * (K - 5)))
    assert res.sigma_estimate.value == pytest.approx(sigma, rel=1e-9)
    assert res.sigma == nominal.reading_sigma            # the estimate is not adopted (issue 23)
    adopted = calibrate(P, L, nominal, adopt_estimated_sigma=True)
    assert adopted.sigma == pytest.approx(sigma, rel=1e-9)
    for i in range(N):
        J = beam_jacobian_autodiff(res.origins[i], res.directions[i], P, res.bases[i])
        np.testing.assert_allclose(adopted.covariances[i], sigma ** 2 * np.linalg.inv(J.T @ J),
                                   rtol=1e-8)
        np.testing.assert_allclose(res.covariances[i], res.sigma ** 2 * np.linalg.inv(J.T @ J),
                                   rtol=1e-8)
        assert res.condition[i] == pytest.approx(np.linalg.cond(J), rel=1e-8)
    # bases are orthonormal and orthogonal to the directions
    G = np.einsum("nij,nkj->nik", res.bases, res.bases)
    np.testing.assert_allclose(G, np.tile(np.eye(2), (N, 1, 1)), atol=1e-14)
    assert np.abs(np.einsum("nij,nj->ni", res.bases, res.directions)).max() < 1e-14


def test_to_rig_round_trips_through_yaml(tmp_path):
    truth, nominal = true_rig(), nominal_rig()
    P = design_planes()
    res = calibrate(P, simulate(truth, P, noise=0.01, seed=3), nominal)
    rig = res.to_rig("cal")
    back = load_rig(rig.dump(tmp_path / "cal.yaml"))
    assert back.names == truth.names
    np.testing.assert_array_equal(back.origins, res.origins)
    np.testing.assert_allclose(back.directions, res.directions, atol=1e-15)
    np.testing.assert_allclose(back.covariances, res.covariances, rtol=1e-12)
    assert back.reading_sigma == pytest.approx(res.sigma, rel=1e-15)


@pytest.mark.parametrize("planes, dist, match", [
    (np.array([[0, 0, 1.1, 5]] * 6), np.full((6, 1), 10.0), "not a unit vector"),
    (np.array([[0, 0, 1.0, 5]] * 6), np.full((6, 2), 10.0), "expected shape"),
    (np.array([[0, 0, 1.0, 5]] * 6), np.full((6, 1), -1.0), "positive finite"),
    (np.array([[0, 0, 1.0, 5]] * 6), np.full((6, 1), np.nan), "positive finite"),
    (np.zeros((6, 3)), np.full((6, 1), 10.0), r"\(K, 4\)"),
])
def test_malformed_inputs_raise(planes, dist, match):
    with pytest.raises(MeasurementError, match=match):
        calibrate(planes, dist, (np.zeros((1, 3)), [[0, 0, -1.0]]))


@pytest.mark.parametrize("option, value", [("formulation", "quaternion"), ("solver", "gurobi"),
                                           ("start", "random"), ("outliers", "median"),
                                           ("sigma", -1.0), ("alpha", 2.0)])
def test_unknown_option_is_a_typed_error(option, value):
    P = design_planes()
    L = simulate(true_rig(), P)
    with pytest.raises(MeasurementError, match=option):
        calibrate(P, L, nominal_rig(), **{option: value})


# ---------------------------------------------------------------- the fast path

def _fifteen_pose_case(seed=0):
    """4 beams x 15 poses (the example design with 6 tilt azimuths), 0.01 mm noise, a start
    3 mm / 5 deg off."""
    truth = true_rig()
    P = design_planes(truth, azimuths=6)
    L = simulate(truth, P, noise=0.01, seed=seed)
    o0, u0 = _perturb(np.random.default_rng(seed), np.array(truth.origins),
                      np.array(truth.directions))
    return P, L, o0, u0


@pytest.mark.parametrize("solver", ["snopt", "ipopt"])
def test_production_program_equals_scipy_and_the_first_version(solver):
    """The whitened analytic program, the first version's symbolic program
    (benchmarks/calib_variants.py) and scipy (the test's own TRF oracle) reach one optimum."""
    from benchmarks.calib_variants import first_version

    P, L, o0, u0 = _fifteen_pose_case()
    O, U = _scipy_optimum(P, L, o0, u0)
    res = calibrate(P, L, (o0, u0), solver=solver)
    fo, fu, _, _ = first_version(P, L, (o0, u0), solver=solver)
    for o, u in ((res.origins, res.directions), (fo, fu)):
        assert np.abs(o - O).max() < 1e-6
        assert max(_angles_between(u, U)) < 1e-8
    assert np.abs(res.step).max() < 1e-7


@pytest.mark.parametrize("start", ["closed-form", "nominal"])
def test_both_starts_reach_the_same_optimum(start):
    P, L, o0, u0 = _fifteen_pose_case(seed=3)
    ref = calibrate(P, L, (o0, u0))
    res = calibrate(P, L, (o0, u0), start=start)
    assert np.abs(res.origins - ref.origins).max() < 1e-7
    assert max(_angles_between(res.directions, ref.directions)) < 1e-9


@pytest.mark.parametrize("free_planes", [False, True])
def test_program_jacobian_equals_drake_autodiff_of_the_plain_residuals(free_planes):
    """The program's analytic Jacobian (beams and, with points, planes in their charts) equals
    Drake forward-mode autodiff of the plain residuals written here."""
    from pydrake.forwarddiff import jacobian

    from drillrivet.calibration.program import Problem, residuals
    from drillrivet.calibration.studies import design_points

    P, L, o0, u0 = _fifteen_pose_case(seed=1)
    K, N = L.shape
    X = tuple(design_points(true_rig(), P, 4, seed=2)) if free_planes else None
    pb = Problem(L, o0, u0, P, X, 0.7)
    E = tangent_basis(u0)
    F = tangent_basis(P[:, :3])

    def plain(x):
        out = []
        xb = x[:5 * N].reshape(N, 5)
        planes = []
        for k in range(K):
            if free_planes:
                y = x[5 * N + 3 * k:5 * N + 3 * k + 3]
                m = P[k, :3] + F[k].T @ y[:2]
                planes.append((m / (m @ m) ** 0.5, P[k, 3] + y[2]))
            else:
                planes.append((P[k, :3], P[k, 3]))
        for k, (n, d) in enumerate(planes):
            for i in range(N):
                w = u0[i] + E[i].T @ xb[i, 3:]
                w = w / (w @ w) ** 0.5
                out.append(L[k, i] - (d - n @ (o0[i] + xb[i, :3])) / (n @ w))
        if free_planes:
            for (n, d), Xk in zip(planes, X):
                out.extend(0.7 * (Xk @ n - d))
        return np.array(out)

    rng = np.random.default_rng(2)
    for scale in (0.0, 1e-3, 0.05):
        x = rng.normal(0.0, scale, pb.size)
        r, J = residuals(pb, x)
        np.testing.assert_allclose(r, plain(x), rtol=1e-12, atol=1e-10)
        Jad = jacobian(plain, x)
        np.testing.assert_allclose(J, Jad, rtol=1e-8, atol=1e-10 * np.abs(Jad).max())


def test_closed_form_start_is_exact_on_noise_free_readings_and_falls_back():
    from drillrivet.calibration.program import closed_form_start

    truth = true_rig()
    P = design_planes()
    L = simulate(truth, P)
    o0, u0 = _perturb(np.random.default_rng(4), np.array(truth.origins),
                      np.array(truth.directions))
    o, u, used = closed_form_start(P, L, o0, u0)
    assert used.all()
    assert np.abs(o - truth.origins).max() < 1e-9
    assert max(_angle(a, b) for a, b in zip(u, truth.directions)) < 1e-11
    # fewer than 6 poses, or a rank-deficient linear system (pure translations): the start
    # stays at the given values
    for Pd in (P[:5], _beam_design("translations")[0]):
        Ld = readings(truth.origins, truth.directions, Pd)
        o, u, used = closed_form_start(Pd, Ld, o0, u0)
        assert not used.any()
        np.testing.assert_array_equal(o, o0)
        np.testing.assert_array_equal(u, u0)




# ---------------------------------------------------------------- Monte Carlo vs CRB

def test_monte_carlo_rms_matches_the_cramer_rao_bound():
    """200 seeded trials: each parameter's RMS error and the normal's RMS angle are within 25 %
    of the bound from the Jacobian (the script's 1000 trials give < 10 %, docs/seed001.md)."""
    from drillrivet.calibration.montecarlo import run

    out = run(trials=200, sigma=0.01, seed=123)
    assert np.all(np.abs(out["ratio"] - 1) < 0.25), out["ratio"]
    assert abs(out["normal_ratio"] - 1) < 0.25
    assert out["normal_reported_mean_deg"] == pytest.approx(out["normal_crb_deg"], rel=0.25)
