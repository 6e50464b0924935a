"""Runtime solver: Table 1, branch selection under limits, typed errors, batch = single."""

import numpy as np
import pytest

from drillrivet import solve, solve_batch
from drillrivet.foundation.errors import DescriptionError, InvalidTargetError, JointLimitError, SingularNormalError
from drillrivet.runtime.fk import forward
from drillrivet.models.machine import AXES
from drillrivet.application.workspace import sample_targets


def test_table1_every_printed_digit(example):
    sol = solve(example.point, example.normal)
    assert sol.branch == 1
    for axis, (value, decimals) in example.table1.items():
        assert f"{round(sol.axes[axis], decimals):.{decimals}f}" == f"{value:.{decimals}f}", axis


def test_second_branch_is_pi_minus_A2_and_B_plus_pi(example, wide_machine):
    sol = solve(example.point, example.normal, wide_machine)
    b1, b2 = sol.branches
    assert b1.feasible and b2.feasible
    assert b2.axes["A2"] == pytest.approx(180 - b1.axes["A2"], abs=1e-9)
    # B + pi, as the 2 pi-equivalent nearest 0 inside the wide limits: -179.53 deg
    assert np.cos(np.radians(b2.axes["B"] - b1.axes["B"] - 180)) == pytest.approx(1, abs=1e-15)
    assert b2.axes["B"] == pytest.approx(b1.axes["B"] - 180, abs=1e-9)
    # both reach the same target (independent numeric FK)
    for b in (b1, b2):
        q = {j: (np.radians(b.axes[j]) if j in ("A1", "A2", "B") else b.axes.get(j)) for j in AXES}
        q["Z"] = b.axes["Z1"]  # columns Z1, Z2 stand on the B axis line
        q = {j: q[j] for j in wide_machine.joints}
        pose = forward(wide_machine, q)
        assert np.allclose(pose.point[0], example.point, atol=1e-9)
        assert np.allclose(pose.normal[0], sol.normal, atol=1e-12)
        assert np.allclose(pose.upper_tip[0], pose.lower_tip[0], atol=1e-9)


def test_default_limits_reject_second_branch_with_reasons(example):
    sol = solve(example.point, example.normal)
    b2 = sol.branches[1]
    assert not b2.feasible
    assert any(r.startswith("A2 = 161.884 deg outside [-35, 35] deg") for r in b2.reasons)
    assert any(r.startswith("B = -179.531 deg") for r in b2.reasons)   # B + pi, principal value


def test_nearest_to_current_decides_on_wide_machine(example, wide_machine):
    sol1 = solve(example.point, example.normal, wide_machine)
    b2 = sol1.branches[1]
    near2 = {k: v + 0.5 for k, v in b2.axes.items()}
    assert solve(example.point, example.normal, wide_machine, current=near2).branch == -1
    near1 = {k: v - 0.5 for k, v in sol1.branches[0].axes.items()}
    assert solve(example.point, example.normal, wide_machine, current=near1).branch == 1
    # without current: the principal branch
    assert sol1.branch == 1


def test_two_pi_equivalent_chosen_nearest_current(example, wide_machine):
    b2 = solve(example.point, example.normal, wide_machine).branches[1]
    assert b2.axes["A2"] == pytest.approx(161.8836, abs=1e-3)
    cur = dict(b2.axes, A2=b2.axes["A2"] - 360.0, A1=b2.axes["A1"] - 360.0)
    sol = solve(example.point, example.normal, wide_machine, current=cur)
    assert sol.branch == -1
    assert sol.axes["A2"] == pytest.approx(161.8836 - 360, abs=1e-3)   # -198.12 is inside [-200, 200]
    assert sol.axes["A1"] == pytest.approx(161.8836 - 360, abs=1e-3)


def test_no_feasible_branch_names_axis_value_and_limit(example, machine):
    tight = machine.with_limits(A2=(-10, 10), A1=(-10, 10))
    with pytest.raises(JointLimitError) as e:
        solve(example.point, example.normal, tight)
    assert e.value.axis == "A1" or e.value.axis == "A2"
    assert e.value.value == pytest.approx(18.1164, abs=1e-4)
    assert e.value.limits == (-10, 10)
    assert "18.1164 deg is outside its limits [-10, 10] deg" in str(e.value)


def test_derived_axis_limits_count(example, machine):
    """A POGO column out of range makes the branch infeasible even if the joints are fine."""
    tight = machine.with_limits(Z3=(-200, 300), Z4=(-200, 300))
    with pytest.raises(JointLimitError) as e:
        solve(example.point, example.normal, tight)
    assert e.value.axis == "Z3"


