"""The runtime's forward-kinematics residual check (drillrivet.runtime.residual): a wrong closed
form is caught, never returned as an answer; every support column is limit-checked whatever
``report:`` says; read-only ``out=`` arrays are refused; a singular failure is a JointLimitError."""

from pathlib import Path

import numpy as np
import pytest

import drillrivet
import drillrivet.application.api
from drillrivet.foundation.errors import JointLimitError, OptionError, ResidualError, SingularNormalError
from drillrivet.models.machine import load_example, load_machine
from drillrivet.runtime import residual, residual_one
from drillrivet.runtime.fk import forward
from drillrivet.runtime.modules import kinematics
from drillrivet.application.workspace import sample_targets

EX = load_example()


def fk_error(m, q, P, O):
    """Position and direction error of joint values q by the PoE forward kinematics (fk.py)."""
    pose = forward(m, {j: np.array([q[j]]) for j in m.joints if j in q})
    return (float(np.linalg.norm(pose.point[0] - P)),
            float(np.linalg.norm(pose.normal[0] - np.asarray(O) / np.linalg.norm(O))))


@pytest.mark.parametrize("name", [None, "xyzac", "xyzbc", "headtable", "headhead"])
def test_the_check_passes_the_closed_form_and_agrees_with_fk(name):
    m = load_machine(name) if name else load_machine()
    kin = kinematics(m)
    P, O, _ = sample_targets(m, 200, np.random.default_rng(3))
    O = O / np.linalg.norm(O, axis=1)[:, None]
    sol = drillrivet.solve_batch(P, O, m, errors="mask")
    q = {a: np.asarray(v)[sol.ok] for a, v in sol.q.items()}
    pos, ang = residual.residuals(residual.plan_of(kin), {a: q[a] for a in kin.checked},
                                  tuple(P[sol.ok].T), tuple(O[sol.ok].T))
    assert sol.ok.sum() > 50 and pos.max() < 1e-9 and ang.max() < 1e-12
    pose = forward(m, {j: q[j] for j in m.joints if j in q})
    np.testing.assert_allclose(pose.point, P[sol.ok], atol=1e-9)
    for c in m.columns:                          # the columns agree with fk.py's heights
        np.testing.assert_allclose(pose.columns[c], q[c], atol=1e-9)


def _shifted(fn, axis, by):
    def wrong(*args, **kw):
        out = dict(fn(*args, **kw))
        out[axis] = out[axis] + by
        return out
    return wrong


def _shifted_one(mod, axis, by):
    """The module's one-pose form (inverse_one: a tuple in ONE_OUTPUTS order) shifted alike."""
    fn, k = mod.inverse_one, mod.ONE_OUTPUTS.index(axis)

    def wrong(*args):
        out = list(fn(*args))
        out[k] = out[k] + by
        return tuple(out)
    return wrong


def _shifted_into(fn, axis, by):
    """The module's inverse_into (what solve_batch evaluates) with ``axis`` moved the same way."""
    def wrong(p, px, py, pz, dx, dy, dz, s, out, work):
        fn(p, px, py, pz, dx, dy, dz, s, out, work)
        out[axis] += by
    return wrong


def test_a_perturbed_closed_form_is_caught_single_and_batch(monkeypatch):
    """X moved by 0.5 mm in the module's inverse: the check rejects it and the runtime solves the
    target again (inverse_singular in the free axis): the answer returned is the right one."""
    m = load_machine()
    mod = kinematics(m).module
    right = drillrivet.solve(EX.point, EX.normal, m)
    monkeypatch.setattr(mod, "inverse_one", _shifted_one(mod, "X", 0.5))
    monkeypatch.setattr(mod, "inverse", _shifted(mod.inverse, "X", 0.5))
    monkeypatch.setattr(mod, "inverse_into", _shifted_into(mod.inverse_into, "X", 0.5))
    sol = drillrivet.solve(EX.point, EX.normal, m)
    pos, ang = fk_error(m, sol.q, EX.point, EX.normal)
    assert pos < 1e-6 and ang < 1e-9
    assert sol.axes["X"] == pytest.approx(right.axes["X"], abs=1e-6)
    P, O, _ = sample_targets(m, 50, np.random.default_rng(4))
    O = O / np.linalg.norm(O, axis=1)[:, None]
    out = drillrivet.solve_batch(P, O, m, errors="mask")
    for i in np.flatnonzero(out.ok):
        q = {a: float(v[i]) for a, v in out.q.items()}
        p_err, a_err = fk_error(m, q, P[i], O[i])
        assert p_err < 1e-6 and a_err < 1e-9, i


