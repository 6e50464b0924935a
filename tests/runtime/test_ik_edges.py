"""Behaviours of branch selection and limits that mutation testing found unchecked (issue 16).

Each test names the behaviour it pins; each fails on the mutant listed in its docstring.
"""

import math

import numpy as np
import pytest

import drillrivet
from drillrivet.foundation.errors import InvalidTargetError, JointLimitError

EXAMPLE_P = [-3009.117, 533.120, 522.966]
EXAMPLE_N = [-0.0077771, -0.310949, 0.950395]


def _both_feasible(wide_machine):
    sol = drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine=wide_machine)
    assert all(b.feasible for b in sol.branches)
    return sol


def test_tie_in_selection_cost_goes_to_principal_branch_single(wide_machine):
    """Y1 is equal on both branches, so current={'Y1': v} ties exactly (mutant: `<=` in the
    preference picks branch -1)."""
    sol = _both_feasible(wide_machine)
    b1, b2 = sol.branches
    assert b1.axes["Y1"] == pytest.approx(b2.axes["Y1"], abs=1e-9)
    for y1 in (0.0, b1.axes["Y1"], 500.0):
        assert drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine=wide_machine,
                                current={"Y1": y1}).branch == 1


def test_tie_in_selection_cost_goes_to_principal_branch_batch(wide_machine):
    P = np.tile(EXAMPLE_P, (5, 1))
    N = np.tile(EXAMPLE_N, (5, 1))
    out = drillrivet.solve_batch(P, N, machine=wide_machine, current={"Y1": 0.0})
    assert out.branch.tolist() == [1] * 5


@pytest.mark.parametrize("side", ["lower", "upper"])
@pytest.mark.parametrize("axis", ["X", "Y2", "Z3", "Z5"])
def test_limits_are_inclusive(machine, axis, side):
    """A solved axis exactly on its limit stays feasible, single and batch (mutant: `<=` or
    `>=` in the limit check). Linear axes: mm in the file and inside, so the limit equals the
    solved value to the bit."""
    v = drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine=machine).q[axis]
    tight = machine.with_limits(**{axis: (v, v + 10.0) if side == "lower" else (v - 10.0, v)})
    assert tight.limits(axis)[0 if side == "lower" else 1] == v
    sol = drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine=tight)
    assert sol.branch == 1 and sol.branches[0].feasible and sol.q[axis] == v
    batch = drillrivet.solve_batch([EXAMPLE_P] * 3, [EXAMPLE_N] * 3, machine=tight)
    assert batch.branch.tolist() == [1, 1, 1]
    # with current every row takes the general path (the runtime's evaluate_branch on arrays)
    general = drillrivet.solve_batch([EXAMPLE_P] * 3, [EXAMPLE_N] * 3, machine=tight,
                                     current={"Y1": sol.axes["Y1"]})
    assert general.branch.tolist() == [1, 1, 1] and general.q[axis].tolist() == [v] * 3


def test_limit_just_inside_and_outside(machine):
    """The exact-limit test above is meaningful: a limit 1e-6 mm tighter rejects."""
    sol = drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine=machine)
    x = sol.axes["X"]
    with pytest.raises(JointLimitError) as e:
        drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine=machine.with_limits(X=(x + 1e-6, 0.0)))
    assert e.value.axis == "X"


def test_selection_cost_is_range_normalised(wide_machine):
    """A current where raw distance and range-normalised distance prefer different branches
    (mutant: the division by hi - lo removed). X differs between the branches by thousands of
    mm, A2 by ~144 deg; weighted by their ranges (40 000 mm, 400 deg) A2 dominates."""
    tight = wide_machine.with_limits(A2=(-200.0, 200.0), X=(-20000.0, 20000.0))
    sol = drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine=tight)
    b1, b2 = sol.branches
    # current: X at branch 1's value + 30 % of the X gap toward branch 2, A2 at branch 2's value
    cur = {"X": b1.axes["X"] + 0.3 * (b2.axes["X"] - b1.axes["X"]), "A2": b2.axes["A2"]}
    raw = [sum((b.axes[a] - cur[a]) ** 2 for a in cur) for b in (b1, b2)]
    rng = {"X": 40000.0, "A2": 400.0}
    norm = [sum(((b.axes[a] - cur[a]) / rng[a]) ** 2 for a in cur) for b in (b1, b2)]
    assert np.argmin(raw) == 0 and np.argmin(norm) == 1          # the two metrics disagree
    assert drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine=tight, current=cur).branch == -1
    out = drillrivet.solve_batch([EXAMPLE_P], [EXAMPLE_N], machine=tight, current=cur)
    assert out.branch.tolist() == [-1]


def test_solve_refuses_several_targets():
    """solve() given two targets raises instead of silently solving the first."""
    with pytest.raises(InvalidTargetError, match="solve_batch"):
        drillrivet.solve([EXAMPLE_P, EXAMPLE_P], [EXAMPLE_N, EXAMPLE_N])


def test_batch_error_reports_rotary_values_in_principal_range(machine):
    """A batch's JointLimitError gives A2 = -80 deg, not its 2 pi-equivalent 280 deg."""
    a = math.radians(-80.0)
    # a normal whose principal A2 is -80 deg: A2 = atan2(-dy, sqrt(dx^2 + dz^2))
    n = [0.0, -math.sin(a), math.cos(a)]
    P = np.array([EXAMPLE_P, EXAMPLE_P])
    N = np.array([EXAMPLE_N, n])
    with pytest.raises(JointLimitError) as e:
        drillrivet.solve_batch(P, N, machine=machine)
    assert e.value.index == 1
    reasons = " ".join(r for b in e.value.branches for r in b.reasons)
    assert "A2 = -80 deg" in reasons
    assert "280" not in reasons


