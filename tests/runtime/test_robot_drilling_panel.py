"""A panel of holes (issue 21): the dynamic programme against a brute force written here, the
hole-by-hole choice, per-hole status; a drill axis coaxial with the last joint against the sweep.

The brute force enumerates every sequence of admissible candidates of a small panel (coarse
roll grid) and evaluates the programme's objective with this file's own formula: the
range-normalised joint motion (2 pi-wrapped for a joint whose range is 2 pi or more) plus the
weight times the relative criterion excess. The candidates come from ``solve_drilling``'s table
(a separate path: one sweep per hole).
"""

import itertools
import math

import numpy as np
import pytest

from _drilling_setup import K_DIAG, offset_robot
from _robot_oracle import robot_fk
from drillrivet.foundation.errors import InvalidTargetError, OptionError
from drillrivet.models.robot import load_robot
from drillrivet.runtime.drilling import solve_drilling
from drillrivet.runtime.drilling_panel import joint_motion, solve_drilling_panel
from drillrivet.runtime.drilling_sweep import coaxial

# a spindle on A6's axis (coaxial; the offset end effector: _drilling_setup)
R_COAX = np.column_stack([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


def _holes(robot, n, seed):
    rng = np.random.default_rng(seed)
    P, N = [], []
    for _ in range(n):
        q = rng.uniform(robot.lower * 0.5, robot.upper * 0.5)
        R, p = robot_fk(robot, q)
        P.append(p)
        N.append(R[:, 2])
    return np.array(P), np.array(N)


def _objective(robot, Q, values, best, weight):
    span = np.where(np.isfinite(robot.upper - robot.lower), robot.upper - robot.lower, 2 * math.pi)
    free = span >= 2 * math.pi - 1e-12
    total = 0.0
    for a, b in zip(Q, Q[1:]):
        d = b - a
        d = np.where(free, (d + math.pi) % (2 * math.pi) - math.pi, d)
        total += float(np.sum(np.abs(d) / span))
    return total + weight * float(np.sum((np.asarray(values) - best) / np.abs(best)))


@pytest.mark.parametrize("weight", [0.0, 0.3])
def test_programme_equals_brute_force(weight):
    robot = offset_robot()
    P, N = _holes(robot, 3, seed=4)
    step = 45.0
    cands = []
    for p, n in zip(P, N):
        c = solve_drilling(p, n, robot, stiffness=K_DIAG, roll_step_deg=step, refine=False).candidates
        ok = c["feasible"]
        cands.append((c["q"][ok], c["value"][ok]))
    best = [v.min() for _, v in cands]
    brute = math.inf
    for combo in itertools.product(*[range(len(v)) for _, v in cands]):
        Q = np.array([cands[h][0][i] for h, i in enumerate(combo)])
        vals = np.array([cands[h][1][i] for h, i in enumerate(combo)])
        brute = min(brute, _objective(robot, Q, vals, np.array(best), weight))
    sol = solve_drilling_panel(P, N, robot, stiffness=K_DIAG, roll_step_deg=step, weight=weight)
    assert sol.ok.all()
    got = _objective(robot, sol.q, sol.value, np.array(best), weight)
    assert got == pytest.approx(brute, rel=1e-9, abs=1e-12)
    for i in range(3):          # the chosen joints put the TCP on the hole, the drill axis along n
        R, p = robot_fk(robot, sol.q[i])
        assert np.linalg.norm(p - P[i]) < 1e-8 and np.linalg.norm(R[:, 2] - N[i]) < 1e-10


def test_programme_moves_less_than_the_hole_by_hole_choice():
    robot = offset_robot()
    P, N = _holes(robot, 12, seed=5)
    order = np.argsort(P[:, 1])
    P, N = P[order], N[order]
    dp = solve_drilling_panel(P, N, robot, stiffness=K_DIAG, weight=0.1)
    hole = solve_drilling_panel(P, N, robot, stiffness=K_DIAG, method="hole")
    each = np.array([list(solve_drilling(p, n, robot, stiffness=K_DIAG).q.values()) for p, n in zip(P, N)])
    assert dp.total_motion <= hole.total_motion + 1e-12
    assert dp.total_motion == pytest.approx(float(joint_motion(robot, dp.q).sum()))
    assert hole.value == pytest.approx([solve_drilling(p, n, robot, stiffness=K_DIAG, roll_step_deg=5,
                                                       refine=False).value for p, n in zip(P, N)])
    assert joint_motion(robot, each).sum() > 0
    # weight 0: the least motion; a large weight: each hole's best
    w0 = solve_drilling_panel(P, N, robot, stiffness=K_DIAG, weight=0.0)
    assert w0.total_motion <= dp.total_motion + 1e-12
    big = solve_drilling_panel(P, N, robot, stiffness=K_DIAG, weight=1e9)
    assert big.value == pytest.approx(hole.value, rel=1e-12)


def test_panel_status_per_hole_and_errors():
    robot = offset_robot()
    P, N = _holes(robot, 4, seed=6)
    P[1] = [9000.0, 0.0, 0.0]
    N[2] = [0.0, 0.0, 2.0]
    sol = solve_drilling_panel(P, N, robot, criterion="margin", errors="mask", start=10)
    assert sol.ok.tolist() == [True, False, False, True]
    assert "out of reach" in sol.status[1] and "unit" in sol.status[2] and sol.status[0] == "ok"
    assert np.isnan(sol.q[1]).all() and sol.branch[1] == 0
    with pytest.raises(InvalidTargetError) as e:
        solve_drilling_panel(P, N, robot, criterion="margin", start=10)
    assert e.value.index == 11
    with pytest.raises(OptionError, match="method"):
        solve_drilling_panel(P, N, robot, criterion="margin", method="greedy")
    with pytest.raises(OptionError, match="weight"):
        solve_drilling_panel(P, N, robot, criterion="margin", weight=-1)


def test_coaxial_detected_within_the_stated_tolerance():
    nom = load_robot("irb6640")
    assert not coaxial(nom) and not coaxial(offset_robot())
    coax = nom.replace(R_NT=R_COAX, p_NT=np.array([150.0, 0.0, 0.0]))     # z_T along A6's x, TCP on it
    assert coaxial(coax)
    assert not coaxial(coax.replace(p_NT=np.array([150.0, 1e-6, 0.0])))   # 1e-6 mm off the axis
    tilt = R_COAX @ np.array([[1, 0, 0], [0, math.cos(1e-6), -math.sin(1e-6)], [0, math.sin(1e-6), math.cos(1e-6)]])
    assert not coaxial(coax.replace(R_NT=tilt))
    with pytest.raises(OptionError, match="direct"):
        solve_drilling([1500, 0, 1500], [1, 0, 0], nom, criterion="margin", direct=True)


@pytest.mark.parametrize("criterion", ["deflection", "margin", "manipulability", "singularity"])
def test_coaxial_direct_against_the_sweep(criterion):
    coax = load_robot("irb6640").replace(R_NT=R_COAX, p_NT=np.array([150.0, 0.0, 0.0]))
    P, N = _holes(coax, 5, seed=7)
    for p, n in zip(P, N):
        d = solve_drilling(p, n, coax, criterion=criterion, stiffness=K_DIAG)
        s = solve_drilling(p, n, coax, criterion=criterion, stiffness=K_DIAG, direct=False)
        assert d.direct and not s.direct and len(d.candidates["branch"]) == 8
        # the criterion does not depend on the roll but through the last joint (margin): the
        # direct answer is as good as the best of the 1-degree sweep with Brent
        assert d.value * (-1 if criterion != "deflection" else 1) <= \
            s.value * (-1 if criterion != "deflection" else 1) + 1e-9 * abs(s.value)
        if criterion != "margin":
            assert d.value == pytest.approx(s.value, rel=1e-9)
            # the same branch, or its wrist flip (the same arm, the same value: a tie)
            assert (d.branch - 1) // 2 == (s.branch - 1) // 2
            k = 5 if d.branch == s.branch else 3
            assert np.allclose(list(d.q.values())[:k], list(s.q.values())[:k], atol=1e-9)
        R, pp = robot_fk(coax, list(d.q.values()))
        assert np.linalg.norm(pp - p) < 1e-8 and np.linalg.norm(R[:, 2] - n) < 1e-10
        # the reported roll is the tool frame's: x_T = cos(psi) e1 + sin(psi) e2
        from drillrivet.foundation.rotations import tangent_basis
        e1, e2 = tangent_basis(n)
        psi = math.radians(d.roll_deg)
        assert np.linalg.norm(R[:, 0] - (math.cos(psi) * e1 + math.sin(psi) * e2)) < 1e-9


def test_panel_hole_by_hole_refined_is_solve_drilling():
    """The batched sweeps of the panel with method="hole", 1 degree and Brent give
    solve_drilling's answers (the joints up to 2 pi windings, which the panel keeps continuous)."""
    robot = offset_robot()
    P, N = _holes(robot, 6, seed=8)
    panel = solve_drilling_panel(P, N, robot, stiffness=K_DIAG, method="hole", roll_step_deg=1.0, refine=True)
    for i, (p, n) in enumerate(zip(P, N)):
        s = solve_drilling(p, n, robot, stiffness=K_DIAG)
        assert panel.value[i] == pytest.approx(s.value, rel=1e-12) and panel.branch[i] == s.branch
        d = panel.q[i] - np.array(list(s.q.values()))
        assert np.abs((d + math.pi) % (2 * math.pi) - math.pi).max() < 1e-12


@pytest.mark.parametrize("name", ["irb6640", "kr_quantec", "ur5"])
def test_sweep_windings_equal_the_runtime_windings(name):
    from drillrivet.runtime import drilling_sweep as sw
    from drillrivet.runtime.robot import _windings_k

    robot = load_robot(name)
    P, N = _holes(robot, 5, seed=9)
    rolls = np.radians(np.arange(0.0, 360.0, 3.0))
    for cur in (None, dict(zip(robot.joints, [30.0, 10.0, -20.0, 200.0, 40.0, -300.0]))):
        tk = sw.task(robot, criterion="margin", current=cur, margin_deg=0.0, min_sin_q5=0.05, stiffness=None,
                     thrust_n=200.0)
        R = sw.frames(N, rolls).reshape(-1, 3, 3)
        Q, _, _ = tk.mod.inverse_all(tk.c.params, R, np.repeat(P, len(rolls), axis=0))
        Q = np.asarray(Q, float)
        Q[0, 0, 0] = 4.0                      # a value beyond (-pi, pi) on a narrow joint: wound too
        assert np.array_equal(sw._windings(tk, Q), _windings_k(tk.c, Q, tk.cur_rad), equal_nan=True)
        Q[1, 0, 3], Q[2, 1, 5], Q[3, 2, 3] = 3.5, -4.0, np.nan    # beyond pi on the wide joints, a NaN
        assert np.array_equal(sw._windings(tk, Q), _windings_k(tk.c, Q, tk.cur_rad), equal_nan=True)


@pytest.mark.parametrize("criterion", ["deflection", "manipulability", "singularity"])
def test_wrist_flip_twins_share_the_value_computed_directly(criterion):
    """The sweep computes a wrist flip's twin's criterion once (spherical wrist, diagonal K):
    every admissible candidate's value equals the value computed on its own joints."""
    from drillrivet.runtime import drilling_sweep as sw

    robot = offset_robot()
    P, N = _holes(robot, 6, seed=10)
    rolls = np.radians(np.arange(0.0, 360.0, 2.0))
    for K in (K_DIAG, np.diag(K_DIAG) + 1e5 * (np.ones((6, 6)) - np.eye(6))):     # the full K: no shortcut
        tk = sw.task(robot, criterion=criterion, current=None, margin_deg=0.0, min_sin_q5=0.05,
                     stiffness=K if criterion == "deflection" else None, thrust_n=200.0)
        assert sw.twins(tk) == (criterion != "deflection" or np.ndim(K) == 1)
        s = sw.sweep(tk, P, N, rolls)
        idx = np.nonzero(s.ok)
        direct = sw.values(tk, s.Q[idx], N[idx[0]])
        assert np.allclose(s.value[idx], direct, rtol=1e-12, atol=0)


def test_panel_starts_near_current():
    """With current at one of the first hole's admissible candidates and weight 0, the
    programme's first hole is that candidate (no motion from current)."""
    robot = offset_robot()
    P, N = _holes(robot, 3, seed=11)
    c = solve_drilling(P[0], N[0], robot, criterion="margin", roll_step_deg=5.0, refine=False).candidates
    j = int(np.flatnonzero(c["feasible"])[len(np.flatnonzero(c["feasible"])) // 2])
    cur = dict(zip(robot.joints, np.degrees(c["q"][j]).tolist()))
    sol = solve_drilling_panel(P, N, robot, criterion="margin", current=cur, weight=0.0)
    assert sol.motion[0] == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(sol.q[0], c["q"][j], atol=1e-12)
    part = {k: v for k, v in list(cur.items())[:3]}          # only A1..A3 given: the others do not count
    sol = solve_drilling_panel(P, N, robot, criterion="margin", current=part, weight=0.0)
    assert sol.ok.all() and sol.motion[0] < 1e-12