def test_a_closed_form_wrong_everywhere_is_an_error_not_an_answer(monkeypatch):
    m = load_machine()
    mod = kinematics(m).module
    monkeypatch.setattr(mod, "inverse_one", _shifted_one(mod, "Y2", 2.0))
    monkeypatch.setattr(mod, "inverse", _shifted(mod.inverse, "Y2", 2.0))
    monkeypatch.setattr(mod, "inverse_into", _shifted_into(mod.inverse_into, "Y2", 2.0))
    monkeypatch.setattr(mod, "inverse_singular", _shifted(mod.inverse_singular, "Y2", 2.0))
    with pytest.raises(ResidualError, match="does not reproduce the target") as e:
        drillrivet.solve(EX.point, EX.normal, m)
    assert e.value.position == pytest.approx(2.0, rel=1e-6)
    out = drillrivet.solve_batch([EX.point] * 3, [EX.normal / np.linalg.norm(EX.normal)] * 3, m,
                                 errors="mask")
    assert not out.ok.any() and all(isinstance(e, ResidualError) for e in out.failures.values())
    assert np.isnan(out.axes["Y2"]).all()


def test_a_support_column_left_out_of_report_is_still_limit_checked():
    """Z4 not reported, limits [5000, 6000] mm, at -203.7 mm: a JointLimitError naming Z4, single
    and batch (before: exit 0)."""
    m = load_machine()
    m2 = m.replace(report=tuple(a for a in m.axes if a != "Z4"), limits={"Z4": (5000, 6000)})
    assert "Z4" not in m2.axes
    with pytest.raises(JointLimitError, match="Z4") as e:
        drillrivet.solve(EX.point, EX.normal, m2)
    assert e.value.axis == "Z4" and e.value.limits == (5000, 6000)
    out = drillrivet.solve_batch([EX.point], [EX.normal / np.linalg.norm(EX.normal)], m2, errors="mask")
    assert not out.ok[0] and "Z4" in out.status[0]
    assert "Z4" not in out.axes and "Z4" in out.q


def test_read_only_out_arrays_are_refused_and_kept():
    m = load_machine()
    P = np.array([EX.point, EX.point])
    O = np.array([EX.normal, EX.normal]) / np.linalg.norm(EX.normal)
    prev = drillrivet.solve_batch(P, O, m)
    before = prev.axes["X"].copy()
    prev.axes["X"].flags.writeable = False
    with pytest.raises(OptionError, match="read-only"):
        drillrivet.solve_batch(P + [0, 0, 5.0], O, m, out=prev)
    np.testing.assert_array_equal(prev.axes["X"], before)


def test_singular_with_limits_is_a_joint_limit_error():
    m = load_machine()
    with pytest.raises(JointLimitError) as e:
        drillrivet.solve(EX.point, [0.0, 1.0, 0.0], m)
    assert isinstance(e.value, SingularNormalError)
    assert e.value.axis in m.checked_axes and e.value.limits[0] < e.value.limits[1]
    assert e.value.branches and e.value.branches[0].reasons


def test_one_pose_fast_path_equals_the_general_path():
    """The plain-float solve of one target and the general (array) path: the same doubles, the
    same branches."""
    from drillrivet.runtime import solve as S

    m = load_machine()
    kin = kinematics(m)
    P, O, _ = sample_targets(m, 30, np.random.default_rng(9))
    for p, o in zip(P, O):
        fast = drillrivet.solve(p.tolist(), o.tolist(), m)
        slow = S._solve(kin, np.array(p), np.array(o), None, False)
        assert fast.axes == slow.axes and fast.q == slow.q and fast.branch == slow.branch
        assert [b.axes for b in fast.branches] == [b.axes for b in slow.branches]
        assert fast.condition == slow.condition and fast.near_singular == slow.near_singular


NUTATING = Path(__file__).parents[1] / "data" / "nutating_table.yaml"


@pytest.mark.parametrize("name", [None, "xyzac", "xyzbc", "headtable", "headhead", NUTATING])
def test_the_three_forms_of_the_check_agree(name):
    """residuals (arrays), check_floats (a loop) and check_line (straight-line, the one-pose
    path) give the same residuals, also for joint values off the solution and for NaN; the
    nutating table's tilted B axis takes the program's Rodrigues steps (derived into the cache)."""
    m = load_machine(name) if name else load_machine()
    kin = drillrivet.application.api.kinematics(m)
    plan = residual.plan_of(kin)
    assert residual_one.one_pose_check(kin).printed        # the module's printed residual_one
    P, O, _ = sample_targets(m, 40, np.random.default_rng(5))
    O = O / np.linalg.norm(O, axis=1)[:, None]
    sol = drillrivet.solve_batch(P, O, m, errors="mask")
    rng = np.random.default_rng(6)
    for i in np.flatnonzero(sol.ok)[:20]:
        q = {a: float(sol.q[a][i]) + (rng.normal(0, 1e-3) if k % 2 else 0.0) for k, a in enumerate(kin.checked)}
        Pi, Oi = tuple(P[i]), tuple(O[i])
        arr = residual.residuals(plan, {a: np.array([v]) for a, v in q.items()}, [np.array([x]) for x in Pi],
                                 [np.array([x]) for x in Oi])
        fl = residual_one.check_floats(plan, q, Pi, Oi)
        ln = residual_one.check_line(plan, q, Pi, Oi)
        assert fl[1:] == pytest.approx((float(arr[0][0]), float(arr[1][0])), rel=1e-12, abs=1e-15)
        assert ln == fl
    q[kin.checked[0]] = float("nan")
    assert residual_one.check_line(plan, q, Pi, Oi)[0] is False