def test_rotary_wrap_keeps_an_equivalent_exactly_on_the_upper_limit():
    """Rotary limits are inclusive for the 2 pi-equivalent too: v = hi - 2 pi wraps to hi
    exactly, inside [lo, hi] (mutant: `<` for `<=` returns v, outside)."""
    from drillrivet.runtime.branches import equivalent

    lo, hi = -1.0, 1.0
    for v in (hi - 2 * math.pi, hi + 2 * math.pi):
        assert lo + (v - lo) % (2 * math.pi) == hi          # the wrap lands on the limit exactly
        assert equivalent(v, lo, hi, None) == hi
        assert equivalent(np.array([v, 0.5]), lo, hi, None).tolist() == [hi, 0.5]


def test_singular_tolerance_is_strict(machine):
    """A direction exactly SINGULAR_TOL off the free axis is regular, one just inside is singular
    (the documented "|O x k| below this")."""
    from drillrivet.runtime.branches import SINGULAR_TOL, singular_mask
    from drillrivet.runtime.modules import kinematics

    kin = kinematics(machine)
    k = np.asarray(kin.free_vector, float)
    off = np.cross(k, [0.0, 0.0, 1.0]) if abs(k[2]) < 0.5 else np.cross(k, [1.0, 0.0, 0.0])
    off /= np.linalg.norm(off)
    O = np.array([k + SINGULAR_TOL * off, k + 0.5 * SINGULAR_TOL * off, k])
    c = np.cross(O, k)
    assert float(c[0] @ c[0]) == SINGULAR_TOL ** 2          # exactly on the tolerance
    assert singular_mask(kin, O).tolist() == [False, True, True]


def test_singular_direction_keeps_the_free_axis_at_zero_or_current(wide_machine):
    """Along the free axis (B's, y) the free axis is not solved: 0 without current, the current
    value with it, single and batch; the pose still reaches the target (forward kinematics)."""
    from drillrivet.runtime.fk import forward
    from drillrivet.runtime.modules import kinematics

    kin = kinematics(wide_machine)
    free, k = kin.free_axis, np.asarray(kin.free_vector, float)
    for cur, want in ((None, 0.0), ({free: 20.0}, 20.0)):
        sol = drillrivet.solve(EXAMPLE_P, k, machine=wide_machine, current=cur)
        assert sol.singular and sol.axes[free] == want
        assert np.allclose(forward(wide_machine, sol.q).point[0], EXAMPLE_P, atol=1e-6)
        out = drillrivet.solve_batch([EXAMPLE_P, EXAMPLE_P], [k, EXAMPLE_N], machine=wide_machine,
                                     current=cur)
        assert out.singular.tolist() == [True, False]
        assert out.axes[free][0] == want
        for a in sol.axes:
            assert out.axes[a][0] == pytest.approx(sol.axes[a], abs=1e-9), a


def test_two_targets_with_current_equal_solve_row_by_row(wide_machine):
    """With current every row takes the general path on arrays (two targets, not one)."""
    P = np.array([EXAMPLE_P, [-2900.0, 500.0, 480.0]])
    N = np.array([EXAMPLE_N, (np.array([0.1, -0.2, 0.97]) / math.sqrt(0.9909)).tolist()])
    cur = {"B": 5.0, "X": -150.0}
    out = drillrivet.solve_batch(P, N, machine=wide_machine, current=cur)
    for i in range(2):
        sol = drillrivet.solve(P[i], N[i], machine=wide_machine, current=cur)
        assert out.branch[i] == sol.branch
        for a in sol.axes:
            assert out.axes[a][i] == pytest.approx(sol.axes[a], abs=1e-9), (i, a)


def test_rotary_equivalent_is_the_one_inside_the_limits_nearest_the_reference():
    """equivalent() against a brute force over v + 2 pi k: inside [lo, hi], nearest ref (nearest
    0 without ref); when none lies inside, a 2 pi-equivalent outside the limits (the limit
    check rejects it); float and array forms, narrow and wide limits (seeded, no ties)."""
    from drillrivet.runtime.branches import equivalent

    rng = np.random.default_rng(16)
    for _ in range(300):
        lo = rng.uniform(-7.0, 1.0)
        hi = lo + rng.choice([rng.uniform(0.2, 6.0), rng.uniform(6.5, 14.0)])
        v = rng.uniform(-12.0, 12.0)
        ref = None if rng.random() < 0.3 else rng.uniform(-8.0, 8.0)
        cand = [v + 2 * math.pi * k for k in range(-6, 7)]
        inside = [c for c in cand if lo <= c <= hi]
        got = [equivalent(float(v), lo, hi, ref), float(equivalent(np.array([v]), lo, hi, ref)[0])]
        if not inside:
            for g in got:
                assert not lo <= g <= hi and min(abs(g - c) for c in cand) < 1e-12
            continue
        want = min(inside, key=lambda c: abs(c - (0.0 if ref is None else ref)))
        assert got == pytest.approx([want, want], abs=1e-12), (v, lo, hi, ref)