@pytest.mark.parametrize("normal, err, match", [
    ([0, 1, 0], SingularNormalError, "parallel to the B axis"),
    ([0, -1, 0], SingularNormalError, "parallel to the B axis"),
    ([1e-12, 1, 0], SingularNormalError, "B is"),
    ([0, 0, 0], InvalidTargetError, "zero vector"),
    ([np.nan, 0, 1], InvalidTargetError, "non-finite"),
    ([np.inf, 0, 1], InvalidTargetError, "non-finite"),
    ([0, 0, 0.5], InvalidTargetError, "norm 0.5"),
    ([0, 0, 1.00001], InvalidTargetError, "norm 1.00001"),
    ([0, 1], InvalidTargetError, "3 components"),
])
def test_bad_normals(example, normal, err, match):
    with pytest.raises(err, match=match):
        solve(example.point, normal)


def test_bad_points(example):
    with pytest.raises(InvalidTargetError, match="non-finite"):
        solve([np.nan, 0, 0], example.normal)
    with pytest.raises(InvalidTargetError, match="3 components"):
        solve([1, 2], example.normal)


def test_nearly_unit_normal_is_normalised(example):
    n = np.array(example.normal) / np.linalg.norm(example.normal)
    a = solve(example.point, n * (1 + 9e-7))
    b = solve(example.point, n)
    assert all(a.axes[k] == pytest.approx(b.axes[k], abs=1e-12) for k in AXES)


def test_bad_current(example):
    with pytest.raises(InvalidTargetError, match="unknown axis 'Q'"):
        solve(example.point, example.normal, current={"Q": 1})
    with pytest.raises(InvalidTargetError, match="axis X is not finite"):
        solve(example.point, example.normal, current={"X": float("nan")})


def test_incompatible_machine_is_a_typed_error(machine, example):
    raw = machine.to_dict()
    raw["points"] = dict(raw["points"], P_A1=[630.35, 106.23, 2524.891])
    from drillrivet.models.machine import machine_from_dict
    with pytest.raises(DescriptionError, match="coaxial"):
        solve(example.point, example.normal, machine_from_dict(raw))
    raw = machine.to_dict()
    raw["joints"] = dict(raw["joints"], A2=dict(raw["joints"]["A2"], axis=[0, 1, 0]))
    # another structure is derived on first use; this one is outside the class
    with pytest.raises(DescriptionError, match="revolute axes A2 and B are parallel"):
        solve(example.point, example.normal, machine_from_dict(raw))


def test_batch_equals_single_with_same_rules(wide_machine, rng):
    P, O, _ = sample_targets(wide_machine, 300, rng)
    cur = {"A2": 150.0, "B": 170.0}
    batch = solve_batch(P, O, wide_machine, current=cur)
    for i in range(0, 300, 7):
        single = solve(P[i], O[i], wide_machine, current=cur)
        assert single.branch == batch.branch[i]
        for a in AXES:
            assert single.axes[a] == pytest.approx(batch.axes[a][i], abs=1e-9)
    assert set(np.unique(batch.branch)) <= {1, -1}


def test_batch_error_names_the_target(machine, example):
    P = np.tile(example.point, (5, 1))
    O = np.tile(example.normal, (5, 1))
    O[3] = [0, 1, 0]
    with pytest.raises(SingularNormalError) as e:
        solve_batch(P, O, machine)
    assert e.value.index == 3 and "target 3" in str(e.value)
    O[3] = example.normal
    P[2] = P[2] + [0, 0, 5000]
    with pytest.raises(JointLimitError) as e:
        solve_batch(P, O, machine)
    assert e.value.index == 2


def test_rejected_rotary_value_is_reported_as_computed(example):
    """A rotary axis outside its limits is reported at its principal value, not a wrapped one."""
    a = np.radians(100)
    with pytest.raises(JointLimitError) as e:
        solve(example.point, [0, -np.sin(a), np.cos(a)])
    reasons = [r for b in e.value.branches for r in b.reasons]
    assert "A2 = 100 deg outside [-35, 35] deg" in reasons       # branch -1: pi - 80 deg
    assert "A2 = 80 deg outside [-35, 35] deg" in reasons        # branch +1


def test_kernel_outputs_are_in_axes_order():
    from drillrivet.generated import seed000_gantry as closed_form
    from drillrivet.models.machine import AXES
    # the axes, then the other outputs solve_batch checks (the bracket height Z the columns carry)
    assert closed_form.INTO_OUTPUTS == AXES + ("Z",)
