"""Calibrated kinematics (issue 21): deviations in the description, Newton on the exact model.

The oracle is written here: the identified robot as a product of screw motions about the
identified lines (each joint a rotation about its tilted axis through its moved point, in 4x4
homogeneous form) times the zero-pose flange and tool frame; the tilt as the docs state it.
It shares no code with drillrivet's PoE forward kinematics or its Newton steps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import drillrivet
from drillrivet.foundation.errors import DescriptionError, InvalidTargetError
from drillrivet.models.robot import forward_pose, load_robot, robot_from_dict
from drillrivet.models.robot_deviations import nominal_robot, random_deviations, with_deviations
from drillrivet.runtime import robot as rt
from drillrivet.runtime.robot_calibrated import CalibratedModule, nominal_error, solve_calibrated

IRB = """kind: robot
name: irb6640_cal
joints:
  - {name: A1, axis: [0, 0, 1], point: [0, 0, 0], limits: [-170, 170]}
  - {name: A2, axis: [0, 1, 0], point: [320, 0, 780], limits: [-65, 85]}
  - {name: A3, axis: [0, 1, 0], point: [320, 0, 1855], limits: [-180, 70]}
  - {name: A4, axis: [1, 0, 0], point: [1462.5, 0, 2055], limits: [-300, 300]}
  - {name: A5, axis: [0, 1, 0], point: [1462.5, 0, 2055], limits: [-120, 120]}
  - {name: A6, axis: [1, 0, 0], point: [1462.5, 0, 2055], limits: [-360, 360]}
flange: [1662.5, 0, 2055]
tool: {point: [0, 0, 250], axis: [1, 0, 0], reference: [0, 0, -1]}
"""
DEV = """deviations:
  A2: {axis_tilt_mrad: [0.12, -0.05], point_offset_mm: [0.1, 0.0, -0.2]}
  A5: {axis_tilt_mrad: [0.0, 0.3]}
  A6: {point_offset_mm: [0.0, -0.15, 0.1]}
  flange: {point_offset_mm: [0.05, 0.0, 0.0]}
"""


# -- the oracle --------------------------------------------------------------------------------
def _hat(k):
    return np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])


def _tilt(h, a_mrad, b_mrad):
    """The documented tilt: e1 = h x (least aligned coordinate axis), e2 = h x e1."""
    h = np.asarray(h, float)
    least = np.zeros(3)
    least[int(np.argmin(np.abs(h)))] = 1.0
    e1 = np.cross(h, least)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(h, e1)
    t = 1e-3 * (a_mrad * e1 + b_mrad * e2)
    th = np.linalg.norm(t)
    return h if th == 0 else math.cos(th) * h + math.sin(th) * t / th


def _screw(h, c, q):
    """4x4: the rotation by q about the line through c along unit h."""
    K = _hat(h)
    R = np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * K @ K
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, c - R @ c
    return T


class Oracle:
    """The identified robot from the description's numbers (axes, points, flange, tool)."""

    def __init__(self, axes, points, flange, R_NT, p_NT):
        self.axes, self.points = [np.asarray(a, float) for a in axes], [np.asarray(c, float) for c in points]
        M = np.eye(4)
        M[:3, 3] = flange
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R_NT, p_NT
        self.M = M @ T

    def fk(self, q):
        T = np.eye(4)
        for h, c, v in zip(self.axes, self.points, q):
            T = T @ _screw(h, c, float(v))
        T = T @ self.M
        return T[:3, :3], T[:3, 3]

    def error(self, q, R, p):
        Rq, pq = self.fk(q)
        return float(np.linalg.norm(pq - p)), float(np.linalg.norm(Rq - R) / math.sqrt(2))


def _oracle_of(nominal, tilt_mrad, off_mm, flange_mm):
    axes = [_tilt(h, a, b) for h, (a, b) in zip(nominal.H, tilt_mrad)]
    pts = np.cumsum(nominal.P[:-1], axis=0) + off_mm
    return Oracle(axes, pts, nominal.P.sum(axis=0) + flange_mm, nominal.R_NT, nominal.p_NT)


