"""The drilling task's fast paths (issue 21, <= 3 ms per target), each against the general form
or an oracle written here: the one-hole tangent basis, the stacked position Jacobian, the
batched deflection (diagonal and full K, one or many drill axes), the parabolic roll
refinement, the float verification, the diagonal stiffness, the candidate table's columns.
"""

import math

import numpy as np
import pytest

from _drilling_setup import K_DIAG, offset_robot
from _robot_oracle import robot_fk
from drillrivet.foundation.errors import InvalidTargetError
from drillrivet.foundation.rotations import tangent_basis
from drillrivet.models.robot import load_robot
from drillrivet.models.robot_deviations import random_deviations
from drillrivet.runtime import drilling_refine as rf
from drillrivet.runtime import drilling_sweep as sw
from drillrivet.runtime.drilling import solve_drilling
from drillrivet.runtime.robot_jacobian import chain, fk_jac, position_columns, position_rows_one

K_FULL = np.diag(K_DIAG) + 2e5 * (np.ones((6, 6)) - np.eye(6))


def _task(robot, criterion="deflection", K=K_DIAG, margin_deg=0.0):
    return sw.task(robot, criterion=criterion, current=None, margin_deg=margin_deg, min_sin_q5=0.05,
                   stiffness=K if criterion == "deflection" else None, thrust_n=200.0)


def test_one_hole_basis_is_tangent_basis_bit_for_bit():
    rng = np.random.default_rng(1)
    U = rng.normal(size=(2000, 3))
    special = [[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, -1, 0], [1, 1, 1], [-1, 1, 0], [0, 0.6, 0.8], [0.6, 0, -0.8]]
    U = np.vstack([U, special])
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    for u in U:
        e1, e2 = sw.basis(u)
        assert np.array_equal(np.array([e1, e2]), tangent_basis(u)), u
    rolls = np.radians(np.arange(0.0, 360.0, 7.0))
    many = sw.frames(U[:2], rolls)                       # tangent_basis of every normal
    assert np.array_equal(sw.frames(U[:1], rolls)[0], many[0]) and np.array_equal(sw.frames(U[1], rolls)[0], many[1])


@pytest.mark.parametrize("name", ["irb6640", "ur5", "kr_quantec", "calibrated"])
def test_position_columns_are_fk_jacs_position_rows(name):
    """The stacked position Jacobian (and its one-row float form) against fk_jac's rows."""
    robot = random_deviations(load_robot("irb6640"), sigma_mm=0.1, sigma_mrad=0.1, seed=3) \
        if name == "calibrated" else load_robot(name)
    c = chain(robot)
    if name == "calibrated":                 # tilted axes: the chain's general 3 x 3 steps
        assert any(Ci[0] == "mat" for Ci in c.C)
    Q = np.random.default_rng(2).uniform(-3, 3, (300, 6))
    J = fk_jac(c, Q, True, rotation=False)[2]
    V = position_columns(c, np.ascontiguousarray(Q.T))
    assert V.shape == (3, 6, 300) and np.array_equal(V.transpose(2, 0, 1), J[:, :3])
    for m in range(0, 300, 37):                  # one row on floats: the same doubles
        assert np.array_equal(position_rows_one(c, Q[m].tolist()), V[:, :, m])


def _fd_deflection(robot, q, n, K, h=1e-6):
    """|(Jv K^-1 Jv^T f n)_perp| mm, Jv by central differences of _robot_oracle's FK."""
    Jv = np.zeros((3, robot.n))
    for i in range(robot.n):
        qp, qm = np.array(q, float), np.array(q, float)
        qp[i] += h
        qm[i] -= h
        Jv[:, i] = (robot_fk(robot, qp)[1] - robot_fk(robot, qm)[1]) / (2 * h) * 1e-3
    dx = Jv @ np.linalg.solve(K, Jv.T @ (200.0 * n))
    return float(np.linalg.norm(dx - (dx @ n) * n) * 1e3)