def test_the_one_pose_solution_has_every_field():
    from dataclasses import fields

    from drillrivet.runtime.solve import Solution

    sol = drillrivet.solve(EX.point, EX.normal)
    assert set(vars(sol)) == {f.name for f in fields(Solution)}
    assert sol.to_dict()["near_singular"] is False and sol.condition > 1


def test_no_import_cycle_between_solve_and_batch():
    """batch.py (and the modules it uses) never import solve.py: the rules they share live in
    targets.py (NORM_TOL, NORMALIZE_TOL, CHUNK, validation) and failures.py (the typed errors)."""
    import ast
    from pathlib import Path

    import drillrivet.runtime as rt

    root = Path(rt.__file__).parent
    for name in ("batch.py", "batch_result.py", "batch_runtime.py", "batch_fused.py", "targets.py",
                 "failures.py", "branches.py", "residual.py", "residual_one.py", "refine.py"):
        tree = ast.parse((root / name).read_text())
        mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        mods |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        assert "drillrivet.runtime.solve" not in mods, name
    from drillrivet.runtime import batch, solve, targets

    assert solve.CHUNK is targets.CHUNK and batch.CHUNK is targets.CHUNK
    assert solve.NORM_TOL is targets.NORM_TOL and solve.NORMALIZE_TOL is targets.NORMALIZE_TOL


@pytest.mark.parametrize("point", [[1e13, 0.0, 0.0], [10**400, 0, 0], [float("nan"), 0.0, 0.0],
                                   (float("inf"), 0.0, 0.0), np.array([1e13, 0.0, 0.0])])
def test_the_one_pose_path_refuses_what_the_general_path_refuses(point):
    """Plain floats beyond the +-1e12 rule, NaN, inf, huge ints: the general
    validation's InvalidTargetError (never an OverflowError, never a solution)."""
    from drillrivet.foundation.errors import InvalidTargetError

    with pytest.raises(InvalidTargetError):
        drillrivet.solve(point, [0.0, 0.0, 1.0], "xyzac")


@pytest.mark.parametrize("name", [None, "xyzac", "xyzbc", "headtable", "headhead"])
def test_inverse_one_is_inverse_on_arrays_bit_for_bit(name):
    """The module's one-pose form on Python floats gives the doubles of inverse() on arrays
    (the general path's), both branches, on random reachable targets."""
    m = load_machine(name) if name else load_machine()
    kin = kinematics(m)
    mod = kin.module
    assert mod.ONE_OUTPUTS == residual_one.checked_order(m)
    g = tuple(kin.params[n] for n in mod.PARAMETERS)
    P, O, _ = sample_targets(m, 200, np.random.default_rng(11))
    O = O / np.linalg.norm(O, axis=1)[:, None]
    for s in (1.0, -1.0):
        with np.errstate(all="ignore"):
            arr = mod.inverse(kin.params, *P.T, *O.T, s)
        for i in range(len(P)):
            one = mod.inverse_one(g, *P[i].tolist(), *O[i].tolist(), s)
            assert [float(v) for v in one] == [float(arr[a][i]) for a in mod.ONE_OUTPUTS], i


def test_the_residual_program_keys_follow_the_structure():
    """Each shipped module's RESIDUAL_KEY is its machine plan's program key; different
    structures have different programs (the runtime uses a module's residual_one only on a key match)."""
    keys = set()
    for name in (None, "xyzac", "xyzbc", "headtable", "headhead"):
        kin = kinematics(load_machine(name) if name else load_machine())
        key = residual_one.program_key(residual_one.program(residual.plan_of(kin)))
        assert kin.module.RESIDUAL_KEY == key
        keys.add(key)
    assert len(keys) == 5


def test_the_one_pose_paths_compile_nothing():
    """No exec, compile or source parsing in the one-pose runtime (issue 24): the printed
    functions are the generated module's own."""
    from pathlib import Path

    import drillrivet.runtime as rt

    root = Path(rt.__file__).parent
    names = sorted(p.name for p in root.glob("*.py") if p.name.startswith(("solve", "residual", "robot")))
    assert "residual_one.py" in names and "solve.py" in names
    for name in names:
        text = (root / name).read_text()
        for bad in ("exec(", "compile(", "ast.parse", "eval("):
            assert bad not in text, (name, bad)