def _wrap(a):
    return np.angle(np.exp(1j * np.asarray(a)))


# -- the description ---------------------------------------------------------------------------
def test_deviations_in_the_yaml_give_the_identified_axes_and_points(tmp_path):
    f = tmp_path / "cal.yaml"
    f.write_text(IRB + DEV)
    robot = load_robot(f)
    nom = load_robot_text(IRB, tmp_path)
    assert robot.deviations is not None and nominal_robot(robot).deviations is None
    np.testing.assert_array_equal(nominal_robot(robot).H, nom.H)
    np.testing.assert_array_equal(nominal_robot(robot).P, nom.P)
    tilt = np.zeros((6, 2))
    off = np.zeros((6, 3))
    tilt[1], off[1], tilt[4], off[5] = [0.12, -0.05], [0.1, 0, -0.2], [0, 0.3], [0, -0.15, 0.1]
    oracle = _oracle_of(nom, tilt, off, [0.05, 0, 0])
    # the A2 axis (y) tilted by the documented basis: e1 = -z, e2 = -x
    np.testing.assert_allclose(robot.H[1], [0.05e-3, 1.0, -0.12e-3], atol=1e-8)
    rng = np.random.default_rng(2)
    for q in rng.uniform(robot.lower, robot.upper, (20, 6)):
        R, p = forward_pose(robot, q)
        Ro, po = oracle.fk(q)
        assert np.abs(p - po).max() < 1e-9 and np.abs(R - Ro).max() < 1e-13
    assert robot.deviations.as_dict(robot.joints)["A5"] == {"axis_tilt_mrad": [0.0, 0.3]}


def load_robot_text(text, tmp_path):
    f = tmp_path / "nominal.yaml"
    f.write_text(text)
    return load_robot(f)


@pytest.mark.parametrize("dev, field", [
    ({"A9": {"axis_tilt_mrad": [0, 0]}}, "deviations.A9"),
    ({"A2": {"tilt": [0, 0]}}, "deviations.A2"),
    ({"A2": {"axis_tilt_mrad": [0, 0, 0]}}, "deviations.A2.axis_tilt_mrad"),
    ({"A2": {"axis_tilt_mrad": [80, 80]}}, "deviations.A2.axis_tilt_mrad"),
    ({"A2": {"point_offset_mm": [0, 101, 0]}}, "deviations.A2.point_offset_mm[1]"),
    ({"A2": {"point_offset_mm": [0, "1", 0]}}, "deviations.A2.point_offset_mm[1]"),
    ({"A2": {"point_offset_mm": [0, True, 0]}}, "deviations.A2.point_offset_mm[1]"),
    ({"A2": {"point_offset_mm": [0, float("nan"), 0]}}, "deviations.A2.point_offset_mm[1]"),
    ({"A2": [0, 0]}, "deviations.A2"),
    ({"flange": {"axis_tilt_mrad": [1, 0]}}, "deviations.flange"),
    ({}, "deviations"),
    ([1, 2], "deviations"),
])
def test_bad_deviations_are_refused_naming_the_field(dev, field):
    import yaml

    d = yaml.safe_load(IRB)
    d["deviations"] = dev
    with pytest.raises(DescriptionError) as exc:
        robot_from_dict(d, "cal.yaml")
    assert field in str(exc.value) and "cal.yaml" in str(exc.value)


def test_a_nominal_robot_keeps_its_generated_module():
    r = load_robot("irb6640")
    assert r.deviations is None
    assert not isinstance(rt.robot_module(r), CalibratedModule)
    cal = random_deviations(r, sigma_mm=0.1, sigma_mrad=0.1, seed=3)
    assert isinstance(rt.robot_module(cal), CalibratedModule)
    with pytest.raises(drillrivet.foundation.errors.ArgumentError):
        with_deviations(cal, {"A1": {"axis_tilt_mrad": [1, 0]}})


