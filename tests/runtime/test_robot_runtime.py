"""solve_pose's rules: pose validation, quaternions, selection, windings, inclusive limits, the
singular wrist, typed errors, and the batch form equal to the single pose."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from _robot_oracle import robot_fk, same
from drillrivet.application.api import solve_pose, solve_pose_batch
from drillrivet.foundation.errors import InvalidTargetError, JointLimitError
from drillrivet.models.robot import load_robot
from drillrivet.runtime.robot import (ORTHO_TOL, QUAT_TOL, VERIFY_TOL_MM, VERIFY_TOL_RAD, as_rotation,
                                      matrix_quaternion, quaternion_matrix)

Q_DEG = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]


@pytest.fixture(scope="module")
def irb():
    return load_robot("irb6640")


def _pose(robot, q_deg):
    return robot_fk(robot, np.radians(q_deg))


# -- rotations -----------------------------------------------------------------------------------
@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 0.1))
def test_quaternion_matrix_equals_scipy(v):
    q = np.array(v) / np.linalg.norm(v)
    R = quaternion_matrix(q)
    R_sp = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()     # scipy: (x, y, z, w)
    assert np.abs(R - R_sp).max() < 1e-14
    q2 = matrix_quaternion(R)
    assert np.abs(q2 - (q if q[0] >= 0 else -q)).max() < 1e-12 or abs(q[0]) < 1e-9


@pytest.mark.parametrize("bad, match", [
    ([1.0, 0.0, 0.0, 0.01], "unit quaternion"),
    ([1.0, 0.0, float("nan"), 0.0], "non-finite"),
    (np.diag([1.0, 1.0, -1.0]), "reflection"),
    (np.eye(3) * (1 + 1e-4), "not orthonormal"),
    ([[1.0, 0.0], [0.0, 1.0]], "3x3 matrix or a quaternion"),
    ("identity", "expected an array"),
    ([1, 0, 0], "3x3 matrix or a quaternion"),
])
def test_bad_rotations_are_typed_errors(bad, match):
    with pytest.raises(InvalidTargetError, match=match):
        as_rotation(bad)


def test_tolerances_are_stated_and_applied():
    assert as_rotation([1.0 + 0.5 * QUAT_TOL, 0, 0, 0]).tolist() == np.eye(3).tolist()
    R = as_rotation(np.eye(3) + 0.5 * ORTHO_TOL * np.array([[0, 1, 0], [0, 0, 0], [0, 0, 0]]))
    assert np.abs(R.T @ R - np.eye(3)).max() < 1e-15          # taken to the nearest rotation


def test_quaternion_and_matrix_give_the_same_solution(irb):
    R, p = _pose(irb, Q_DEG)
    a = solve_pose(R, p, irb)
    b = solve_pose(matrix_quaternion(R), p, irb)
    assert a.branch == b.branch
    assert max(abs(a.joints[j] - b.joints[j]) for j in irb.joints) < 1e-9


@pytest.mark.parametrize("position, match", [([0, 0], "3 components"), ([0, 0, float("inf")], "non-finite")])
def test_bad_positions(irb, position, match):
    with pytest.raises(InvalidTargetError, match=match):
        solve_pose(np.eye(3), position, irb)


# -- results and selection -----------------------------------------------------------------------
def test_every_returned_solution_is_verified(irb):
    R, p = _pose(irb, Q_DEG)
    sol = solve_pose(R, p, irb)
    assert len(sol.branches) == 8 and len({b.label for b in sol.branches}) == 8
    for b in sol.branches:
        if b.feasible:
            assert b.exact and b.residual_mm <= VERIFY_TOL_MM and b.residual_rad <= VERIFY_TOL_RAD
            Rb, pb = robot_fk(irb, list(b.q.values()))
            assert np.linalg.norm(pb - p) <= 1e-8
        else:
            assert b.reasons
    assert any(same(list(b.q.values()), np.radians(Q_DEG), 1e-9) for b in sol.feasible)
    d = sol.to_dict()
    assert d["joints_deg"] == sol.joints and len(d["branches"]) == 8


def test_nearest_current_and_degrees_at_the_edges(irb):
    R, p = _pose(irb, Q_DEG)
    sol = solve_pose(R, p, irb, current=dict(zip(irb.joints, Q_DEG)))
    assert max(abs(sol.joints[j] - v) for j, v in zip(irb.joints, Q_DEG)) < 1e-9
    assert max(abs(sol.q[j] - math.radians(v)) for j, v in zip(irb.joints, Q_DEG)) < 1e-11
    # another feasible branch as current: that branch is chosen
    other = next(b for b in sol.feasible if b.branch != sol.branch)
    sol2 = solve_pose(R, p, irb, current=other.joints)
    assert sol2.branch == other.branch


def test_selection_is_range_normalised_like_the_five_axis_runtime(irb):
    """With current, the cost is sum ((q - current) / (hi - lo))^2 over the joints given:
    checked against that formula evaluated here over the feasible branches."""
    R, p = _pose(irb, [30, 10, -20, 100, 60, -120])
    cur = {"A1": 25.0, "A4": -60.0, "A6": 0.0}
    sol = solve_pose(R, p, irb, current=cur)
    span = {j: math.degrees(h - lo) for j, lo, h in zip(irb.joints, irb.lower, irb.upper)}

    def cost(b):
        return sum(((b.joints[j] - v) / span[j]) ** 2 for j, v in cur.items())

    best = min(sol.feasible, key=cost)
    assert sol.branch == best.branch


def test_windings_inside_limits(irb):
    """A6 has +-360 deg: two windings inside its limits; the one nearest current is taken."""
    R, p = _pose(irb, Q_DEG)
    near = solve_pose(R, p, irb, current={**dict(zip(irb.joints, Q_DEG)), "A6": Q_DEG[5] - 350.0})
    assert abs(near.joints["A6"] - (Q_DEG[5] - 360.0)) < 1e-9
    chosen = next(b for b in near.branches if b.branch == near.branch)
    assert sorted(round(v, 6) for v in chosen.windings["A6"]) == [round(Q_DEG[5] - 360.0, 6), round(Q_DEG[5], 6)]
    plain = solve_pose(R, p, irb, current=dict(zip(irb.joints[:5], Q_DEG[:5])))
    assert abs(plain.joints["A6"] - Q_DEG[5]) < 1e-9             # A6 without current: nearest 0


def test_limits_are_inclusive(irb):
    R, p = _pose(irb, Q_DEG)
    sol = solve_pose(R, p, irb, current=dict(zip(irb.joints, Q_DEG)))
    a1 = sol.q["A1"]
    on_limit = irb.replace(upper=np.r_[a1, irb.upper[1:]])
    s2 = solve_pose(R, p, on_limit, current=dict(zip(irb.joints, Q_DEG)))
    assert s2.branch == sol.branch and s2.q["A1"] == a1
    # one ulp inside: every branch with that A1 (the other shoulder is at A1 - 180 deg) rejected
    below = irb.replace(upper=np.r_[np.nextafter(a1, -np.inf), irb.upper[1:]],
                        lower=np.r_[a1 - 0.5, irb.lower[1:]])
    with pytest.raises(JointLimitError) as e:
        solve_pose(R, p, below)
    assert e.value.axis == "A1"


def test_no_feasible_branch_names_the_joint(irb):
    R, p = _pose(irb, Q_DEG)
    narrow = irb.replace(upper=np.r_[irb.upper[:4], math.radians(5.0), irb.upper[5:]],
                         lower=np.r_[irb.lower[:4], math.radians(-5.0), irb.lower[5:]])
    with pytest.raises(JointLimitError) as e:
        solve_pose(R, p, narrow)
    assert e.value.axis == "A5" and e.value.unit == "deg" and e.value.limits == pytest.approx((-5.0, 5.0))
    assert "A5" in str(e.value)


def test_out_of_reach_gives_the_distance(irb):
    with pytest.raises(InvalidTargetError, match=r"out of reach.*misses it by [0-9.]+ mm"):
        solve_pose(np.eye(3), [1e5, 0, 0], irb)


def test_singular_wrist_keeps_a4_at_current(irb):
    R, p = _pose(irb, [10, 20, 30, 40, 0, 60])
    sol = solve_pose(R, p, irb, current={"A1": 10, "A2": 20, "A3": 30, "A4": 25.0})
    assert sol.singular
    assert abs(sol.joints["A4"] - 25.0) < 1e-12
    Rb, pb = robot_fk(irb, list(sol.q.values()))
    assert np.linalg.norm(pb - p) < 1e-8 and np.abs(Rb - R).max() < 1e-10
    plain = solve_pose(R, p, irb, current={"A1": 10, "A2": 20, "A3": 30})
    assert plain.singular and abs(plain.joints["A4"]) < 1e-12       # 0 without current


# -- batch ---------------------------------------------------------------------------------------
def test_batch_equals_single_pose(irb):
    rng = np.random.default_rng(5)
    qs = rng.uniform(irb.lower * 0.8, irb.upper * 0.8, (40, 6))
    Rs, ps = zip(*(robot_fk(irb, q) for q in qs))
    Rs, ps = np.array(Rs), np.array(ps)
    quats = np.array([matrix_quaternion(R) for R in Rs])
    cur = {"A4": 10.0, "A6": -200.0}
    b = solve_pose_batch(quats, ps, irb, cur, errors="mask")
    for i in range(len(qs)):
        try:
            s = solve_pose(quats[i], ps[i], irb, cur)
        except (InvalidTargetError, JointLimitError) as exc:
            assert not b.ok[i] and type(b.failures[i]) is type(exc)
            continue
        assert b.ok[i] and b.branch[i] == s.branch
        # the single pose runs in Python floats (math), the batch in numpy: the same formulas, a few
        # ulps apart (numpy's vectorised atan2/sqrt differ from libm's by the SIMD level)
        np.testing.assert_allclose(b.q[i], np.array(list(s.q.values())), rtol=0, atol=1e-12)


def test_batch_mask_and_raise(irb):
    R, p = _pose(irb, Q_DEG)
    quats = np.tile(matrix_quaternion(R), (4, 1))
    quats[1] = [1, 1, 0, 0]
    pos = np.tile(p, (4, 1))
    pos[2] = [1e5, 0, 0]
    b = solve_pose_batch(quats, pos, irb, errors="mask", start=100)
    assert b.ok.tolist() == [True, False, False, True] and sorted(b.failures) == [101, 102]
    assert np.isnan(b.q[1]).all() and b.branch[1] == 0
    assert "unit quaternion" in b.status[1] and "out of reach" in b.status[2]
    with pytest.raises(InvalidTargetError) as e:
        solve_pose_batch(quats, pos, irb, start=100)
    assert e.value.index == 101 and str(e.value).startswith("pose 101:")


def test_dataframe_of_pose_columns(irb):
    pd = pytest.importorskip("pandas")
    R, p = _pose(irb, Q_DEG)
    q = matrix_quaternion(R)
    df = pd.DataFrame([[*p, *q], [1e5, 0, 0, 1, 0, 0, 0]], columns=["x", "y", "z", "qw", "qx", "qy", "qz"],
                      index=["h1", "h2"])
    out = solve_pose_batch(df, machine=irb, errors="mask")
    assert list(out.index) == ["h1", "h2"] and list(out.columns) == [*irb.joints, "branch", "status"]
    assert out.loc["h1", "A3"] == pytest.approx(30.0, abs=1e-9) and out.loc["h2", "status"] != "ok"
    with pytest.raises(InvalidTargetError, match="qw"):
        solve_pose_batch(df.drop(columns="qw"), machine=irb)


@pytest.mark.parametrize("name", ["irb6640", "ur5"])
def test_fast_path_equals_the_full_table(name):
    """all_branches=False (Python floats, only the chosen branch verified) chooses as the table."""
    robot = load_robot(name)
    rng = np.random.default_rng(9)
    for k in range(40):
        q = rng.uniform(robot.lower, robot.upper)
        R, p = robot_fk(robot, q)
        cur = None if k % 2 else {j: float(v) for j, v in zip(robot.joints, np.degrees(q) + rng.normal(0, 20, 6))
                                  if j != robot.joints[k % 6]}
        try:
            full = solve_pose(R, p, robot, cur)
        except (InvalidTargetError, JointLimitError) as exc:
            with pytest.raises(type(exc)):
                solve_pose(R, p, robot, cur, all_branches=False)
            continue
        fast = solve_pose(R, p, robot, cur, all_branches=False)
        assert fast.branch == full.branch and len(fast.branches) == 1
        assert fast.joints == pytest.approx(full.joints, abs=1e-12)
        assert fast.branches[0].residual_mm <= VERIFY_TOL_MM
        ok, branch, joints, listed = _table_choice(robot, R, p, cur)      # the general (array) path
        assert ok and full.branch == branch and full.joints == pytest.approx(joints, abs=1e-12)
        assert [b.as_dict() for b in full.branches] == [b.as_dict() for b in listed]     # built on first use


def _table_choice(robot, R, p, cur):
    """(any feasible, chosen branch, its joints in degrees, every branch) by the runtime's table."""
    from drillrivet.runtime import robot as rt

    mod = rt.robot_module(robot)
    Rr, t = rt.as_rotations(R), rt._positions(p, 1)
    tab = rt._table(robot, mod, Rr, t, rt._cur_rad(robot, rt.check_robot_current(robot, cur)))
    row, ok = rt._select(tab)
    listed = rt._branches(robot, mod, tab, 0)
    r = int(row[0])
    return bool(ok[0]), r + 1, listed[r].joints, listed