@pytest.mark.parametrize("K", [K_DIAG, K_FULL], ids=["diagonal", "full"])
def test_batched_deflection_against_finite_differences_and_one_row(K):
    robot = offset_robot()
    tk = _task(robot, K=K)
    assert tk.Kinv_full == (np.ndim(K) == 2)
    rng = np.random.default_rng(3)
    Q = rng.uniform(robot.lower * 0.8, robot.upper * 0.8, (12, 6))
    N = rng.normal(size=(12, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    got = sw.values(tk, Q, N)                                   # one drill axis per row
    Kmat = np.diag(K) if np.ndim(K) == 1 else K
    for q, n, v in zip(Q, N, got):
        assert v == pytest.approx(_fd_deflection(robot, q, n, Kmat), rel=1e-6)
        assert v == pytest.approx(sw.value_one(tk, q.tolist(), n), rel=1e-12)
    assert np.allclose(sw.values(tk, Q, N[0]), sw.values(tk, Q, np.broadcast_to(N[0], (12, 3))), rtol=1e-14, atol=0)


# -- the roll refinement -----------------------------------------------------------------------------
def _counted(f):
    calls = []

    def g(x):
        calls.append(x)
        return f(x)
    return g, calls


def _samples(f, c, h):
    """The best grid sample x0 (multiples of h) of f near c and its neighbours' values."""
    x0 = round(c / h) * h
    return x0, f(x0), f(x0 - h), f(x0 + h)


@pytest.mark.parametrize("c", [0.00123, -0.0071, 0.0087, 0.0])
@pytest.mark.parametrize("skew", [0.0, 10.0, 30.0])
def test_refinement_of_a_smooth_minimum_in_a_few_evaluations(c, skew):
    """Fewer evaluations than Brent's method from golden-section probes (scipy's bounded
    minimize_scalar on the two neighbouring steps, to the same tolerance), as close."""
    from scipy.optimize import minimize_scalar

    h = math.radians(1.0)
    f = lambda x: 1.0 + (x - c) ** 2 + skew * (x - c) ** 3 + 300.0 * (x - c) ** 4       # noqa: E731
    x0, f0, fm, fp = _samples(f, c, h)
    g, calls = _counted(f)
    x, fx, k = rf.refine_roll(g, x0, f0, fm, fp, h)
    assert fx == f(x) and k == len(calls) <= (3 if skew == 0 else 6)
    assert abs(x - c) < (1e-5 if skew == 0 else 3e-5)
    r = minimize_scalar(f, bounds=(x0 - h, x0 + h), method="bounded", options={"xatol": rf.XATOL_RAD})
    assert k < r.nfev and abs(x - c) <= abs(r.x - c) + 1e-5


@pytest.mark.parametrize("c", [0.0031, -0.0052])
def test_refinement_of_a_kink_converges_by_golden_steps(c):
    """|x - c| defeats the parabola (it stalls on one side of the kink): the golden-section
    safeguard still brings the roll within 1e-4 rad of it inside MAX_STEPS evaluations."""
    h = math.radians(1.0)
    f = lambda x: 0.2 + abs(x - c) + 0.5 * (x - c) ** 2                                 # noqa: E731
    x0, f0, fm, fp = _samples(f, c, h)
    x, fx, k = rf.refine_roll(f, x0, f0, fm, fp, h)
    assert abs(x - c) < 1e-4 and k <= rf.MAX_STEPS and fx <= f0


def test_refinement_flat_and_at_the_edge_of_the_feasible_rolls():
    h = math.radians(1.0)
    g, calls = _counted(lambda x: 2.0)
    assert rf.refine_roll(g, 0.5, 2.0, 2.0, 2.0, h) == (0.5, 2.0, 0) and not calls
    # a neighbour not admissible: Brent on both steps (the minimum at the edge x = 0.004)
    f = lambda x: 1e30 if x > 0.004 else 1.0 - x                                         # noqa: E731
    g, calls = _counted(f)
    x, fx, k = rf.refine_roll(g, 0.0, 1.0, f(-h), math.inf, h)
    assert 0.0039 < x <= 0.004 and fx == f(x) and k == len(calls) > 4


def test_refinement_is_never_worse_than_the_sample():
    rng = np.random.default_rng(4)
    h = math.radians(1.0)
    for _ in range(2000):
        a, b, c, w = rng.uniform(0.1, 5), rng.uniform(-40, 40), rng.uniform(-h, h), rng.choice([0.0, 1e-5, 1e-4])
        f = lambda x: a * (x - c) ** 2 + b * (x - c) ** 3 + w * math.sin(900 * x)         # noqa: E731
        x0 = 0.0
        f0, fm, fp = f(x0), f(-h), f(h)
        if min(fm, fp) < f0:
            continue
        g, calls = _counted(f)
        x, fx, _ = rf.refine_roll(g, x0, f0, fm, fp, h)
        assert fx <= f0 and fx == f(x) and abs(x - x0) < h
        assert all(abs(u - x0) < h for u in calls)           # every evaluation inside the bracket


def test_refinement_never_evaluates_beyond_its_bracket():
    """A wiggly criterion whose parabola (through the best three points) has its vertex beyond
    the bracket [x0 - h, x0 + h]: a golden-section step is taken instead (found by a random
    search over 20000 functions of the kind above)."""
    h = math.radians(1.0)
    a, b, c, w = 4.758413991149417, 49.75438881320932, -0.005544318363230228, 1e-3
    f = lambda x: a * (x - c) ** 2 + b * (x - c) ** 3 + w * math.sin(900 * x)             # noqa: E731
    g, calls = _counted(f)
    x, fx, _ = rf.refine_roll(g, 0.0, f(0.0), f(-h), f(h), h)
    assert calls and all(abs(u) < h for u in calls) and fx <= f(0.0)


def test_solve_drilling_keeps_the_sample_when_the_refinement_is_refuted(monkeypatch):
    """The sample and its refinement are verified in one call; a refuted refinement leaves the
    verified sample (fault injected into the verdict of the second row)."""
    from drillrivet.runtime import drilling as dr

    robot = offset_robot()
    p, n = np.array([1900.0, 50.0, 1300.0]), np.array([-1.0, 0.0, 0.0])
    fine = solve_drilling(p, n, robot, stiffness=K_DIAG)
    sample = solve_drilling(p, n, robot, stiffness=K_DIAG, refine=False)
    assert fine.refined and fine.value < sample.value
    real = sw.verified

    def refute_second(tk, Q, R, t):
        out = real(tk, Q, R, t)
        out[1:] = False
        return out
    monkeypatch.setattr(dr._sw, "verified", refute_second)
    kept = solve_drilling(p, n, robot, stiffness=K_DIAG)
    assert not kept.refined and kept.value == sample.value and kept.q == sample.q


@pytest.mark.parametrize("criterion, margin, current, free", [
    ("deflection", 0.0, None, False), ("margin", 25.0, None, False), ("margin", 3.0, None, True),
    ("current", 2.0, [30.0, 10.0, -20.0, 200.0, 40.0, -300.0], False),
    ("current", 2.0, [200.0, 10.0, -20.0, 200.0, 40.0, -300.0], True)])
def test_one_roll_on_floats_is_the_sweeps_candidate(criterion, margin, current, free):
    """What the refinement evaluates (one roll, one branch, floats) is the sweep's candidate at
    that roll: the same admissibility (limits less the margin), joints (windings nearest
    current; ``free``: A1 without limits) and value."""
    robot = offset_robot()
    if free:
        robot = robot.replace(lower=np.r_[-np.inf, robot.lower[1:]], upper=np.r_[np.inf, robot.upper[1:]])
    cur = None if current is None else dict(zip(robot.joints, current))
    tk = sw.task(robot, criterion=criterion, current=cur, margin_deg=margin, min_sin_q5=0.05,
                 stiffness=K_DIAG if criterion == "deflection" else None, thrust_n=200.0)
    rng = np.random.default_rng(6)
    seen = 0
    for _ in range(6):
        q0 = rng.uniform(np.maximum(robot.lower, -3.0) * 0.5, np.minimum(robot.upper, 3.0) * 0.5)
        R0, p = robot_fk(robot, q0)
        n = R0[:, 2]
        psis = rng.uniform(0, 2 * math.pi, 12)
        s = sw.sweep(tk, p, n, psis)
        for i, psi in enumerate(psis):
            for b in range(8):
                q, v = rf.one(tk, p, n, sw.basis(n), float(psi), b)
                assert (q is not None) == bool(s.ok[0, i, b]), (psi, b)
                if q is not None:
                    seen += 1
                    assert np.allclose(q, s.Q[0, i, b], rtol=0, atol=1e-12)
                    assert v == pytest.approx(s.value[0, i, b], rel=1e-12, abs=1e-15)
                    Rq, pq = robot_fk(robot, q)
                    assert np.abs(Rq - s.R[0, i]).max() < 1e-9 and np.abs(pq - p).max() < 1e-8
    assert seen > 20


def test_current_criterion_is_the_range_normalised_squared_distance():
    robot = offset_robot()
    cur = [30.0, 10.0, float("nan"), 200.0, 40.0, -300.0]           # A3 not given: it does not count
    tk = sw.task(robot, criterion="current", current={j: v for j, v in zip(robot.joints, cur) if v == v},
                 margin_deg=0.0, min_sin_q5=0.05, stiffness=None, thrust_n=200.0)
    Q = np.random.default_rng(7).uniform(robot.lower, robot.upper, (10, 6))
    span = robot.upper - robot.lower
    want = [sum(((q[j] - math.radians(cur[j])) / span[j]) ** 2 for j in range(6) if cur[j] == cur[j]) for q in Q]
    assert np.allclose(sw.values(tk, Q, [0.0, 0.0, 1.0]), want, rtol=1e-13, atol=0)


# -- verification on floats, stiffness, table ----------------------------------------------------------
def test_float_verification_gives_the_array_verdicts():
    robot = offset_robot()
    tk = _task(robot, "margin")
    rng = np.random.default_rng(5)
    Q = rng.uniform(robot.lower, robot.upper, (8, 6))
    R, t = np.empty((8, 3, 3)), np.empty((8, 3))
    for m, q in enumerate(Q):
        R[m], t[m] = robot_fk(robot, q)
    Q[1, 0] += 1e-8                    # ~2e-5 mm off: refuted
    t[2, 1] += 5e-7                    # within 1e-6 mm: verified
    Q[3, 2] = np.nan
    R[4] = R[4] @ np.array([[1, 0, 0], [0, math.cos(3e-9), -math.sin(3e-9)], [0, math.sin(3e-9), math.cos(3e-9)]])
    arrays = sw.verified(tk, Q, R, t)                            # 8 rows: the array path
    assert arrays.tolist() == [True, False, True, False, False, True, True, True]
    floats = np.concatenate([sw.verified(tk, Q[i:i + 4], R[i:i + 4], t[i:i + 4]) for i in (0, 4)])
    assert floats.tolist() == arrays.tolist()


def test_diagonal_stiffness_equals_the_matrix_and_bad_ones_are_refused():
    robot = offset_robot()
    p, n = np.array([1900.0, -80.0, 1200.0]), np.array([-1.0, 0.0, 0.0])
    a = solve_drilling(p, n, robot, stiffness=K_DIAG)
    b = solve_drilling(p, n, robot, stiffness=np.diag(K_DIAG))
    assert a.value == pytest.approx(b.value, rel=1e-13) and a.branch == b.branch
    assert np.array_equal(sw._stiffness_inv(K_DIAG, 6), np.linalg.inv(np.diag(K_DIAG)))
    for bad in ([5e6, 0, 3e6, 1e6, 1e6, 5e5], [5e6, -1, 3e6, 1e6, 1e6, 5e5]):
        with pytest.raises(InvalidTargetError, match="positive definite"):
            solve_drilling(p, n, robot, stiffness=bad)
    with pytest.raises(InvalidTargetError, match="expected 6 values"):
        solve_drilling(p, n, robot, stiffness=[5e6, np.inf, 3e6, 1e6, 1e6, 5e5])


def test_candidate_columns_are_the_callers_own():
    robot = offset_robot()
    p, n = np.array([1900.0, 0.0, 1300.0]), np.array([-1.0, 0.0, 0.0])
    c = solve_drilling(p, n, robot, criterion="margin", roll_step_deg=10.0).candidates
    assert c["roll_deg"].tolist()[:9] == [0.0] * 8 + [10.0] and c["branch"].tolist()[:9] == [1, 2, 3, 4, 5, 6, 7, 8, 1]
    c["roll_deg"][:] = -1.0
    c["branch"][:] = 0
    d = solve_drilling(p, n, robot, criterion="margin", roll_step_deg=10.0).candidates
    assert d["roll_deg"][8] == 10.0 and d["branch"][1] == 2


def test_coaxial_at_another_tolerance():
    coax = load_robot("irb6640").replace(R_NT=np.column_stack([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]),
                                         p_NT=np.array([150.0, 1e-6, 0.0]))
    assert not sw.coaxial(coax) and sw.coaxial(coax, 1e-5) and not sw.coaxial(coax)
