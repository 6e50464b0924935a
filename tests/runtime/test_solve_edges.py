"""Single-target IK (drillrivet.runtime.solve): target validation, current, the error of an
infeasible target, the result's data and the bare kernel -- behaviours mutation testing found
unchecked (issue 16). Each test says what it pins; the expected values are independent of the
code under test (formulas in the test, forward kinematics, the machine description).
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import drillrivet
from drillrivet.foundation.errors import InvalidTargetError, JointLimitError, NormalizedWarning
from drillrivet.models.machine import load_machine
from drillrivet.runtime import solve as rs
from drillrivet.runtime.fk import forward

EXAMPLE_P = [-3009.117, 533.120, 522.966]
EXAMPLE_N = [-0.0077771, -0.310949, 0.950395]
UNIT = np.array(EXAMPLE_N) / np.linalg.norm(EXAMPLE_N)
#: |n|^2 = 1.000002000001000126... > (1 + 1e-6)^2 exactly, yet its rounded |n| - 1 is 9.99999999918e-7
JUST_OUTSIDE = [0.5117800825975802, -0.7505709968478488, -0.41800278198624546]


def _error(P, O, **kw):
    with pytest.raises(InvalidTargetError) as e:
        rs.validate_targets(np.asarray(P, float), np.asarray(O, float), **kw)
    return e.value


# -- target validation --------------------------------------------------------------------------

def test_the_bad_normal_is_the_one_named_with_its_index_and_prefix():
    """validate_targets (reports) names the first bad row: "target i: " when there
    are several rows or an offset, no prefix for one row; ``index`` = row + offset."""
    one = _error([[0, 0, 0]], [[0, 0, 0.5]])
    assert str(one).startswith("normal has norm 0.5;") and one.index == 0
    two = _error([[0, 0, 0]] * 2, [UNIT, [0, 0, 0.5]])
    assert str(two).startswith("target 1: normal has norm 0.5;") and two.index == 1
    shifted = _error([[0, 0, 0]], [[0, 0, 0.5]], offset=1)
    assert str(shifted).startswith("target 1: normal has norm 0.5;") and shifted.index == 1
    alone = _error([[0, 0, 0]] * 2, [UNIT, [0, 0, 2.0]], batch=False)
    assert str(alone).startswith("normal has norm 2;") and alone.index == 1


def test_normal_on_the_tolerance_boundary_is_accepted_and_one_beyond_is_blamed():
    """0.999999 and 1.000001 as the user writes them (NORM_TOL = 1e-6, inclusive) are accepted and
    normalised; a normal whose exact |n|^2 exceeds (1 + 1e-6)^2 is refused, and it is the row
    blamed, not the unit normal before it (a bug: |n| - 1 rounds into the tolerance there, and
    the first row was named)."""
    P = np.zeros((3, 3))
    O = np.array([[0, 0, 1 - 1e-6], [0, 1 + 1e-6, 0], UNIT])
    got = rs.validate_targets(P, O)
    assert np.allclose(got, [[0, 0, 1], [0, 1, 0], UNIT], rtol=0, atol=1e-15)
    from fractions import Fraction as F
    assert sum(F(v) ** 2 for v in JUST_OUTSIDE) > (1 + F(1, 10 ** 6)) ** 2
    e = _error(np.zeros((5, 3)), [UNIT, [0, 0, 1 - 1e-6], [0, 1 + 1e-6, 0], JUST_OUTSIDE, [0, 0, 0.5]])
    assert e.index == 3 and str(e).startswith("target 3: normal has norm 1.000001;")


def test_normalize_accepts_up_to_its_tolerance_warns_and_returns_unit_normals():
    """normalize=True: normals within 1e-3 are divided by their norm (one warning naming the worst
    row, the offset counted, and how many were off); beyond 1e-3 the offending row is refused."""
    P = np.zeros((3, 3))
    O = np.array([UNIT, UNIT * (1 + 5e-4), [0, 0, 1 - 8e-4]])
    with pytest.warns(NormalizedWarning) as rec:
        got = rs.validate_targets(P, O, offset=3, batch=True, normalize=True)
    assert np.allclose(got, [UNIT, UNIT, [0, 0, 1]], rtol=0, atol=1e-15)
    msg = str(rec[0].message)
    assert msg.startswith("target 5: normal has norm 0.9992;") and "2 normal(s) normalised" in msg
    with pytest.warns(NormalizedWarning) as rec:
        rs.validate_targets(P[:1], O[1:2], normalize=True)
    assert str(rec[0].message).startswith("normal has norm 1.0005;")
    e = _error(P, [UNIT, UNIT * (1 + 5e-4), [0, 0, 0.5]], normalize=True)
    assert e.index == 2 and "norm 0.5; expected a unit vector (within 0.001)" in str(e)
    e = _error(P[:2], [UNIT, [0, 0, 2.0]], normalize=True)
    assert e.index == 1


def test_normalize_in_solve_points_the_warning_at_the_callers_line():
    """drillrivet.solve(normalize=True): the warning is attributed to the user's call (this file),
    and the solution is that of the unit normal (its normal has norm 1)."""
    with pytest.warns(NormalizedWarning) as rec:
        sol = drillrivet.solve(EXAMPLE_P, UNIT * (1 + 5e-4), normalize=True)
    assert rec[0].filename == __file__
    assert np.linalg.norm(sol.normal) == pytest.approx(1.0, abs=1e-15)
    ref = drillrivet.solve(EXAMPLE_P, UNIT)
    assert all(sol.axes[a] == pytest.approx(ref.axes[a], abs=1e-9) for a in ref.axes)


def test_runtime_solve_refuses_an_off_unit_normal_by_default_and_takes_keywords():
    """The runtime's own solve: normalize is off unless asked (1 + 1e-4 is refused), its arguments
    may be named, normalize only by name."""
    m = load_machine()
    with pytest.raises(InvalidTargetError, match="norm 1.0001"):
        rs.solve(EXAMPLE_P, UNIT * (1 + 1e-4), m)
    with pytest.raises(InvalidTargetError, match="norm 1.0001"):
        rs.solve_batch([EXAMPLE_P], [UNIT * (1 + 1e-4)], m)
    a = rs.solve(point=EXAMPLE_P, normal=EXAMPLE_N, machine=m)
    assert a.branch == 1 and a.axes["X"] == pytest.approx(-199.387, abs=5e-4)     # Table 1
    with pytest.raises(TypeError):
        rs.solve(EXAMPLE_P, EXAMPLE_N, m, None, True)


def test_mismatched_point_and_normal_counts_are_named():
    with pytest.raises(InvalidTargetError, match="^2 points but 4 normals$"):
        drillrivet.solve_batch([EXAMPLE_P] * 2, [EXAMPLE_N] * 4)


# -- the result ---------------------------------------------------------------------------------

def test_solution_keeps_its_own_copy_of_the_target_and_is_frozen():
    """Changing the caller's arrays after solve changes nothing; Solution and Branch are frozen."""
    P = np.array(EXAMPLE_P)
    sol = drillrivet.solve(P, np.array(EXAMPLE_N))
    P[:] = 0.0
    assert sol.point.tolist() == EXAMPLE_P
    with pytest.raises(dataclasses.FrozenInstanceError):
        sol.branch = -1
    with pytest.raises(dataclasses.FrozenInstanceError):
        sol.branches[0].feasible = False


