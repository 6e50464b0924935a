"""Round trips between the generated closed form and the independent numeric PoE FK."""

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from drillrivet import solve, solve_batch
from drillrivet.foundation.errors import JointLimitError
from drillrivet.runtime.fk import forward
from drillrivet.models.machine import load_machine
from drillrivet.application.workspace import INDEPENDENT, sample_targets, wide_limits

MACHINE = load_machine()


def test_fk_of_ik_over_1e5_workspace_targets():
    rng = np.random.default_rng(100_000)
    P, O, _ = sample_targets(MACHINE, 100_000, rng)
    sol = solve_batch(P, O, MACHINE)
    pose = forward(MACHINE, {j: sol.q[j] for j in MACHINE.joints})
    assert np.max(np.abs(pose.point - P)) <= 1e-9                  # mm
    assert np.max(np.abs(pose.normal - O)) <= 1e-12
    # the upper tool meets the bucking bar with the opposite axis
    assert np.max(np.abs(pose.upper_tip - pose.lower_tip)) <= 1e-9
    assert np.max(np.abs(pose.upper_axis + pose.lower_axis)) <= 1e-12
    # the columns the solver reports are the heights the FK gives for its (Z, B)
    for c in ("Z1", "Z2", "Z3", "Z4"):
        assert np.max(np.abs(pose.columns[c] - sol.axes[c])) <= 1e-9


def _limits_strategy(joint, shrink=0.98):
    lo, hi = MACHINE.joints[joint].limits
    c, r = (lo + hi) / 2, (hi - lo) / 2 * shrink
    return st.floats(c - r, c + r, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(st.fixed_dictionaries({j: _limits_strategy(j) for j in INDEPENDENT}))
def test_ik_of_fk_recovers_the_configuration(qi):
    q = {j: qi.get(j, 0.0) for j in MACHINE.joints}
    pose = forward(MACHINE, q)
    try:
        sol = solve(pose.point[0], pose.normal[0], MACHINE)
    except JointLimitError:  # about a third of the draws: a derived axis (Y1, Z5, a column) leaves its range
        assume(False)
    assert sol.branch == 1
    for j in ("X", "Y2", "Z"):
        assert abs(sol.q[j] - q[j]) <= 1e-9
    for j in ("A2", "B"):
        assert abs(sol.q[j] - q[j]) <= 1e-12
    # the derived upper axes put the tool on the bucking bar (independent FK)
    pose2 = forward(MACHINE, {j: sol.q[j] for j in MACHINE.joints})
    assert np.max(np.abs(pose2.upper_tip - pose2.lower_tip)) <= 1e-9


@settings(max_examples=200, deadline=None)
@given(a2=st.floats(-3.4, 3.4), b=st.floats(-3.4, 3.4), x=st.floats(-2000, 2000),
       y2=st.floats(-1000, 500), z=st.floats(-500, 200))
def test_ik_of_fk_on_wide_machine_with_current(a2, b, x, y2, z):
    """Both branches and 2 pi-equivalents: with current = q the solver returns q itself."""
    m = _WIDE
    q = {"X": x, "Y2": y2, "A2": a2, "Z": z, "B": b, "Y1": 0.0, "Z5": 0.0, "A1": 0.0}
    pose = forward(m, q)
    assume(np.hypot(pose.normal[0, 0], pose.normal[0, 2]) > 1e-6)
    cur = {"X": x, "Y2": y2, "A2": np.degrees(a2), "B": np.degrees(b)}
    sol = solve(pose.point[0], pose.normal[0], m, current=cur)
    for j in ("X", "Y2", "Z"):
        assert abs(sol.q[j] - q[j]) <= 1e-9
    for j in ("A2", "B"):
        assert abs(sol.q[j] - q[j]) <= 1e-12


_WIDE = wide_limits(MACHINE)
