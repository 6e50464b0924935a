"""The robots' Drake cross-check on the UR5 poses it used to fail (issue 20), regenerated from
the seed: ``drillrivet crosscheck --machine ur5 --samples 1000`` (seed 0) rejected four SNOPT
answers 1.05e-6..6.1e-6 mm short of the acceptance and left two accepted answers 4.5e-5 and
9.2e-5 degrees from the nearest branch; all six near a singular pose (the smallest singular
value of the pose Jacobian below the 1st percentile of random UR5 poses). Stage 3 of
``robot_ik`` (the refinement on the plant's kinematics) and the conditioned match tolerance are
tested on them, with negative controls. Seed 2, pose 564 (two solves stopped 1.4e-6 mm short on
the saddle of a fold between paired roots): stage 3's restarts from the fold's roots."""

import numpy as np
import pytest

from _robot_oracle import robot_fk
from drillrivet.application.api import resolve_robot
from drillrivet.application import robot_crosscheck as cc
from drillrivet.optimization import robot_ik as rik

pytestmark = pytest.mark.drake

#: (pose, start) of the solves that failed at seed 0 before stage 3; start = a branch label
#: (from that branch perturbed, the cross-check's guess) or "zero" (the zero pose)
FAILED = ((276, 1), (745, 1), (795, 5), (795, 8), (875, 3), (875, "zero"))


@pytest.fixture(scope="module")
def ur5():
    robot = resolve_robot("ur5")
    rp = rik.robot_plant(robot)
    want = {i for i, _ in FAILED}
    smp = {s.i: s for s in cc.robot_samples(max(want) + 1, 0, robot, rp) if s.i in want}
    return robot, rp, smp


def _solve(rp, s, start, refine):
    guess = None if start == "zero" else s.guesses[start]
    return rik.solve_pose_ik(rp, s.R, s.p, guess=guess, refine=refine)


@pytest.mark.parametrize("i, start", FAILED)
def test_previously_failing_ur5_solves_are_accepted_and_matched(ur5, i, start):
    robot, rp, smp = ur5
    s = smp[i]
    # by the oracle's FK, the pose is the generating joints' (regenerated, not stored)
    R0, p0 = robot_fk(robot, s.q_gen)
    assert np.abs(R0 - s.R).max() < 1e-12 and np.abs(p0 - s.p).max() < 1e-9

    # control: SNOPT alone (stage 3 off) fails this solve, rejected or off the branch at the floor
    old = _solve(rp, s, start, refine=False)
    _, d_old, _ = cc.match_branch(rp, old.q, s.branches, s.R, s.p)
    assert not old.success or d_old > cc.ROBOT_TOL_DEG

    new = _solve(rp, s, start, refine=True)
    assert new.success, new.reason
    assert new.position_error_mm < 1e-9 and new.angle_error_rad < 1e-12      # measured <= 1.2e-13 mm
    b, d, tol = cc.match_branch(rp, new.q, s.branches, s.R, s.p)
    assert d <= cc.ROBOT_TOL_DEG and tol == cc.ROBOT_TOL_DEG
    if start != "zero":
        assert b == start        # from 3 degrees off a branch, Drake finds that branch
    # the pose is near a singular one: sigma_min at most 0.51 mm/rad (over 5000 random UR5 poses
    # its median is ~76 mm/rad, its 1st percentile ~0.64), the wrist (sin q5 ~ 2e-3) or the
    # elbow (sin q3 ~ 5e-3..6e-2) nearly aligned
    q = s.branches[b]
    assert rik.pose_sigma_min(rp, q) < 0.6
    assert abs(np.sin(q[4])) < 3e-3 or abs(np.sin(q[2])) < 0.07


def test_the_conditioned_bound_covers_snopts_answers_and_is_not_loose(ur5):
    """The six SNOPT answers (stage 3 off): their distance to the branch is within the first-order
    bound (|r_a| + |r_b|) / sigma_min and not far below it (0.69-0.76 measured): the bound is
    what the residual determines, not a number picked to pass."""
    _, rp, smp = ur5
    for i, start in FAILED:
        s = smp[i]
        old = _solve(rp, s, start, refine=False)
        b, d, tol = cc.match_branch(rp, old.q, s.branches, s.R, s.p)
        assert tol > cc.ROBOT_TOL_DEG
        assert 0.5 <= d / (tol / cc.MATCH_SAFETY) <= 1.0, (i, start, d, tol)


