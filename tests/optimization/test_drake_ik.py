"""Drake's InverseKinematics program: accuracy, solver, branches, 'none found', bad input."""

import math

import numpy as np
import pytest

from drillrivet.application.crosscheck import wide_limits
from drillrivet.foundation.errors import InvalidTargetError, JointLimitError
from drillrivet.application.api import solve
from drillrivet.runtime.fk import forward
from drillrivet.optimization import ik_program as dik
from drillrivet.optimization import ik_starts
from drillrivet.optimization.targets import sample_targets

ROTARY = ("A1", "A2", "B")


def _max_diff(machine, a, b):
    return max(abs((a[k] - b[k] + 180) % 360 - 180) if k in ROTARY else abs(a[k] - b[k])
               for k in machine.axes)


def _joints(machine, q):
    return {j: q[j] for j in machine.joints if j in q}


def _branch(sol):
    """Seed 000's closed-form branch label of a Drake solution: +1 if cos A2 > 0."""
    return 1 if math.cos(sol.values["A2"]) > 0 else -1


def test_example_seeded_and_from_zero_pose(machine, example):
    cf = solve(example.point, example.normal, machine)
    mp = dik.machine_plant(machine, "serial")
    rng = np.random.default_rng(7)
    starts = {"perturbed": ik_starts.perturbed_q(mp, _joints(machine, cf.q), rng, 50, 5),
              "zero pose": mp.positions({})}
    for label, q0 in starts.items():
        s = dik.solve_ik(example.point, example.normal, plant=mp, guess_q=q0)
        assert s.success, (label, s.reason)
        assert s.solver == "SNOPT"
        assert _branch(s) == 1
        assert _max_diff(machine, s.axes, cf.axes) < 1e-6, label
        # the published Table 1, at every printed digit
        for axis, (value, dec) in example.table1.items():
            assert f"{round(s.axes[axis], dec):.{dec}f}" == f"{value:.{dec}f}", (label, axis)
        r = s.residuals
        assert max(r.tool_angle_rad, r.opposed_angle_rad) < 1e-8
        assert max(r.tool_position_mm, r.opposed_position_mm) < 1e-6


def test_solution_meets_the_target_by_independent_fk(machine):
    t = sample_targets(machine, 10, seed=11)
    for P, n in zip(t.points, t.directions):
        s = dik.solve_ik(P, n, machine)
        assert s.success, s.reason
        pose = forward(machine, {j: s.values[j] for j in machine.joints})   # numpy PoE, not Drake
        assert np.allclose(pose.point[0], P, atol=1e-6)
        assert np.allclose(pose.normal[0], n, atol=1e-8)
        assert np.allclose(pose.upper_tip[0], pose.lower_tip[0], atol=1e-6)
        assert np.allclose(pose.upper_axis[0], -pose.lower_axis[0], atol=1e-8)


def test_targets_come_from_drake_fk_of_the_drawn_joints(machine):
    t = sample_targets(machine, 8, seed=3)
    pose = forward(machine, {j: t.values[j] for j in machine.joints})      # numpy PoE
    assert np.allclose(pose.point, t.points, atol=1e-9)
    assert np.allclose(pose.normal, t.directions, atol=1e-12)
    assert np.allclose(pose.upper_tip, pose.lower_tip, atol=1e-6)         # dependents solved
    for c in machine.columns:
        assert np.allclose(pose.columns[c], t.values[c], atol=1e-9)
    for a in machine.axes:                                                  # inside the limits
        lo, hi = machine.limits(a)
        assert np.all((lo <= t.values[a]) & (t.values[a] <= hi)), a
    again = sample_targets(machine, 8, seed=3)
    assert np.array_equal(again.points, t.points)
    assert not np.allclose(sample_targets(machine, 8, seed=4).points, t.points)


def test_pogo_whole_machine_ik(machine, example):
    cf = solve(example.point, example.normal, machine)
    s = dik.solve_ik(example.point, example.normal, machine, bracket="pogo")
    assert s.success, s.reason
    assert s.residuals.loop_mm < 1e-6
    for c in ("Z1", "Z2", "Z3", "Z4"):          # read from the column joints
        assert abs(s.axes[c] - cf.axes[c]) < 1e-6
    assert _max_diff(machine, s.axes, cf.axes) < 1e-6


def test_both_branches_where_feasible(machine, example):
    wide = wide_limits(machine)
    cf = solve(example.point, example.normal, wide)
    feas = {b.branch: b.axes for b in cf.branches if b.feasible}
    assert set(feas) == {1, -1}
    guesses = [{k: (math.radians(v) if k in ROTARY else v) for k, v in a.items() if k in machine.joints}
               for a in feas.values()]
    bs = ik_starts.solve_branches(example.point, example.normal, wide, starts=0, guesses=guesses)
    assert {_branch(s) for s in bs.found} == {1, -1}, bs.message
    for s in bs.found:
        assert _max_diff(machine, s.axes, feas[_branch(s)]) < 1e-6
    # with the description's limits only the principal branch exists, and Drake agrees
    bs = ik_starts.solve_branches(example.point, example.normal, machine, starts=6, seed=3)
    assert {_branch(s) for s in bs.found} == {1} and len(bs.found) == 1


def test_multistart_without_closed_form_input_finds_the_second_branch(machine, example):
    wide = wide_limits(machine)
    cf = solve(example.point, example.normal, wide)
    bs = ik_starts.solve_branches(example.point, example.normal, wide, starts=12, seed=0)
    assert {_branch(s) for s in bs.found} == {1, -1}, bs.message
    for s in bs.found:
        ref = next(x.axes for x in cf.branches if x.branch == _branch(s))
        assert _max_diff(machine, s.axes, ref) < 1e-6