# -- the must-show: 1000 poses -------------------------------------------------------------------
@pytest.mark.parametrize("sigma, need", [(0.1, 0.995), (0.5, 0.98)])
def test_the_generating_q_is_recovered_on_the_calibrated_irb6640(sigma, need):
    nom = load_robot("irb6640")
    rng = np.random.default_rng(int(sigma * 10))
    tilt, off, fl = rng.normal(0, sigma, (6, 2)), rng.normal(0, sigma, (6, 3)), rng.normal(0, sigma, 3)
    robot = with_deviations(nom, (tilt, off, fl))
    oracle = _oracle_of(nom, tilt, off, fl)
    N = 1000
    q = rng.uniform(robot.lower, robot.upper, (N, 6))
    poses = [oracle.fk(v) for v in q]
    R = np.array([a for a, _ in poses])
    p = np.array([b for _, b in poses])
    sol = solve_calibrated(robot, R, p)
    hit = (np.abs(_wrap(sol.Q - q[:, None])).max(axis=2) < 1e-6) & sol.converged
    assert hit.any(axis=1).mean() >= need
    # every converged branch is a solution of the exact model (by the oracle); every other is
    # flagged and its reported residual is what the oracle finds
    for i, b in zip(*np.nonzero(sol.converged)):
        e_mm, e_rad = oracle.error(sol.Q[i, b], R[i], p[i])
        assert e_mm <= 1e-9 and e_rad <= 1e-11, (i, b, e_mm, e_rad)
    bad = np.argwhere(~sol.converged)
    for i, b in bad[:: max(1, len(bad) // 200)]:
        e_mm, e_rad = oracle.error(sol.Q[i, b], R[i], p[i])
        assert e_mm > 1e-10 or e_rad > 1e-12
        assert e_mm == pytest.approx(sol.res_mm[i, b], rel=1e-6, abs=1e-9)
    # the nominal closed form on the same robot is visibly off (what calibration is for)
    e_nom, _ = nominal_error(robot, R, p, q)
    assert np.median(e_nom) > 0.05 * sigma / 0.1


# -- solve_pose, batch, drilling on a calibrated description -----------------------------------------
def _cal_robot(tmp_path):
    f = tmp_path / "cal.yaml"
    f.write_text(IRB + DEV)
    robot = load_robot(f)
    nom = nominal_robot(robot)
    tilt = np.zeros((6, 2))
    off = np.zeros((6, 3))
    tilt[1], off[1], tilt[4], off[5] = [0.12, -0.05], [0.1, 0, -0.2], [0, 0.3], [0, -0.15, 0.1]
    return f, robot, _oracle_of(nom, tilt, off, [0.05, 0, 0])


def test_solve_pose_on_a_calibrated_robot_reaches_the_pose_on_the_exact_model(tmp_path):
    f, robot, oracle = _cal_robot(tmp_path)
    q = np.radians([10, 20, 30, 40, 50, 60])
    R, p = oracle.fk(q)
    cur = dict(zip(robot.joints, np.degrees(q)))
    sol = drillrivet.solve_pose(R, p, machine=str(f), current=cur)
    np.testing.assert_allclose(list(sol.q.values()), q, atol=1e-9)
    assert oracle.error(list(sol.q.values()), R, p)[0] <= 1e-9
    for b in sol.branches:
        assert b.converged == b.exact and (b.feasible <= b.converged)
        if b.converged:
            assert oracle.error(list(b.q.values()), R, p)[0] <= 1e-9
    fast = drillrivet.solve_pose(R, p, machine=str(f), all_branches=False)
    assert oracle.error(list(fast.q.values()), R, p)[0] <= 1e-9
    batch = drillrivet.solve_pose_batch(np.array([R] * 3), np.array([p] * 3), machine=str(f), current=cur)
    assert batch.ok.all()
    assert max(oracle.error(v, R, p)[0] for v in batch.q) <= 1e-9


def test_solve_drilling_on_a_calibrated_robot_puts_the_drill_on_the_hole(tmp_path):
    f, robot, oracle = _cal_robot(tmp_path)
    R, p = oracle.fk(np.radians([10, 20, 30, 40, 50, 60]))
    d = drillrivet.solve_drilling(p, R[:, 2], machine=str(f), criterion="margin")
    Rq, pq = oracle.fk(list(d.q.values()))
    assert np.linalg.norm(pq - p) <= 1e-9 and np.linalg.norm(Rq[:, 2] - R[:, 2]) <= 1e-11


# -- fault injection --------------------------------------------------------------------------------
def test_a_branch_newton_cannot_take_to_the_exact_model_is_flagged_not_returned():
    """A deviation of 100 mm / 100 mrad: on some poses the nominal closed form has an exact
    answer for a branch the identified robot does not have: Newton stalls; the branch is flagged
    (converged False, least squares, not feasible), and an independent local least-squares
    search from the same seed also ends far from the pose (the failure is genuine)."""
    from scipy.optimize import least_squares

    nom = load_robot("irb6640")
    tilt, off = np.zeros((6, 2)), np.zeros((6, 3))
    off[2], tilt[4] = [0, 0, -100], [100, 0]
    robot = with_deviations(nom, {"A3": {"point_offset_mm": [0, 0, -100]}, "A5": {"axis_tilt_mrad": [100, 0]}})
    oracle = _oracle_of(nom, tilt, off, np.zeros(3))
    rng = np.random.default_rng(5)
    q = rng.uniform(robot.lower, robot.upper, (60, 6))
    poses = [oracle.fk(v) for v in q]
    R = np.array([a for a, _ in poses])
    p = np.array([b for _, b in poses])
    sol = solve_calibrated(robot, R, p)
    failed = np.argwhere(~sol.converged & ~sol.seed_ls)       # nominal exact, exact model not reached
    assert len(failed) >= 3
    for i, b in failed[:3]:
        assert sol.res_mm[i, b] > 1.0
        def resid(x, i=i):
            Rq, pq = oracle.fk(x)
            return np.concatenate([pq - p[i], 1000.0 * (Rq - R[i]).ravel()])
        ls = least_squares(resid, sol.seed[i, b], xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=2000)
        assert oracle.error(ls.x, R[i], p[i])[0] > 1.0
        # solve_pose shows the branch as not reached, never feasible; the converged ones verify
        ps = rt.solve_pose(R[i], p[i], robot) if sol.converged[i].any() else None
        if ps is not None:
            br = ps.branches[b]
            assert not br.converged and br.least_squares and not br.feasible
            assert br.residual_mm > 1.0 and any("not reached" in r for r in br.reasons)
            assert oracle.error(list(ps.q.values()), R[i], p[i])[0] <= 1e-9
    # the nominal arm stretched out: the identified upper arm is 100 mm shorter, so no branch
    # reaches the pose on the exact model: a typed error, not an answer
    q_str = np.array([0.0, 0.0, -math.atan2(1142.5, 200.0), 0.0, 0.0, 0.0])
    R0, p0 = forward_pose(nom, q_str)
    far = solve_calibrated(robot, R0[None], p0[None])
    assert not far.converged.any() and (far.res_mm > 50).all()
    with pytest.raises(InvalidTargetError, match="out of reach"):
        rt.solve_pose(R0, p0, robot)


# -- Drake on the identified plant ---------------------------------------------------------------
def test_drake_on_the_identified_robot_agrees_with_the_calibrated_solutions(tmp_path):
    """Drake's InverseKinematics on the identified plant (built from the exact H, P), from each
    feasible branch perturbed and from the zero pose: every Drake solution equals one
    calibrated branch (drillrivet.application.robot_crosscheck.robot_crosscheck's matching, 1e-5 deg)."""
    from drillrivet.application.robot_crosscheck import robot_crosscheck

    f, robot, _ = _cal_robot(tmp_path)
    rep = robot_crosscheck(6, 1, robot)
    assert rep.solves >= 6 and rep.failures == 0 and rep.generating_missed == 0, rep.failure_reasons
    assert rep.max_abs_diff_deg < 1e-5


def test_deviations_beside_a_urdf_and_a_calibrated_ur5_solved(tmp_path):
    """A URDF plus a task YAML with deviations: the same identified robot as with_deviations of
    the plain one; a pose of the calibrated UR5 (three parallel axes) solved on the exact model."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parents[1] / "models"))    # alone too, not only in the suite
    from test_robot_model import UR5_DH, _urdf_of

    (tmp_path / "ur5.urdf").write_text(_urdf_of(UR5_DH))
    task = "kind: robot\nname: ur5u\nurdf: ur5.urdf\ntip_link: l7\nlimits: {J1: [-170, 170]}\n"
    (tmp_path / "plain.yaml").write_text(task)
    (tmp_path / "cal.yaml").write_text(task + "deviations:\n  J2: {axis_tilt_mrad: [0.2, 0.1], "
                                       "point_offset_mm: [0.1, -0.1, 0.2]}\n  J4: {axis_tilt_mrad: [-0.3, 0]}\n")
    plain, cal = load_robot(tmp_path / "plain.yaml"), load_robot(tmp_path / "cal.yaml")
    ref = with_deviations(plain, {"J2": {"axis_tilt_mrad": [0.2, 0.1], "point_offset_mm": [0.1, -0.1, 0.2]},
                                  "J4": {"axis_tilt_mrad": [-0.3, 0]}})
    np.testing.assert_array_equal(cal.H, ref.H)
    np.testing.assert_array_equal(cal.P, ref.P)
    tilt, off = np.zeros((6, 2)), np.zeros((6, 3))
    tilt[1], off[1], tilt[3] = [0.2, 0.1], [0.1, -0.1, 0.2], [-0.3, 0]
    oracle = _oracle_of(plain, tilt, off, np.zeros(3))
    q = np.radians([20, -60, 70, -30, 40, 50])
    R, p = oracle.fk(q)
    sol = drillrivet.solve_pose(R, p, machine=cal, current=dict(zip(cal.joints, np.degrees(q))))
    np.testing.assert_allclose(_wrap(np.array(list(sol.q.values())) - q), 0, atol=1e-9)
    assert oracle.error(list(sol.q.values()), R, p)[0] <= 1e-9


def test_chain_keeps_an_axis_tilted_below_the_rounding_of_its_main_component():
    """A 3e-11 rad tilt rounds |h_k| to exactly 1.0 but leaves 3e-11 in the other components:
    the Newton chain must keep them (it once snapped such an axis to the coordinate axis, and
    converged answers were 1e-8 mm off on the true model)."""
    import dataclasses

    from drillrivet.models.robot import forward_pose, load_robot
    from drillrivet.runtime.robot_jacobian import chain, fk_jac

    base = load_robot("irb6640")
    H = np.array(base.H, float)
    H[1] = H[1] + np.array([3e-11, 0.0, 0.0]) * (1 if H[1][0] == 0 else 0) + np.array([0.0, 0.0, 3e-11])
    H[1] /= np.linalg.norm(H[1])
    assert abs(np.abs(H[1]).max() - 1.0) < 1e-15 and np.count_nonzero(H[1]) > 1
    robot = dataclasses.replace(base, H=H)
    q = np.radians([[10.0, 20.0, 30.0, 40.0, 50.0, 60.0]])
    _, p, _ = fk_jac(chain(robot), q, False)
    _, p0 = forward_pose(robot, q[0])
    assert np.abs(p[0] - p0).max() < 1e-11
