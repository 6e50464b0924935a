"""The Drake side for robots: the plant written from the description against an FK oracle written
here, and Drake's InverseKinematics recovering the generating joints from perturbed guesses."""

import numpy as np
import pytest

from _robot_oracle import robot_fk
from drillrivet.models.robot import load_robot
from drillrivet.optimization.robot_ik import perturbed, pose_residuals, robot_plant, solve_pose_ik
from drillrivet.optimization.robot_plant import build_robot_plant, robot_urdf_text

ROBOTS = ("irb6640", "kr_quantec", "ur5")


@pytest.mark.parametrize("name", ROBOTS)
def test_plant_fk_equals_oracle(name):
    robot = load_robot(name)
    rp = build_robot_plant(robot)
    assert rp.joint_names == robot.joints
    rng = np.random.default_rng(7)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 6)
        R, p = rp.tool_pose(q)
        R0, p0 = robot_fk(robot, q)
        assert np.abs(R - R0).max() < 1e-12
        assert np.abs(p - p0).max() < 1e-9          # mm


def test_urdf_limits_and_continuous():
    robot = load_robot("irb6640")
    text = robot_urdf_text(robot)
    assert text.count('type="revolute"') == 6 and f'upper="{float(robot.upper[5])!r}"' in text
    free = robot.replace(lower=np.full(6, -np.inf), upper=np.full(6, np.inf))
    assert robot_urdf_text(free).count('type="continuous"') == 6
    build_robot_plant(free)       # parses and finalizes


@pytest.mark.parametrize("name", ROBOTS)
def test_drake_ik_recovers_the_generating_joints(name):
    robot = load_robot(name)
    rp = robot_plant(robot)
    rng = np.random.default_rng(11)
    lo, hi = robot.lower, robot.upper
    mid, half = (lo + hi) / 2, 0.4 * (hi - lo)
    for _ in range(5):
        q = rng.uniform(mid - half, mid + half)
        R, p = robot_fk(robot, q)
        sol = solve_pose_ik(rp, R, p, guess=perturbed(rp, q, rng, 3.0))
        assert sol.success, sol.reason
        e_p, e_r = pose_residuals(rp, sol.q, R, p)
        assert e_p <= 1e-6 and e_r <= 1e-8
        # from a guess 3 degrees off, the nearest solution is the generating one
        assert np.abs(sol.q - q).max() < 1e-6


def test_drake_ik_unreachable_is_not_a_success():
    robot = load_robot("irb6640")
    rp = robot_plant(robot)
    sol = solve_pose_ik(rp, np.eye(3), [1e5, 0, 0])
    assert not sol.success and sol.reason
