"""The robot closed form against independent oracles.

* IK-Geo's published test vectors (tests/data/ikgeo: IRB_6640.csv and ur5.csv after IK-Geo's
  fix of 2023-03-19): their forward kinematics matches their pose (checked here with this
  file's FK), and every published solution is among drillrivet's branches;
* 1000 random poses per shipped robot, from joints drawn inside the limits and the pose by the
  FK oracle of tests/_robot_oracle.py: every generating q recovered, every exact branch's FK
  residual <= 1e-8 mm and 1e-11 rad by that oracle, and the number of distinct exact solutions
  equal to EAIK's exact (non-least-squares) count pose by pose (EAIK: test-only dependency).
"""

import math

import numpy as np
import pytest

from _robot_oracle import IKGEO, distinct, fk, ikgeo_cases, ikgeo_robot_dict, robot_fk, same
from drillrivet.application.api import solve_pose, solve_pose_batch
from drillrivet.models.robot import load_robot, robot_from_dict

ROBOTS = ("irb6640", "kr_quantec", "ur5")
N_RANDOM = 1000
#: FK residual bounds of the issue (mm, rad)
RES_MM, RES_RAD = 1e-8, 1e-11
#: two joint vectors are the same solution (rad, modulo 2 pi)
SAME_RAD = 1e-8


def _wide(robot):
    """The robot with every joint in [-2 pi, 2 pi]: all of IK-Geo's Q (in [-pi, pi]) are inside."""
    return robot.replace(lower=np.full(robot.n, -2 * math.pi), upper=np.full(robot.n, 2 * math.pi))


@pytest.mark.parametrize("name", ["IRB_6640", "ur5"])
def test_ikgeo_vectors_are_the_fixed_version(name):
    """After IK-Geo's March 2023 fix the forward kinematics of Q is the pose (it was not before)."""
    H, P = IKGEO[name]
    cases = ikgeo_cases(name)
    assert len(cases) == 10
    for R, T, Q in cases:
        R2, T2 = fk(H, P, Q)
        assert np.abs(R2 - R).max() < 1e-12 and np.abs(T2 - T).max() < 1e-12


def _ikgeo_robot(name):
    if name == "IRB_6640":
        robot = load_robot("irb6640")
        # the shipped IRB 6640 is IK-Geo's geometry, in mm, with no tool
        H, P = IKGEO[name]
        assert np.array_equal(robot.H, H) and np.allclose(robot.P, P * 1000.0, atol=1e-12)
        assert np.array_equal(robot.R_NT, np.eye(3)) and not robot.p_NT.any()
        return _wide(robot)
    return robot_from_dict(ikgeo_robot_dict(name))


@pytest.mark.parametrize("name", ["IRB_6640", "ur5"])
def test_every_published_solution_found(name):
    robot = _ikgeo_robot(name)
    for k, (R, T, Q) in enumerate(ikgeo_cases(name)):
        sol = solve_pose(R, T * 1000.0, robot)
        exact = [np.array(list(b.q.values())) for b in sol.branches if b.exact]
        assert any(same(q, Q, SAME_RAD) for q in exact), f"row {k}: {Q} not among {exact}"
        for b in sol.branches:
            if b.exact:
                Rb, pb = robot_fk(robot, list(b.q.values()))
                assert np.abs(pb - T * 1000.0).max() <= RES_MM * 10


def _random_joints(robot, n, seed):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -math.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, math.pi)
    return rng.uniform(lo, hi, (n, robot.n))


def _poses(robot, qs):
    Rs, ps = zip(*(robot_fk(robot, q) for q in qs))
    return np.array(Rs), np.array(ps)


def _rot_err(R, R0):
    E = R.T @ R0
    s = 0.5 * np.linalg.norm([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    return math.atan2(s, 0.5 * (np.trace(E) - 1))


@pytest.fixture(scope="module", params=ROBOTS)
def random_case(request):
    robot = load_robot(request.param)
    qs = _random_joints(robot, N_RANDOM, 2026)
    R, p = _poses(robot, qs)
    sol = solve_pose_batch(R, p, robot, errors="mask")
    return robot, qs, R, p, sol


def test_random_poses_recover_every_generating_q(random_case):
    robot, qs, R, p, sol = random_case
    assert sol.ok.all(), [sol.status[i] for i in np.flatnonzero(~sol.ok)][:3]
    exact = np.isfinite(sol.Q).all(axis=2) & ~sol.least_squares
    missed = [i for i in range(len(qs)) if not any(same(sol.Q[i, b], qs[i], SAME_RAD)
                                                   for b in np.flatnonzero(exact[i]))]
    assert not missed, f"{len(missed)} of {len(qs)} generating q not recovered, e.g. pose {missed[0]}"
    # the generating q is within the limits, so a feasible branch is it (modulo 2 pi)
    assert all(any(same(sol.Q[i, b], qs[i], SAME_RAD) for b in np.flatnonzero(sol.feasible[i]))
               for i in range(len(qs)))


def test_random_poses_fk_residuals(random_case):
    robot, qs, R, p, sol = random_case
    worst_mm = worst_rad = 0.0
    exact = np.isfinite(sol.Q).all(axis=2) & ~sol.least_squares
    for i, b in zip(*np.nonzero(exact)):
        Rb, pb = robot_fk(robot, sol.Q[i, b])
        worst_mm = max(worst_mm, float(np.linalg.norm(pb - p[i])))
        worst_rad = max(worst_rad, _rot_err(Rb, R[i]))
    assert worst_mm <= RES_MM and worst_rad <= RES_RAD, (worst_mm, worst_rad)


def test_random_poses_exact_count_equals_eaik(random_case):
    eaik = pytest.importorskip("eaik.IK_HP", reason="EAIK (pip install drillrivet[robots-peers]) is the count oracle")
    robot, qs, R, p, sol = random_case
    peer = eaik.HPRobot(robot.H, robot.P / 1000.0)
    exact = np.isfinite(sol.Q).all(axis=2) & ~sol.least_squares
    differ = []
    for i in range(len(qs)):
        Rf = R[i] @ robot.R_NT.T
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = Rf, (p[i] - Rf @ robot.p_NT) / 1000.0
        s = peer.IK(T)
        theirs = distinct([q for q, ls in zip(s.Q, s.is_LS) if not ls], 1e-6)
        ours = distinct([sol.Q[i, b] for b in np.flatnonzero(exact[i])], 1e-6)
        if len(theirs) != len(ours):
            differ.append((i, len(ours), len(theirs)))
    assert not differ, f"{len(differ)} poses differ (pose, ours, EAIK's): {differ[:5]}"
