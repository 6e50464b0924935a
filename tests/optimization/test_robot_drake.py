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


# -- stage 3: the refinement on the plant's kinematics (issue 20) --------------------------------
@pytest.mark.parametrize("name", ROBOTS)
def test_pose_jacobian_equals_central_differences_of_the_oracle(name):
    """pose_jacobian (Drake's spatial velocity Jacobian shifted to the three points) against
    central differences of the nine residuals by the oracle's FK."""
    from drillrivet.optimization.robot_ik import LEVER_MM, pose_jacobian, pose_residual_vector

    robot = load_robot(name)
    rp = robot_plant(robot)
    rng = np.random.default_rng(5)
    R_t, p_t = robot_fk(robot, rng.uniform(-1, 1, 6))

    def res(q):
        R, p = robot_fk(robot, q)
        return np.concatenate([p - p_t, p + LEVER_MM * R[:, 0] - p_t - LEVER_MM * R_t[:, 0],
                               p + LEVER_MM * R[:, 2] - p_t - LEVER_MM * R_t[:, 2]])

    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 6)
        assert np.abs(pose_residual_vector(rp, q, R_t, p_t) - res(q)).max() < 1e-9
        h = 1e-6
        Jn = np.column_stack([(res(q + h * e) - res(q - h * e)) / (2 * h) for e in np.eye(6)])
        J = pose_jacobian(rp, q)
        assert J.shape == (9, 6) and np.abs(J - Jn).max() < 1e-5 * np.abs(Jn).max()


def test_refine_converges_and_keeps_the_limits():
    from drillrivet.optimization.robot_ik import refine_pose

    robot = load_robot("irb6640")
    rp = robot_plant(robot)
    rng = np.random.default_rng(9)
    q_gen = rng.uniform(robot.lower * 0.5, robot.upper * 0.5)
    R, p = robot_fk(robot, q_gen)
    q, status = refine_pose(rp, q_gen + rng.uniform(-1e-3, 1e-3, 6), R, p)
    assert np.abs(q - q_gen).max() < 1e-10 and status.startswith("stage 3: scipy trf")
    e_p, e_r = pose_residuals(rp, q, R, p)
    assert e_p < 1e-9 and e_r < 1e-12
    # the solution 0.01 rad beyond a limit: the refinement stops on the limit, never past it
    tight = robot.replace(upper=np.where(np.arange(6) == 0, q_gen[0] - 0.01, robot.upper))
    rpt = robot_plant(tight)
    q, _ = refine_pose(rpt, np.minimum(q_gen, tight.upper) - 1e-3, R, p)
    assert np.all(q <= tight.upper) and np.all(q >= tight.lower) and q[0] == pytest.approx(tight.upper[0], abs=1e-9)
    assert pose_residuals(rpt, q, R, p)[0] > 1.0          # not the pose: the limit holds it off


def test_snopt_alone_is_still_available_and_stage_3_named_in_the_status():
    robot = load_robot("ur5")
    rp = robot_plant(robot)
    q = np.array([0.3, -1.0, 1.2, -0.5, 0.8, 0.1])
    R, p = rp.tool_pose(q)
    a = solve_pose_ik(rp, R, p, guess=q + 0.02, refine=False)
    b = solve_pose_ik(rp, R, p, guess=q + 0.02)
    assert a.success and b.success and "stage 3" in b.status and "stage 3" not in a.status
    assert b.position_error_mm <= a.position_error_mm + 1e-12