def test_match_tolerance_equals_an_independent_computation(ur5):
    """match_tolerance_deg from the oracle's FK (not Drake's): the nine residuals and the
    smallest singular value of their central-difference Jacobian."""
    robot, rp, smp = ur5
    s = smp[795]
    old = _solve(rp, s, 5, refine=False)
    q_b = s.branches[5]

    def res(q):
        R, p = robot_fk(robot, q)
        L = rik.LEVER_MM
        return np.concatenate([p - s.p, p + L * R[:, 0] - s.p - L * s.R[:, 0], p + L * R[:, 2] - s.p - L * s.R[:, 2]])

    h = 1e-6
    J = np.column_stack([(res(q_b + h * e) - res(q_b - h * e)) / (2 * h) for e in np.eye(6)])
    sigma = np.linalg.svd(J, compute_uv=False)[-1]
    assert sigma == pytest.approx(rik.pose_sigma_min(rp, q_b), rel=1e-4)
    expect = np.degrees(cc.MATCH_SAFETY * (np.linalg.norm(res(old.q)) + np.linalg.norm(res(q_b))) / sigma)
    assert cc.match_tolerance_deg(rp, old.q, q_b, s.R, s.p) == pytest.approx(expect, rel=1e-3)


def test_negative_controls_wrong_target_rejected_other_solutions_unmatched(ur5):
    robot, rp, smp = ur5
    # a wrong target: the pose of pose 276 moved beyond the UR5's reach (~1026 mm); stage 3 does
    # not make it a success
    s = smp[276]
    far = rik.solve_pose_ik(rp, s.R, s.p * 1500.0 / np.linalg.norm(s.p), guess=s.guesses[1])
    assert not far.success and "pose not met" in far.reason
    for i in (276, 795, 875):
        s = smp[i]
        # a solution off by more than the tolerance: every branch (an exact solution) against
        # the other branches, at these ill-conditioned poses, is unmatched: the conditioned
        # tolerance does not merge branches
        for b, q in s.branches.items():
            others = {k: v for k, v in s.branches.items() if k != b}
            _, d, tol = cc.match_branch(rp, q, others, s.R, s.p)
            assert d > 100 * tol, (i, b, d, tol)
        # the cross-check's failure it exists for: a closed form that missed the branch Drake
        # found; the refined Drake solution is then unmatched
        start = 1 if i == 276 else (5 if i == 795 else 3)
        new = _solve(rp, s, start, refine=True)
        missing = {k: v for k, v in s.branches.items() if k != start}
        _, d, tol = cc.match_branch(rp, new.q, missing, s.R, s.p)
        assert d > tol


def test_samples_are_a_seeded_stream_independent_of_their_number(ur5):
    robot, rp, smp = ur5
    a = list(cc.robot_samples(3, 0, robot, rp))
    b = list(cc.robot_samples(5, 0, robot, rp))[:3]
    for x, y in zip(a, b):
        assert np.array_equal(x.q_gen, y.q_gen) and x.branches.keys() == y.branches.keys()
        assert all(np.array_equal(x.guesses[k], y.guesses[k]) for k in x.guesses)
    assert not np.array_equal(a[0].q_gen, next(cc.robot_samples(1, 1, robot, rp)).q_gen)


def test_ur5_crosscheck_report_passes_with_the_new_keys():
    rep = cc.robot_crosscheck(2, 0, "ur5")
    d = rep.as_dict()
    assert rep.ok and d["failures"] == 0 and d["generating_missed"] == 0, rep.failure_reasons
    assert d["tolerance_deg"] == cc.ROBOT_TOL_DEG and d["match_safety"] == cc.MATCH_SAFETY
    assert d["max_tolerance_deg"] >= cc.ROBOT_TOL_DEG and d["conditioned_matches"] >= 0
    assert d["max_abs_diff_deg"] <= cc.ROBOT_TOL_DEG


def test_an_infeasible_stage_1_does_not_seed_stage_2():
    """Seed 1, pose 887, from 3 degrees off branch 7: SNOPT's stage 1 ends infeasible with J4 on
    its -360 degree limit, and stage 2 from there stalls in a bounded minimum 0.45 mm off; stage 2
    from the guess instead reaches branch 7."""
    robot = resolve_robot("ur5")
    rp = rik.robot_plant(robot)
    s = next(x for x in cc.robot_samples(888, 1, robot, rp) if x.i == 887)
    ds = rik.solve_pose_ik(rp, s.R, s.p, guess=s.guesses[7])
    assert ds.success, ds.reason
    assert ds.status.startswith("stage 1: ") and "stage 2 from the guess" in ds.status
    b, d, tol = cc.match_branch(rp, ds.q, s.branches, s.R, s.p)
    assert b == 7 and d <= tol == cc.ROBOT_TOL_DEG


#: seed 2, pose 564: the two solves (from branches 4 and 7 perturbed) that stage 3 without the
#: fold restarts left 1.45e-6 and 1.38e-6 mm short (``crosscheck`` seed 2: 2 failures in 8440)
FOLD_POSE, FOLD_STARTS = 564, (4, 7)


@pytest.fixture(scope="module")
def ur5_fold():
    robot = resolve_robot("ur5")
    rp = rik.robot_plant(robot)
    s = next(x for x in cc.robot_samples(FOLD_POSE + 1, 2, robot, rp) if x.i == FOLD_POSE)
    return robot, rp, s


