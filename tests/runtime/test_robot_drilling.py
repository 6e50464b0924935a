"""The 5-D drilling task (issue 21): solve_drilling's choice against an oracle written here.

The oracle sweeps the roll in 1 degree steps, solves every pose with EAIK (an independent closed
form; test-only dependency), keeps the solutions with a 2 pi-winding inside the limits and
|sin q5| >= the bound, and evaluates the lateral deflection |(J K^-1 J^T f)_perp| with a
Jacobian by central differences of this file's FK oracle. solve_drilling's choice must be within
1.001 of the oracle's best, and its joints must put the TCP on the hole with the drill axis
along the normal.
"""

import math

import numpy as np
import pytest

from _drilling_setup import K_DIAG, offset_robot, panel_holes
from _robot_oracle import robot_fk
from drillrivet.foundation.errors import InvalidTargetError, OptionError
from drillrivet.models.robot import load_robot
from drillrivet.runtime.drilling import MIN_SIN_Q5, jacobian, solve_drilling

THRUST = 200.0                                  # N


def _fd_jacobian(robot, q, h=1e-6):
    J = np.zeros((6, robot.n))
    for i in range(robot.n):
        qp, qm = np.array(q, float), np.array(q, float)
        qp[i] += h
        qm[i] -= h
        (Rp, pp), (Rm, pm) = robot_fk(robot, qp), robot_fk(robot, qm)
        R0, _ = robot_fk(robot, q)
        J[:3, i] = (pp - pm) / (2 * h) * 1e-3
        W = (Rp - Rm) / (2 * h) @ R0.T
        J[3:, i] = [W[2, 1], W[0, 2], W[1, 0]]
    return J


def _deflection(robot, q, n):
    J = _fd_jacobian(robot, q)
    w = np.r_[THRUST * n, 0, 0, 0]
    dx = (J @ np.linalg.solve(np.diag(K_DIAG), J.T @ w))[:3]
    return float(np.linalg.norm(dx - (dx @ n) * n) * 1e3)


def _admissible(robot, q):
    for i in range(robot.n):
        lo, hi = robot.lower[i], robot.upper[i]
        k = math.ceil((lo - q[i]) / (2 * math.pi))
        if q[i] + 2 * math.pi * k > hi:
            return False
    return abs(math.sin(q[4])) >= MIN_SIN_Q5


def _oracle_best(robot, p, n):
    eaik = pytest.importorskip("eaik.IK_HP", reason="EAIK (pip install drillrivet[robots-peers]) is the oracle's IK")
    peer = eaik.HPRobot(robot.H, robot.P / 1000.0)
    a = np.eye(3)[np.argmin(np.abs(n))]
    e1 = np.cross(n, a)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    best = math.inf
    for deg in range(360):
        psi = math.radians(deg)
        x = math.cos(psi) * e1 + math.sin(psi) * e2
        R = np.column_stack([x, np.cross(n, x), n])
        Rf = R @ robot.R_NT.T
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = Rf, (p - Rf @ robot.p_NT) / 1000.0
        s = peer.IK(T)
        for q, ls in zip(s.Q, s.is_LS):
            if not ls and _admissible(robot, q):
                best = min(best, _deflection(robot, q, n))
    return best


def test_jacobian_equals_finite_differences():
    robot = load_robot("irb6640")
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-2, 2, 6)
        assert np.abs(jacobian(robot, q)[0] - _fd_jacobian(robot, q)).max() < 1e-8


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_chosen_deflection_within_1_001_of_the_oracle_sweep(seed):
    robot = load_robot("irb6640")
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(robot.lower * 0.6, robot.upper * 0.6)
    R, p = robot_fk(robot, q0)
    n = R[:, 2]
    sol = solve_drilling(p, n, robot, criterion="deflection", stiffness=K_DIAG, thrust_n=THRUST)
    Rs, ps = robot_fk(robot, list(sol.q.values()))
    assert np.linalg.norm(ps - p) < 1e-8 and np.linalg.norm(Rs[:, 2] - n) < 1e-11
    assert sol.value == pytest.approx(_deflection(robot, list(sol.q.values()), n), rel=1e-6)
    best = _oracle_best(robot, p, n)
    assert sol.value <= 1.001 * best + 1e-12, (sol.value, best)
    assert len(sol.candidates["roll_deg"]) == 360 * 8


@pytest.mark.parametrize("criterion", ["margin", "singularity", "manipulability"])
def test_other_criteria_are_the_best_sample_or_better(criterion):
    robot = load_robot("irb6640")
    R, p = robot_fk(robot, np.radians([10, 20, 30, 40, 50, 60]))
    sol = solve_drilling(p, R[:, 2], robot, criterion=criterion)
    vals = sol.candidates["value"][sol.candidates["feasible"]]
    assert sol.value >= vals.max() - 1e-12


def test_bad_drilling_input():
    robot = load_robot("irb6640")
    with pytest.raises(OptionError, match="stiffness"):
        solve_drilling([1500, 0, 1500], [0, 0, 1], robot)
    with pytest.raises(OptionError, match="criterion"):
        solve_drilling([1500, 0, 1500], [0, 0, 1], robot, criterion="best")
    with pytest.raises(InvalidTargetError, match="unit"):
        solve_drilling([1500, 0, 1500], [0, 0, 2], robot, criterion="margin")


