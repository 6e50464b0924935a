"""The URDF test machine (tests/data/tabletable.*: a table-table machine with rotation-point
offsets) through Drake's own parse of the URDF: closed-form solutions reproduce their targets
under Drake's forward kinematics, both branches; Drake's IK agrees with the closed form."""

import math
from pathlib import Path

import numpy as np
import pytest

from drillrivet.application import crosscheck as cc
from drillrivet.application.api import solve
from drillrivet.models.machine import load_machine
from drillrivet.optimization import ik_program as dik
from drillrivet.optimization import ik_dependents, ik_starts
from drillrivet.optimization.urdf_writer import M_PER_MM, TOOL, WORK

DATA = Path(__file__).parents[1] / "data"
N_TARGETS = 1000


@pytest.fixture(scope="module")
def urdf_machine():
    return load_machine(DATA / "tabletable.yaml")


def test_the_plant_is_drakes_parse_of_the_file(urdf_machine):
    mp = dik.machine_plant(urdf_machine)
    assert mp.text == (DATA / "tabletable.urdf").read_text()
    assert mp.joint_names == ("X", "Y", "Z", "A", "C")
    # the description's limits (the task YAML overrides A to +-100 deg) are the plant's
    i = mp.start("A")
    assert mp.plant.GetPositionUpperLimits()[i] == pytest.approx(math.radians(100.0))
    # the tool frame sits where the task YAML puts it: 100 mm below the spindle link's origin
    X = mp.frame(TOOL).GetFixedPoseInBodyFrame()
    assert np.allclose(X.translation() / M_PER_MM, [0.0, 0.0, -100.0], atol=1e-12)
    assert mp.frame(TOOL).body().name() == "spindle" and mp.frame(WORK).body().name() == "table_top"


def _angle(u, v):
    return math.atan2(float(np.linalg.norm(np.cross(u, v))), float(u @ v))


def test_closed_form_reproduces_1000_targets_through_drakes_urdf(urdf_machine):
    """What it must show: FK through Drake's parse of the URDF of the closed form's solutions,
    both branches, reproduces the targets to 1e-9 mm and 1e-12 rad."""
    m = urdf_machine
    mp = dik.machine_plant(m)
    rng = np.random.default_rng(2026)
    worst_mm = worst_rad = 0.0
    per_branch = {}
    targets = 0
    while targets < N_TARGETS:
        # a target from Drake's FK of random joint values (inside the limits)
        q = ik_starts.random_q(mp, rng)
        P, n = mp.tool_in_work(q)
        if ik_dependents.task_conditioning(mp, q) < 1e-6:
            continue                       # (never happens in practice: a singular direction)
        targets += 1
        sol = solve(P, n, m)
        for b in sol.branches:
            if not b.feasible:
                continue
            per_branch[b.branch] = per_branch.get(b.branch, 0) + 1
            vals = {j: (math.radians(b.axes[j]) if m.is_rotary(j) else b.axes[j]) for j in m.joints}
            P2, n2 = mp.tool_in_work(mp.positions(vals))
            worst_mm = max(worst_mm, float(np.linalg.norm(P2 - P)))
            worst_rad = max(worst_rad, _angle(n2, n))
    assert worst_mm < 1e-9 and worst_rad < 1e-12, (worst_mm, worst_rad)
    assert set(per_branch) == {1, -1}                      # both branches, many times each
    assert min(per_branch.values()) > N_TARGETS // 3, per_branch


def test_crosscheck_of_the_urdf_machine(urdf_machine):
    report = cc.crosscheck(samples=15, seed=3, machine=urdf_machine)
    assert report.failures == 0, {k: c.failure_reasons for k, c in report.cases.items()}
    assert report.within_tolerance(), report.max_abs_diff()
    assert report.branches_exercised()["-1"] > 0 and report.branches_exercised()["+1"] > 0
