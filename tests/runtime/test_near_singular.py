"""Near the free-axis direction on non-orthogonal machines (issue 25): targets that are FK images
of joint values 1e-9 ... 1e-3 rad from the singular configuration are solved within 1e-6 mm and
1e-9 rad by a forward kinematics written here (rotation matrices, not the runtime's), never NaN,
never a false "cannot be reached", and flagged ``near_singular`` with the condition number.

Before the runtime's residual check and refinement, the 45 deg nutating table returned
feasible answers 20 mm off at 1e-8 rad from the singular configuration (the printed closed form
cancels there)."""

from pathlib import Path

import numpy as np
import pytest

import drillrivet
import drillrivet.application.api
from drillrivet.models.machine import load_machine

DATA = Path(__file__).parents[1] / "data"
STEPS = [1e-9, 3e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3]


def rodrigues(w, t):
    w = np.asarray(w, float)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    return np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K


def joint_h(m, name, v):
    """The joint's exponential as a 4x4 matrix (base frame, zero pose)."""
    j = m.joints[name]
    H = np.eye(4)
    if j.revolute:
        R = rodrigues(j.axis, v)
        H[:3, :3] = R
        H[:3, 3] = j.point - R @ j.point
    else:
        H[:3, 3] = v * np.asarray(j.axis)
    return H


def fk(m, q):
    """(point, direction) of the tool in the work frame: 4x4 products of the two chains."""
    Ht, Hw = np.eye(4), np.eye(4)
    for j in m.tool_chain:
        Ht = Ht @ joint_h(m, j, q.get(j, m.locked.get(j, 0.0)))
    for j in m.work_chain:
        Hw = Hw @ joint_h(m, j, q.get(j, m.locked.get(j, 0.0)))
    Hw[:3, 3] = Hw[:3, :3] @ m.work_origin + Hw[:3, 3]
    inv = np.linalg.inv(Hw)
    p = inv @ np.append(Ht[:3, :3] @ m.tool_point + Ht[:3, 3], 1.0)
    return p[:3], inv[:3, :3] @ (Ht[:3, :3] @ m.tool_axis)


def residual(m, q, P, O):
    p, n = fk(m, q)
    return float(np.linalg.norm(p - P)), float(np.linalg.norm(n - O / np.linalg.norm(O)))


@pytest.fixture(scope="module", params=["nutating_table.yaml", "pythagorean_head.yaml"])
def machine(request):
    m = load_machine(DATA / request.param)
    drillrivet.application.api.kinematics(m)          # derived once into the session's cache
    return m


def _singular_joint(m):
    """The rotary joint that is not the free axis: at 0 the tool axis is along the free axis."""
    free = drillrivet.application.api.kinematics(m).free_axis
    return next(j for j in m.joints if m.joints[j].revolute and j != free and j not in m.locked), free


def _targets(m, rng):
    joint, free = _singular_joint(m)
    out = []
    for step in STEPS:
        for sign in (1.0, -1.0):
            q = {"X": rng.uniform(-50, 50), "Y": rng.uniform(-50, 50), "Z": rng.uniform(-150, 0),
                 joint: sign * step, free: rng.uniform(-3, 3)}
            P, O = fk(m, q)
            out.append((step, q, P, O))
    return out


def test_near_singular_targets_are_solved_within_tolerance_by_an_independent_fk(machine):
    rng = np.random.default_rng(25)
    for step, q0, P, O in _targets(machine, rng):
        sol = drillrivet.solve(P, O, machine)
        assert all(np.isfinite(v) for v in sol.q.values()), (step, sol.q)
        pos, ang = residual(machine, sol.q, P, O)
        assert pos <= 1e-6 and ang <= 1e-9, (step, pos, ang)
        for b in sol.branches:                       # every branch offered as feasible is right
            if b.feasible:
                pb, ab = residual(machine, b.q, P, O)
                assert pb <= 1e-6 and ab <= 1e-9, (step, b.branch, pb, ab)
        off = np.linalg.norm(np.cross(O, drillrivet.application.api.kinematics(machine).free_vector))
        if sol.singular:
            assert off <= 1e-9
        else:
            assert sol.condition == pytest.approx(1 / off, rel=1e-6)
        assert sol.near_singular == (off < 1e-3)


def test_near_singular_batch_equals_the_independent_fk_and_flags_rows(machine):
    rng = np.random.default_rng(26)
    ts = _targets(machine, rng)
    P = np.array([t[2] for t in ts])
    O = np.array([t[3] for t in ts])
    sol = drillrivet.solve_batch(P, O, machine)
    assert sol.ok.all() and sol.near_singular.all()
    for i, (step, *_rest) in enumerate(ts):
        q = {a: float(v[i]) for a, v in sol.q.items()}
        assert all(np.isfinite(v) for v in q.values())
        pos, ang = residual(machine, q, P[i], O[i])
        assert pos <= 1e-6 and ang <= 1e-9, (step, pos, ang)
    d = sol.to_dict()
    assert len(d["near_singular"]) == len(P) and len(d["condition"]) == len(P)


def test_solution_is_continuous_towards_the_singular_direction(machine):
    """Along one azimuth, the solved axes converge as the target approaches the free axis (no
    snap of the rotary axes to 0 at a few urad)."""
    joint, free = _singular_joint(machine)
    prev = None
    for step in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]:
        q = {"X": 5.0, "Y": -7.0, "Z": -60.0, joint: step, free: 1.1}
        P, O = fk(machine, q)
        cur = {a: v for a, v in drillrivet.solve(P, O, machine, current={free: 63.0}).q.items()}
        if prev is not None:
            for a in ("X", "Y", "Z", free):
                assert abs(cur[a] - prev[a]) < 10 * step * 1000 + 1e-6, (step, a, cur[a], prev[a])
        prev = cur
    assert prev[free] == pytest.approx(1.1, abs=1e-5)


def test_json_carries_near_singular_and_condition(machine):
    joint, free = _singular_joint(machine)
    P, O = fk(machine, {"X": 1.0, "Y": 2.0, "Z": -30.0, joint: 1e-6, free: 0.4})
    d = drillrivet.solve(P, O, machine).to_dict()
    assert d["near_singular"] is True and d["condition"] > 1e5


def test_tilted_double_head_through_c1_180_degrees():
    """Issue 25's sequence on a head with B1 (y) then a tilted C1 (3/5, 0, 4/5): FK images of
    C1 = 170 ... 180 deg (and just beyond) are solved within 1e-9 mm and 1e-12 rad by the
    independent FK, 180 deg included (an ordinary pose of such a head)."""
    import math

    m = load_machine(DATA / "tilted_double_head.yaml")
    drillrivet.application.api.kinematics(m)
    for deg in [170, 179, 179.9, 179.99, 179.999, 180, 180.001, 180 + 1e-6, 180 - 1e-6]:
        q = {"X": 10.0, "Y": -20.0, "Z": -100.0, "B1": 0.3, "C1": math.radians(deg)}
        P, O = fk(m, q)
        sol = drillrivet.solve(P, O, m)
        pos, ang = residual(m, sol.q, P, O)
        assert pos <= 1e-9 and ang <= 1e-12, (deg, pos, ang)
        batch = drillrivet.solve_batch([P], [O], m)
        pos, ang = residual(m, {a: float(v[0]) for a, v in batch.q.items()}, P, O)
        assert pos <= 1e-9 and ang <= 1e-12, (deg, pos, ang)
