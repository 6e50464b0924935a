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

from _robot_oracle import robot_fk
from drillrivet.foundation.errors import InvalidTargetError, OptionError
from drillrivet.models.robot import load_robot
from drillrivet.runtime.drilling import MIN_SIN_Q5, jacobian, solve_drilling

K_DIAG = [5e6, 5e6, 3e6, 1e6, 1e6, 5e5]        # N m / rad (assumed, of the order of a 200 kg arm)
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