def test_units_and_free_axis_follow_the_machine_description():
    """units: 'deg' for the revolute joints of the description, 'mm' for every other reported
    axis (to_dict's keys say it too); free_axis only at a singular direction."""
    m = load_machine()
    sol = drillrivet.solve(EXAMPLE_P, EXAMPLE_N, m)
    revolute = {j for j, jt in m.joints.items() if jt.type == "revolute"}
    assert revolute == {"A1", "A2", "B"}
    assert sol.units == {a: "deg" if a in revolute else "mm" for a in m.axes}
    assert set(sol.to_dict()["axes"]) == {f"{a}_{sol.units[a]}" for a in m.axes}
    assert sol.singular is False and sol.free_axis is None


def test_singular_direction_keeps_a_current_value_that_does_not_survive_radians(wide_machine):
    """At a singular direction every branch reports the free axis's current value exactly, also
    one whose degree -> radian -> degree trip is inexact (1.5 deg); without the free axis in
    current it is 0; the pose reaches the target (forward kinematics)."""
    assert math.degrees(math.radians(1.5)) != 1.5
    k = [0.0, 1.0, 0.0]                                # the B axis (y) of seed 000
    sol = drillrivet.solve(EXAMPLE_P, k, wide_machine, current={"B": 1.5})
    assert sol.singular and sol.free_axis == "B"
    assert [b.axes["B"] for b in sol.branches] == [1.5, 1.5] and sol.axes["B"] == 1.5
    assert np.allclose(forward(wide_machine, sol.q).point[0], EXAMPLE_P, atol=1e-6)
    other = drillrivet.solve(EXAMPLE_P, k, wide_machine, current={"X": 10.0})
    assert other.singular and other.axes["B"] == 0.0


# -- the error of an infeasible target ----------------------------------------------------------