def test_says_when_it_found_none(machine, example):
    # A2 would have to be 50 deg (limits +-35): the closed form rejects both branches ...
    n = np.array([0.0, -math.sin(math.radians(50)), math.cos(math.radians(50))])
    with pytest.raises(JointLimitError):
        solve(example.point, n, machine)
    # ... and Drake, with the same limits, finds nothing and says so
    bs = ik_starts.solve_branches(example.point, n, machine, starts=4, seed=0)
    assert bs.none_found
    assert "no solution" in bs.message and "4 starts" in bs.message
    s = dik.solve_ik(example.point, n, machine)
    assert not s.success and s.reason
    # a point far outside the workspace
    s = dik.solve_ik([1e5, 0, 0], [0, 0, 1], machine)
    assert not s.success and s.reason


@pytest.mark.parametrize("point,normal", [
    ([0, 0], [0, 0, 1]),
    ([0, 0, float("nan")], [0, 0, 1]),
    ([0, 0, 0], [0, 0, 2]),
    ([0, 0, 0], [0, 0, 0]),
])
def test_bad_input_is_a_typed_error(machine, point, normal):
    with pytest.raises(InvalidTargetError):
        dik.solve_ik(point, normal, machine)


def test_residuals_detect_a_wrong_configuration(machine, example):
    cf = solve(example.point, example.normal, machine)
    mp = dik.machine_plant(machine, "serial")
    q = mp.positions(_joints(machine, cf.q))
    r = dik.residuals(mp, q, example.point, cf.normal)
    assert r.ok()
    q2 = q.copy()
    q2[mp.start("A1")] += 1e-6
    r2 = dik.residuals(mp, q2, example.point, cf.normal)
    assert not r2.ok()
    assert r2.opposed_angle_rad == pytest.approx(1e-6, rel=1e-6)
    assert r2.opposed_position_mm == pytest.approx(1e-6 * machine.lengths["l_T1"], rel=1e-5)


def test_formulation_choice_is_measured(machine):
    """The chosen formulation reaches ~1e-8 rad; an angle-between-vectors constraint does not."""
    t = sample_targets(machine, 15, seed=5)
    targets = [(P, n, solve(P, n, machine).q) for P, n in zip(t.points, t.directions)]
    study = ik_starts.formulation_study(targets, seed=5, machine=machine)
    chosen = study["cost"]
    assert chosen["accepted"] == 15
    assert chosen["max_axis_error_rad"] < 1e-8
    assert chosen["max_abs_diff"] < 1e-6
    assert study["angle"]["max_axis_error_rad"] > 1e-7
    assert study["angle"]["accepted"] < 15


def _ill_conditioned(tmp_path):
    """Random machine 27 of the measured-geometry study: tool-tool, its tool axis 1 mrad from
    the last rotary axis (the task's conditioning ~1e-3 everywhere)."""
    from drillrivet.models.machine import load_machine
    from tests.random_machines import write
    from tests.symbolic.test_measured_geometry import _random_desc
    desc = _random_desc(27, np.random.default_rng(127))
    return load_machine(write(desc, tmp_path / "m27.yaml"))


def test_refine_ends_on_the_task_where_snopt_stopped_short(tmp_path):
    """ik_program.refine (scipy trf on the cost's residuals): from SNOPT's kind of stop (every
    joint right but the ill-conditioned R2, 1e-4 rad off) onto the target to the acceptance;
    at the solution its residual vector is 0; where a bound holds the joint off the solution,
    it is not accepted (negative control)."""
    m = _ill_conditioned(tmp_path)
    mp = dik.machine_plant(m, "serial")
    rng = np.random.default_rng(5)
    q = mp.positions({j: float(rng.uniform(-1, 1)) * (100.0 if j in "XYZ" else 1.0) for j in m.joints})
    P, n = mp.tool_in_work(q)
    assert np.abs(dik._task_points(mp, q, P, n)).max() < 1e-9
    i = mp.start("R2")
    q0 = q.copy()
    q0[i] += 1e-4
    assert not dik.residuals(mp, q0, P, n).ok()
    q1, status = dik.refine(mp, q0, P, n)
    r = dik.residuals(mp, q1, P, n)
    assert r.ok() and r.tool_position_mm < 1e-9 and "trf" in status, r
    # control: a point 3e5 mm away, beyond the prismatic limits (1e5 mm): trf stops on a bound,
    # and the answer is not accepted
    q2, _ = dik.refine(mp, q0, P + np.array([3e5, 0.0, 0.0]), n)
    assert not dik.residuals(mp, q2, P + np.array([3e5, 0.0, 0.0]), n).ok()


def test_targets_of_a_machine_conditioned_1e_3_everywhere(tmp_path):
    """Random machine 3 (its tool axis 1 mrad from R2): every configuration is below the absolute
    threshold (1e-2), so sampling used to find none; the threshold relative to the machine's best
    conditioning (~1e-3) gives targets (MIN_CONDITIONING * best / SCALE_REF: 1/50 of its best away from singular)."""
    from drillrivet.models.machine import load_machine
    from drillrivet.optimization import ik_dependents
    from drillrivet.optimization import targets as tg
    from tests.random_machines import write
    from tests.symbolic.test_measured_geometry import _random_desc
    m = load_machine(write(_random_desc(3, np.random.default_rng(103)), tmp_path / "m3.yaml"))
    t = sample_targets(m, 5, seed=0)
    mp = dik.machine_plant(m, "serial")
    conds = [ik_dependents.task_conditioning(mp, mp.positions({j: t.values[j][k] for j in m.joints}))
             for k in range(5)]
    assert max(conds) < tg.MIN_CONDITIONING            # all below the absolute threshold
    assert min(conds) > 1e-5