# -- the panel: 200 holes, every hole against the oracle's 1-degree sweep --------------------
def _tcp_points(robot, Q):
    """TCP positions (M, 3) mm of joint vectors Q (M, n): _robot_oracle.fk's product of
    exponentials (Rodrigues per joint), on rows."""
    M = len(Q)
    R = np.broadcast_to(np.eye(3), (M, 3, 3))
    p = np.broadcast_to(robot.P[0], (M, 3))
    for i in range(robot.n):
        k = robot.H[i]
        K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        s, c = np.sin(Q[:, i])[:, None, None], np.cos(Q[:, i])[:, None, None]
        R = R @ (np.eye(3) + s * K + (1.0 - c) * (K @ K))
        p = p + R @ robot.P[i + 1]
    return p + R @ robot.p_NT


def _deflections(robot, Q, n, K, h=1e-6):
    """|(Jv K^-1 Jv^T f n)_perp| mm of rows Q, Jv by central differences of _tcp_points (m / rad)."""
    Jv = np.empty((len(Q), 3, robot.n))
    for i in range(robot.n):
        d = np.zeros(robot.n)
        d[i] = h
        Jv[:, :, i] = (_tcp_points(robot, Q + d) - _tcp_points(robot, Q - d)) / (2 * h) * 1e-3
    tau = THRUST * np.einsum("mri,r->mi", Jv, n)
    dx = np.einsum("mri,mi->mr", Jv, np.linalg.solve(K, tau.T).T)
    lat = dx - np.outer(dx @ n, n)
    return np.linalg.norm(lat, axis=1) * 1e3


def _admissible_rows(robot, Q, margin):
    """Rows of Q with a 2 pi-winding of every joint inside the limits less ``margin`` (rad) and
    |sin q5| >= the bound."""
    lo, hi = robot.lower + margin, robot.upper - margin
    w = Q + 2 * math.pi * np.ceil((lo - Q) / (2 * math.pi))
    return (w <= hi).all(axis=1) & (np.abs(np.sin(Q[:, 4])) >= MIN_SIN_Q5)


@pytest.fixture(scope="module")
def panel_oracle():
    """Per hole of the 200: every exact EAIK solution at every integer degree of roll (the
    tangent basis written out: e1 = n x the axis least aligned with n), its deflection."""
    eaik = pytest.importorskip("eaik.IK_HP", reason="EAIK (pip install drillrivet[robots-peers]) is the oracle's IK")
    robot = offset_robot()
    peer = eaik.HPRobot(robot.H, robot.P / 1000.0)
    P, N = panel_holes(200)
    holes = []
    for p, n in zip(P, N):
        e1 = np.cross(n, np.eye(3)[np.argmin(np.abs(n))])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        T = np.zeros((360, 4, 4))
        for deg in range(360):
            psi = math.radians(deg)
            x = math.cos(psi) * e1 + math.sin(psi) * e2
            Rf = np.column_stack([x, np.cross(n, x), n]) @ robot.R_NT.T
            T[deg, :3, :3], T[deg, :3, 3], T[deg, 3, 3] = Rf, (p - Rf @ robot.p_NT) / 1000.0, 1.0
        Q = np.array([q for s in peer.IK_batched(T, num_worker_threads=1) for q, ls in zip(s.Q, s.is_LS) if not ls])
        Q = Q[_admissible_rows(robot, Q, 0.0)]
        holes.append((Q, _deflections(robot, Q, n, np.diag(K_DIAG))))
    return robot, P, N, holes


@pytest.mark.slow
@pytest.mark.parametrize("margin_deg", [0.0, 5.0])
def test_panel_of_200_every_choice_within_1_001_of_the_oracle_sweep(panel_oracle, margin_deg):
    """The issue's must-show: on the 200-hole panel (the offset end effector, the limits less a
    margin, K, 200 N) every hole's chosen deflection <= 1.001 x the best of the oracle's 1 degree
    sweep, the chosen joints on the hole, their value the oracle's deflection at them."""
    robot, P, N, holes = panel_oracle
    worst = 0.0
    for i, (p, n, (Q, d)) in enumerate(zip(P, N, holes)):
        keep = _admissible_rows(robot, Q, math.radians(margin_deg))
        best = d[keep].min()
        sol = solve_drilling(p, n, robot, criterion="deflection", stiffness=K_DIAG, thrust_n=THRUST,
                             margin_deg=margin_deg)
        q = np.array(list(sol.q.values()))
        Rs, ps = robot_fk(robot, q)
        assert np.linalg.norm(ps - p) < 1e-8 and np.linalg.norm(Rs[:, 2] - n) < 1e-11, i
        assert sol.value == pytest.approx(_deflections(robot, q[None], n, np.diag(K_DIAG))[0], rel=1e-6), i
        assert sol.value <= 1.001 * best + 1e-12, (i, sol.value, best)
        worst = max(worst, sol.value / best)
    assert worst <= 1.001