def _limit_error(machine, **limits):
    with pytest.raises(JointLimitError) as e:
        drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine.with_limits(**limits))
    return e.value


@pytest.mark.parametrize("dx, rx, dy, ry, want", [
    (1.0, 100.0, 1.0, 1000.0, "X"),        # X 1 mm below its 100 mm range: 0.01 > 0.001
    (1.0, 1000.0, 1.0, 100.0, "Y2"),       # Y2 1 mm above its 100 mm range: 0.01 > 0.001
    (0.5, 1000.0, 0.001, 10.0, "X"),       # 5e-4 > 1e-4 (sub-millimetre excesses)
])
def test_most_violated_axis_is_the_largest_range_normalised_excess(machine, dx, rx, dy, ry, want):
    """The principal branch's X below its lower limit by dx (range rx) and Y2 above its upper
    limit by dy (range ry): the error names the one of larger excess / range, on branch +1 (the
    other branch is far outside A2's limits)."""
    q = drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine).q
    e = _limit_error(machine, X=(q["X"] + dx, q["X"] + dx + rx), Y2=(q["Y2"] - dy - ry, q["Y2"] - dy))
    excess = {"X": dx / rx, "Y2": dy / ry}
    assert max(excess, key=excess.get) == want
    assert e.axis == want and e.branch == 1
    assert not any(b.feasible for b in e.branches)


def test_virtual_axis_is_named_only_when_nothing_reported_is_violated(machine):
    """Seed 000's Z (virtual, realised by the columns) far outside [0, 10] mm: named when alone;
    with X 1 mm outside too, X is named although Z's excess is larger."""
    q = drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine).q
    assert "Z" not in machine.axes and not 0 <= q["Z"] <= 10
    assert _limit_error(machine, Z=(0.0, 10.0)).axis == "Z"
    e = _limit_error(machine, Z=(0.0, 10.0), X=(q["X"] + 1.0, q["X"] + 101.0))
    assert e.axis == "X" and e.branch == 1


# -- the bare kernel ----------------------------------------------------------------------------

def test_kernel_batch_over_several_chunks_reaches_every_target(machine, monkeypatch):
    """kernel_batch's rows (axes in INTO_OUTPUTS order, s = +1 by default) put the tool on every
    target (forward kinematics), across chunk boundaries (CHUNK made 4 for a 10-row batch), into
    a caller's buffer (filled, its transpose returned) or a fresh array; s = -1 is the other
    branch."""
    from drillrivet.generated import seed000_gantry as gen

    monkeypatch.setattr(rs, "CHUNK", 4)
    rng = np.random.default_rng(16)
    O = UNIT + rng.normal(scale=0.05, size=(10, 3))
    O /= np.linalg.norm(O, axis=1, keepdims=True)
    P = np.array(EXAMPLE_P) + rng.normal(scale=20.0, size=(10, 3))
    names = gen.INTO_OUTPUTS
    buf = np.full((len(names), 10), np.nan)
    for s, out in ((1, None), (1, buf), (-1, None)):
        got = rs.kernel_batch(P, O, machine, out=out) if s == 1 else rs.kernel_batch(P, O, machine, s=s)
        if out is not None:
            assert np.shares_memory(got, buf) and got.shape == (10, len(names))
        q = {a: got[:, k] for k, a in enumerate(names)}
        q["Z"] = q["Z1"]                                # the columns carry the bracket height Z
        pose = forward(machine, {j: q[j] for j in machine.joints})
        assert np.allclose(pose.point, P, atol=1e-6) and np.allclose(pose.normal, O, atol=1e-9)
        assert (np.cos(q["A2"]) > 0).all() == (s == 1)   # the principal root: |A2| < 90 deg


# -- a tilted machine: unreachable directions ---------------------------------------------------

#: derived on first use (~1.3 s): last in this file, so that a mutant killed before never pays it
NUTATING = Path(__file__).parents[1] / "data" / "nutating_table.yaml"


def test_unreachable_direction_names_the_rotary_axes_of_the_description():
    """-z on the nutating table: InvalidTargetError for the one target (index 0, as for a bad
    normal) naming its revolute joints, in the order of the description."""
    m = load_machine(NUTATING)
    revolute = [j for j, jt in m.joints.items() if jt.type == "revolute"]
    with pytest.raises(InvalidTargetError) as e:
        drillrivet.solve([0, 0, 0], [0, 0, -1.0], m)
    assert e.value.index == 0
    assert f"the rotary axes {', '.join(revolute)} cannot turn the tool axis" in str(e.value)
    assert revolute == ["B", "C"]
