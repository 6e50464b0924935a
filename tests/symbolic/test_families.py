"""The derivation family seam: which family accepts which description, why the others refuse
(with the distance), one StructureError when none accepts, and a family without a shipped robot
(spherical wrist with axes 1 and 2 intersecting) derived, proved and checked numerically."""

import types

import numpy as np
import pytest

from drillrivet.foundation.errors import StructureError
from drillrivet.models.machine import load_machine
from drillrivet.models.robot import forward_pose, load_robot, robot_from_dict
from drillrivet.symbolic.families import Family, Verdict, classify, families
from drillrivet.symbolic.families.codegen6r import render_robot
from drillrivet.symbolic.families.proof6r import prove_robot


def _robot(joints, flange, name="t"):
    return robot_from_dict({"kind": "robot", "name": name, "flange": flange,
                            "joints": [{"name": f"A{i + 1}", "axis": h, "point": p, "limits": "continuous"}
                                       for i, (h, p) in enumerate(joints)]})


IRB = [([0, 0, 1], [0, 0, 0]), ([0, 1, 0], [320, 0, 780]), ([0, 1, 0], [320, 0, 1855]),
       ([1, 0, 0], [1462.5, 0, 2055]), ([0, 1, 0], [1462.5, 0, 2055]), ([1, 0, 0], [1462.5, 0, 2055])]


@pytest.mark.parametrize("name, family, summary", [
    ("irb6640", "spherical_two_parallel", "subproblem 4 -> q1, 3 -> q3, 1 -> q2, 2 -> q4, q5, 1 -> q6"),
    ("kr_quantec", "spherical_two_parallel", "subproblem 4 -> q1, 3 -> q3, 1 -> q2, 2 -> q4, q5, 1 -> q6"),
    ("ur5", "three_parallel", "subproblem 4 -> q1, 4 -> q5, 1 -> q6, 3 -> q3, 1 -> q2, 1 -> q4"),
])
def test_shipped_robots_classified(name, family, summary):
    fam = classify(load_robot(name))
    assert fam.name == family and fam.summary == summary
    d = fam.derive(load_robot(name))
    assert len(d.decomposition) == summary.count("->") and d.decomposition[0].startswith(summary.split(",")[0])


def test_every_family_is_a_family_with_a_verdict():
    r = load_robot("irb6640")
    for fam in families():
        assert isinstance(fam, Family)
        v = fam.accepts(r)
        assert isinstance(v, Verdict)
        ok, reason = v
        assert ok == (fam.name == "spherical_two_parallel") and reason


def test_five_axis_machines_go_to_the_existing_engine():
    fam = classify(load_machine("xyzac"))
    assert fam.name == "five_axis"
    assert not fam.accepts(load_robot("ur5")).ok


def test_generic_6r_refused_with_each_reason_and_distance():
    joints = [list(j) for j in IRB]
    joints[4] = ([0, 1, 0], [1462.5, 0, 2055.8])      # axis 5 lifted 0.8 mm: the wrist is not spherical
    joints[2] = ([0, 0.6, 0.8], [320, 0, 1855])        # and axis 3 tilted: no two parallel
    r = _robot(joints, [1662.5, 0, 2055])
    with pytest.raises(StructureError) as e:
        classify(r)
    msg = str(e.value)
    for name in ("five_axis", "spherical_two_parallel", "spherical_two_intersecting", "three_parallel"):
        assert name + ":" in msg
    assert "axes 4, 5, 6 miss a common point by 0.5" in msg        # least-squares point: 0.53 mm
    assert "axes 2, 3, 4 are not parallel" in msg
    v = families()[1].accepts(r)
    assert not v.ok and 0.4 < v.distance < 0.8


def test_near_miss_distance_is_measured():
    joints = [list(j) for j in IRB]
    joints[4] = ([0, 1, 0], [1462.5, 0, 2055.8])
    v = families()[1].accepts(_robot(joints, [1662.5, 0, 2055]))
    assert not v.ok and "miss a common point" in v.reason and v.distance > 0.1


def test_seven_axis_arm_refused():
    joints = IRB + [([0, 0, 1], [1662.5, 0, 2055])]
    with pytest.raises(StructureError, match="7 joints; a 6R family needs 6 \\(redundant\\)"):
        classify(_robot(joints, [1762.5, 0, 2055]))


def test_spherical_two_intersecting_derived_proved_and_solves():
    joints = [([0, 0, 1], [0, 0, 0]), ([0, 1, 0], [0, 0, 780]), ([1, 0, 0], [0, 0, 1855]),
              ([0, 0, 1], [300, 0, 2055]), ([0, 1, 0], [300, 0, 2055]), ([0, 0, 1], [300, 0, 2055])]
    r = _robot(joints, [300, 0, 2155], "sph2i")
    fam = classify(r)
    assert fam.name == "spherical_two_intersecting"
    d = fam.derive(r)
    checks = prove_robot(d)
    assert checks and all(c.ok for c in checks)
    mod = types.ModuleType("sph2i")
    exec(compile(render_robot(d), "sph2i", "exec"), mod.__dict__)
    rng = np.random.default_rng(3)
    q = rng.uniform(-np.pi, np.pi, (300, 6))
    R, t = forward_pose(r, q)
    Q, LS, SING = mod.inverse_all(r.canonical().flat_parameters(), R, t)
    Rq, tq = forward_pose(r, Q.reshape(-1, 6))
    ok = ~LS.reshape(-1)
    assert np.abs(tq - np.repeat(t, 8, axis=0))[ok].max() < 1e-8
    wrapped = np.angle(np.exp(1j * (Q - q[:, None, :])))
    assert np.linalg.norm(wrapped, axis=-1).min(axis=-1).max() < 1e-8


def test_five_axis_family_is_the_engine_unchanged():
    from drillrivet.symbolic.codegen import render
    from drillrivet.symbolic.derive import derive

    m = load_machine("xyzac")
    fam = classify(m)
    d = fam.derive(m)
    assert d.decomposition == derive(m).decomposition
    assert render(m, d) == render(m)