def test_solve_batch_takes_pose_columns_for_a_robot(irb):
    pd = pytest.importorskip("pandas")
    from drillrivet.application.api import solve_batch

    R, p = _pose(irb, Q_DEG)
    df = pd.DataFrame([[*p, *matrix_quaternion(R)]], columns=["x", "y", "z", "qw", "qx", "qy", "qz"])
    out = solve_batch(df, machine="irb6640")
    one = solve_pose(R, p, irb)
    assert [out.loc[0, j] for j in irb.joints] == pytest.approx(list(one.joints.values()), abs=1e-9)
    assert out.loc[0, "branch"] == one.branch


@pytest.mark.parametrize("name", ["irb6640", "kr_quantec", "ur5"])
def test_the_float_windings_are_the_tables_bit_for_bit(name):
    """robot_one's windings on Python floats (with and without current, at +-pi too) are the
    table's numpy windings to the last bit, and refused exactly where the table's are outside."""
    import math

    from drillrivet.runtime import robot as rt
    from drillrivet.runtime import robot_one

    robot = load_robot(name)
    c = rt._consts(robot)
    rng = np.random.default_rng(3)
    Q = rng.uniform(-math.pi, math.pi, (1500, 6))
    Q[:5], Q[5:10] = math.pi, -math.pi
    for ref in (None, rng.uniform(-5, 5, 6)):
        W = rt._windings_k(c, Q[:, None, :], ref)[:, 0, :]
        for i in range(len(Q)):
            got = robot_one._wound(c, Q[i].tolist(), None if ref is None else ref.tolist())
            if got is None:
                assert not ((W[i] >= c.lo) & (W[i] <= c.hi)).all(), i
            else:
                assert got[0] == W[i].tolist(), i


def test_the_one_pose_rotation_check_is_as_rotations_bit_for_bit(monkeypatch):
    """solve_pose's float check of one rotation (a matrix to the last bits, off by 1e-15, off by
    1e-9: taken to the nearest rotation; a quaternion as an array, a list, off unit length) gives
    the general validation's (N, 3, 3) to the last bit."""
    from drillrivet.runtime import robot_pose as rp

    rng = np.random.default_rng(5)
    robot = load_robot("irb6640")
    cases = []
    for _ in range(150):
        R, _ = robot_fk(robot, rng.uniform(-3, 3, 6))
        cases += [R, R + rng.normal(0, 1e-15, (3, 3)), R + rng.normal(0, 1e-9, (3, 3))]
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        cases += [q, q.tolist(), q * (1 + 1e-8)]
    fast = [rp._one_rotation(x) for x in cases]
    monkeypatch.setattr(rp, "_one_rotation", lambda r: None)
    for x, f in zip(cases, fast):
        assert f is not None
        np.testing.assert_array_equal(f, rp.as_rotations(np.asarray(x, float)))
