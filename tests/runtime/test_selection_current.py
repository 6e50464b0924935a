"""Issue 12's fidelity items of branch selection: `current` checked against the limits, the
selection 2 pi-aware, support columns weighing once, unreachable targets naming what the user
controls (and the virtual bracket joint only as what it is)."""

import math

import numpy as np
import pytest

import drillrivet as d
from drillrivet.foundation.errors import InvalidTargetError, JointLimitError
from drillrivet.runtime import branches as br
from drillrivet.runtime.solve import check_current


def _normal(a2_deg, b_deg):
    """The unit normal of principal-branch angles A2, B (A2 = atan2(-dy, sqrt(dx^2+dz^2)),
    B = atan2(-dx, dz))."""
    a, b = math.radians(a2_deg), math.radians(b_deg)
    return [-math.sin(b) * math.cos(a), -math.sin(a), math.cos(b) * math.cos(a)]


P_FAR = [2500.0, 600.0, 500.0]


def test_current_outside_a_linear_limit_is_refused(machine):
    with pytest.raises(InvalidTargetError, match=r"current: X = 6305 mm is outside its limits \[-3000, 3000\] mm"):
        d.solve(P_FAR, _normal(0, 0), machine, current={"X": 6305})
    with pytest.raises(InvalidTargetError, match=r"current: Z5 = -900 mm is outside"):
        d.solve_batch([P_FAR], [_normal(0, 0)], machine, current={"Z5": -900})


def test_current_rotary_beyond_the_limits_is_its_equivalent_inside(wide_machine):
    """The issue's case: current A2 = -210, B = -190 deg on the wide-limit machine (+-200 deg)
    is A2 = 150 deg (B = -190 is inside and stays); branch -1 (X = 430 mm) matches it, branch +1 (X = 5180 mm) does
    not. Before, the equivalents 360 deg away made branch -1 look far and +1 was chosen."""
    O = _normal(30, -10)
    sol = d.solve(P_FAR, O, wide_machine)
    b1, b2 = sol.branches
    assert b1.feasible and b2.feasible
    assert b2.axes["A2"] == pytest.approx(150) and b2.axes["B"] == pytest.approx(170)
    current = {"A2": -210.0, "B": -190.0, "X": b2.axes["X"]}
    got = d.solve(P_FAR, O, wide_machine, current=current)
    assert got.branch == -1 and got.axes["X"] == pytest.approx(b2.axes["X"]) and got.axes["X"] < 500
    # A2 = -210 is outside +-200: its equivalent 150; B = -190 is inside and stays
    assert check_current(wide_machine, current) == pytest.approx({"A2": 150.0, "B": -190.0, "X": b2.axes["X"]})
    # the unchecked reference (as before) picks the far branch: this test can fail
    from drillrivet.application.api import kinematics
    kin = kinematics(wide_machine)
    Pn, On = np.array([P_FAR]), np.array([O])
    row, ok = br.select(br.enumerate_branches(kin, Pn, On, current))
    assert ok[0] and row[0] == 0
    batch = d.solve_batch([P_FAR] * 3, [O] * 3, wide_machine, current=current)
    assert (batch.branch == -1).all() and np.allclose(batch.axes["X"], b2.axes["X"])


def test_columns_weigh_as_one_axis_in_the_selection_cost(machine, example):
    """The cost with a full current equals sum w_i ((q_i - c_i) / (hi_i - lo_i))^2 computed
    here from the branch's reported axes, with the four columns at 1/4 each."""
    from drillrivet.application.api import kinematics

    kin = kinematics(machine)
    sol = d.solve(example.point, example.normal, machine)
    current = {a: v + 1.0 for a, v in sol.axes.items()}   # 1 mm / 1 deg off everywhere
    ev = br.evaluate_branch(kin, np.array([example.point]), np.array([sol.normal]), 1,
                            check_current(machine, current))
    want = 0.0
    for a, c in current.items():
        lo, hi = machine.limits(a)
        rot = machine.is_rotary(a)
        q = sol.axes[a]
        span = math.degrees(hi - lo) if rot else hi - lo
        w = 0.25 if a in machine.columns else 1.0
        want += w * ((q - c) / span) ** 2
    assert ev.cost[0] == pytest.approx(want, rel=1e-9)
    assert br.column_weight(machine, current) == 0.25 and br.column_weight(machine, {"Z1": 0}) == 1.0


def test_tilted_target_names_b_not_the_hidden_bracket_axis(machine):
    """One row tilted 20 deg: B = -20 deg outside [-5, 5] is named (not the virtual Z, not the
    columns it drags along); every reason of both branches follows; Z appears as a virtual joint."""
    with pytest.raises(JointLimitError) as e:
        d.solve([-2900, 600, 500], _normal(0, -20), machine)
    err = e.value
    assert (err.axis, err.unit, err.limits, err.branch) == ("B", "deg", (-5.0, 5.0), 1)
    assert err.value == pytest.approx(-20)
    msg = str(err)
    assert msg.startswith("no feasible branch: axis B = -20 deg is outside its limits [-5, 5] deg (branch +1: ")
    assert "; branch -1: " in msg
    assert "Z (virtual joint, realised by the supports) = " in msg
    assert " Z = " not in msg and "axis Z " not in msg
    for b in err.branches:
        assert all(str(v) in msg for v in b.violations)


def test_batch_error_names_b_with_the_row(machine):
    P = np.tile([-2900.0, 600.0, 500.0], (5, 1))
    O = np.tile(_normal(0, 0), (5, 1))
    O[3] = _normal(0, -20)
    with pytest.raises(JointLimitError) as e:
        d.solve_batch(P, O, machine)
    assert e.value.index == 3 and e.value.axis == "B"
    assert str(e.value).startswith("target 3: no feasible branch: axis B = -20 deg")


def test_cli_batch_tilted_row_names_b_and_its_line(capsys, tmp_path, machine):
    from drillrivet.cli.main import main

    rows = [[-2900, 600, 500, *_normal(0, 0)]] * 2 + [[-2900, 600, 500, *_normal(0, -20)]]
    f, out = tmp_path / "in.csv", tmp_path / "out.csv"
    f.write_text("x,y,z,dx,dy,dz\n" + "".join(",".join(map(repr, r)) + "\n" for r in rows))
    rc = main(["ik", "--batch", str(f), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 1 and "in.csv, line 4: no feasible branch: axis B = -20 deg" in err and not out.exists()