def test_the_fold_pose_is_near_a_double_singularity(ur5_fold):
    robot, rp, s = ur5_fold
    R0, p0 = robot_fk(robot, s.q_gen)          # the pose is the generating joints' (regenerated)
    assert np.abs(R0 - s.R).max() < 1e-12 and np.abs(p0 - s.p).max() < 1e-9
    assert len(s.branches) == 8
    for q in s.branches.values():
        assert 3e-3 < abs(np.sin(q[4])) < 4e-3                    # the wrist nearly aligned
        assert rik.pose_sigma_min(rp, q) < 3e-4                     # mm/rad (median ~76)
    # the branches in pairs a few degrees apart (1-5, 2-6, 3-7, 4-8): two roots of one fold each
    for a in (1, 2, 3, 4):
        d = cc._wrapped_deg(s.branches[a], s.branches[a + 4])
        assert 2.0 < d < 3.0, (a, d)


@pytest.mark.parametrize("start", FOLD_STARTS)
def test_fold_solves_are_accepted_and_matched(ur5_fold, start):
    _, rp, s = ur5_fold
    snopt = rik.solve_pose_ik(rp, s.R, s.p, guess=s.guesses[start], refine=False)
    # control: trf alone from SNOPT's answer stops on the saddle between a pair of roots, short
    # of the acceptance, its residual along the smallest singular direction
    q_trf, status = rik.refine_pose(rp, snopt.q, s.R, s.p, fold_rounds=0)
    e_p, _ = rik.pose_residuals(rp, q_trf, s.R, s.p)
    assert e_p > rik.POSITION_TOL_MM and "fold" not in status
    r = rik.pose_residual_vector(rp, snopt.q, s.R, s.p)
    U = np.linalg.svd(rik.pose_jacobian(rp, snopt.q), full_matrices=False)[0]
    assert abs(U[:, -1] @ r) > 0.999 * np.linalg.norm(r)
    # the fold model's two roots, from SNOPT's answer ~0.9 degrees from the nearest branch, are
    # each near a different branch of the pair (measured 0.02-0.14 degrees)
    near = [cc.match_branch(rp, y, s.branches, s.R, s.p)[:2] for y in rik.fold_starts(rp, snopt.q, r)]
    assert len(near) == 2 and near[0][0] != near[1][0] and max(d for _, d in near) < 0.3
    assert cc.match_branch(rp, snopt.q, s.branches, s.R, s.p)[1] > 0.5

    new = rik.solve_pose_ik(rp, s.R, s.p, guess=s.guesses[start])
    assert new.success, new.reason
    assert new.position_error_mm < 1e-9 and new.angle_error_rad < 1e-12      # measured <= 2.5e-13 mm
    assert "on a fold" in new.status
    b, d, tol = cc.match_branch(rp, new.q, s.branches, s.R, s.p)
    assert d <= cc.ROBOT_TOL_DEG, (b, d, tol)


def test_every_start_at_the_fold_pose_is_exact(ur5_fold):
    """The other six branch starts at that pose were accepted before, 3.5e-7..8.8e-7 mm short and
    up to 0.26 degrees off their branch (matched only by the conditioned tolerance); now each
    ends on a branch to the tolerance floor."""
    _, rp, s = ur5_fold
    for start, g in s.guesses.items():
        new = rik.solve_pose_ik(rp, s.R, s.p, guess=g)
        assert new.success and new.position_error_mm < 1e-9, (start, new.reason)
        _, d, _ = cc.match_branch(rp, new.q, s.branches, s.R, s.p)
        assert d <= cc.ROBOT_TOL_DEG, (start, d)


def test_no_fold_restart_at_a_solution_or_off_a_limit():
    """Negative controls of fold_starts: at an exact solution nothing to do; where a joint limit
    holds the refinement off the pose (the residual in the well-conditioned directions) it is
    not a fold."""
    robot = resolve_robot("irb6640")
    rp = rik.robot_plant(robot)
    rng = np.random.default_rng(9)
    q_gen = rng.uniform(robot.lower * 0.5, robot.upper * 0.5)
    R, p = robot_fk(robot, q_gen)
    assert rik.fold_starts(rp, q_gen, rik.pose_residual_vector(rp, q_gen, R, p)) == []
    tight = robot.replace(upper=np.where(np.arange(6) == 0, q_gen[0] - 0.01, robot.upper))
    rpt = rik.robot_plant(tight)
    q, status = rik.refine_pose(rpt, np.minimum(q_gen, tight.upper) - 1e-3, R, p)
    assert "fold" not in status and q[0] == pytest.approx(tight.upper[0], abs=1e-9)
    assert rik.fold_starts(rpt, q, rik.pose_residual_vector(rpt, q, R, p)) == []
