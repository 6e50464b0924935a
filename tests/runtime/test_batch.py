"""solve_batch: the fused path equals the rules of solve bit for bit; errors="mask"; DataFrames."""

import math

import numpy as np
import pytest

from drillrivet import solve, solve_batch
from drillrivet.foundation.errors import InvalidTargetError, JointLimitError, OptionError, SingularNormalError
from drillrivet.models.machine import AXES


def _targets(machine, n, rng):
    from drillrivet.application.workspace import sample_targets
    P, O, _ = sample_targets(machine, n, rng)
    return P, O


def _grid_30_percent_unreachable(machine, rng, n=600):
    """Feasible targets, 30 % of them made unreachable (tilted out of B's limits, or moved far
    out), plus a few invalid normals among the unreachable ones."""
    P, O = _targets(machine, n, rng)
    bad = rng.permutation(n)[: int(0.3 * n)]
    t = np.radians(20)
    O[bad[0::3]] = [-math.sin(t), 0.0, math.cos(t)]       # B = 20 deg
    P[bad[1::3], 2] += 5000.0                              # out of reach in z
    O[bad[2::3][:5]] = [0.0, 1.0, 0.0]                     # singular normal
    O[bad[2::3][5:10]] *= 1.01                             # not unit
    P[bad[2::3][10:12], 0] = np.inf                        # not finite
    P[bad[2::3][12:], 1] -= 5000.0                         # out of reach in y
    return P, O, np.sort(bad)


def test_mask_equals_solve_row_by_row_on_a_30_percent_unreachable_grid(machine, rng):
    P, O, bad = _grid_30_percent_unreachable(machine, rng)
    sol = solve_batch(P, O, machine, errors="mask")
    assert np.flatnonzero(~sol.ok).tolist() == bad.tolist()
    assert sorted(sol.failures) == bad.tolist()
    status = sol.status
    for i in range(len(P)):
        try:
            ref = solve(P[i], O[i], machine)
        except (InvalidTargetError, JointLimitError) as exc:
            assert not sol.ok[i] and type(sol.failures[i]) is type(exc)
            assert sol.failures[i].index == i
            # the same message as solve's, once the batch's "target i: " is taken off
            assert status[i] == str(exc)
            assert all(np.isnan(sol.axes[a][i]) for a in AXES) and sol.branch[i] == 0
            continue
        assert sol.ok[i] and status[i] == "ok" and sol.branch[i] == ref.branch
        for a in AXES:
            assert sol.axes[a][i] == pytest.approx(ref.axes[a], abs=1e-9)


def test_raise_names_the_first_failing_target(machine, rng):
    P, O, bad = _grid_30_percent_unreachable(machine, rng, n=300)
    with pytest.raises((InvalidTargetError, JointLimitError)) as e:
        solve_batch(P, O, machine)
    assert e.value.index == bad[0]


def test_status_of_a_tilted_target_names_b(machine, example):
    t = np.radians(20)
    sol = solve_batch([example.point] * 2, [example.normal, [-math.sin(t), 0, math.cos(t)]], machine,
                      errors="mask")
    assert sol.ok.tolist() == [True, False]
    e = sol.failures[1]
    assert isinstance(e, JointLimitError) and e.axis == "B" and e.value == pytest.approx(20)
    assert sol.status[1].startswith("no feasible branch: axis B = 20 deg is outside its limits [-5, 5] deg")


def _old_rules(machine, P, O, current=None):
    """solve_batch's algorithm before the fused path, from the runtime's own pieces."""
    from drillrivet.runtime.branches import enumerate_branches, select
    from drillrivet.runtime.modules import kinematics
    from drillrivet.runtime.solve import _check_current, validate_targets
    from drillrivet.foundation.units import to_user
    kin = kinematics(machine)
    On = validate_targets(P, O, batch=True)
    table = enumerate_branches(kin, P, On, _check_current(machine, current))
    row, ok = select(table)
    assert ok.all()
    second = row.astype(bool)
    return {a: to_user(np.where(second, table[1].values[a], table[0].values[a]), rotary=a in kin.rotary)
            for a in machine.axes}


@pytest.mark.parametrize("wide, current", [(False, None), (True, None),
                                           (True, {"A2": -210.0, "B": -190.0, "X": 100.0})])
def test_fused_path_is_bit_for_bit_the_old_rules(machine, wide_machine, rng, wide, current):
    m = wide_machine if wide else machine
    P, O = _targets(m, 20000, rng)           # > 2 chunks
    O = O * (1 + rng.uniform(-9e-7, 9e-7, size=(len(O), 1)))
    sol = solve_batch(P, O, m, current=current)
    ref = _old_rules(m, P, O, current)
    for a in AXES:
        assert np.array_equal(sol.axes[a], ref[a]), a


def test_norm_formula_is_einsums_bit_for_bit(rng):
    """validate_targets spells |n|^2 as (dx^2 + dz^2) + dy^2: what einsum computed before."""
    O = rng.normal(size=(10000, 3))
    O /= np.linalg.norm(O, axis=1)[:, None]
    O *= 1 + rng.uniform(-1e-7, 1e-7, size=(len(O), 1))
    mine = (O[:, 0] * O[:, 0] + O[:, 2] * O[:, 2]) + O[:, 1] * O[:, 1]
    assert np.array_equal(mine, np.einsum("ij,ij->i", O, O))


def test_errors_option_is_checked(example):
    with pytest.raises(OptionError, match="errors: must be one of 'raise', 'mask', got 'ignore'"):
        solve_batch([example.point], [example.normal], errors="ignore")


def test_dataframe_in_dataframe_out(machine, rng):
    pd = pytest.importorskip("pandas")
    P, O = _targets(machine, 50, rng)
    O[7] = [0, 0, 2]
    df = pd.DataFrame(np.hstack([P, O]), columns=["x", "y", "z", "dx", "dy", "dz"],
                      index=pd.RangeIndex(100, 150))
    out = solve_batch(df, machine=machine, errors="mask")
    assert isinstance(out, pd.DataFrame) and list(out.columns) == list(AXES) + ["branch", "singular", "status"]
    assert out.index.equals(df.index)
    ref = solve_batch(P, O, machine, errors="mask")
    for a in AXES:
        assert np.array_equal(out[a].to_numpy(), ref.axes[a], equal_nan=True)
    assert out["status"].iloc[7] == ("normal has norm 2; expected a unit vector (within 1e-06; "
                                       "--normalize / normalize=True accept up to 0.001)")
    assert (out["status"].drop(index=107) == "ok").all()
    with pytest.raises(InvalidTargetError, match="target 7: normal has norm 2"):
        solve_batch(df, machine=machine)
    assert "status" not in solve_batch(df.drop(index=107), machine=machine).columns
    with pytest.raises(InvalidTargetError, match="missing dz"):
        solve_batch(df.drop(columns="dz"))


def test_pandas_is_not_imported_by_solve_batch():
    import subprocess
    import sys
    code = ("import sys, drillrivet as d\nd.solve_batch([[-3009, 533, 523]], [[0, 0, 1]], errors='mask')\n"
            "print('pandas' in sys.modules, 'pyarrow' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.split() == ["False", "False"], r.stderr


@pytest.mark.parametrize("short", ["seed000", "headhead", "headtable", "xyzac", "xyzbc"])
@pytest.mark.parametrize("s", [1.0, -1.0])
def test_generated_inverse_into_is_inverse_bit_for_bit(short, rng, s):
    """The one three-address form (written by codegen, symbolic.fused) of every shipped machine:
    every output equal to inverse()'s double on the same arrays (NaN where it is NaN), the
    aliases the same doubles, and solve_batch and the benchmark kernel both call it."""
    from drillrivet.models.machine import load_machine
    from drillrivet.runtime import batch_fused
    from drillrivet.runtime.batch_runtime import _Runtime
    from drillrivet.runtime.modules import kinematics
    kin = kinematics(load_machine(short))
    mod = kin.module
    n = 5000
    P = rng.normal(size=(n, 3)) * 1000
    O = rng.normal(size=(n, 3))
    O /= np.linalg.norm(O, axis=1)[:, None]
    O[:7] = [[0, 0, 1], [0, 1, 0], [1, 0, 0], [0, 0, -1], [0, -1, 0], [-1, 0, 0], [np.nan, 0, 1]]
    args = [P[:, 0], P[:, 1], P[:, 2], O[:, 0], O[:, 1], O[:, 2]]
    out = {a: np.full(n, 7.0) for a in mod.INTO_OUTPUTS}
    with np.errstate(all="ignore"):
        mod.inverse_into(kin.params, *args, s, out, [np.full(n, 7.0) for _ in range(mod.WORK_BUFFERS)])
        ref = mod.inverse(kin.params, *args, s)
    assert set(mod.INTO_OUTPUTS) == set(mod.OUTPUTS) and set(_Runtime.of(kin.machine).checked) <= set(out)
    for a in mod.INTO_OUTPUTS:
        assert np.array_equal(out[a], ref[a], equal_nan=True), a
        assert np.array_equal(out[a].view(np.int64), np.asarray(ref[a]).view(np.int64)), a   # the bits
    for a, b in mod.INTO_ALIASES.items():
        assert np.array_equal(ref[a], ref[b], equal_nan=True)
    (fn, n_work, _), _ = batch_fused._into(mod, _Runtime.of(kin.machine).checked)
    assert fn is mod.inverse_into and n_work == mod.WORK_BUFFERS
    from drillrivet.runtime.solve import kernel_batch
    with np.errstate(all="ignore"):
        got = kernel_batch(P, O, kin.machine, s)
    for k, a in enumerate(mod.INTO_OUTPUTS):
        assert np.array_equal(got[:, k], out[a], equal_nan=True), a

def test_a_cached_machine_gets_the_same_three_address_form(tmp_path, monkeypatch, rng):
    """A machine that is not shipped (float tilted axis: inverse() clamps a radicand with
    maximum/minimum) is written into the cache by the same codegen: its module has an
    inverse_into, solve_batch runs it, and it is inverse()'s doubles on the same arrays."""
    from pathlib import Path
    from drillrivet.models.machine import load_machine
    from drillrivet.runtime import batch_fused
    from drillrivet.runtime.batch_runtime import _Runtime
    from drillrivet.runtime.modules import kinematics
    from drillrivet.symbolic.codegen import generate

    monkeypatch.setenv("DRILLRIVET_CACHE", str(tmp_path / "cache"))
    m = load_machine(Path(__file__).parents[1] / "data" / "nutating_table.yaml")
    path, _ = generate(m)
    assert path.parent == tmp_path / "cache" and "maximum(" in path.read_text()
    mod = kinematics(m).module
    (fn, _, _), _ = batch_fused._into(mod, _Runtime.of(m).checked)
    assert fn is mod.inverse_into
    n = 3000
    P = rng.normal(size=(n, 3)) * 500
    O = rng.normal(size=(n, 3))
    O /= np.linalg.norm(O, axis=1)[:, None]
    args = [P[:, 0], P[:, 1], P[:, 2], O[:, 0], O[:, 1], O[:, 2]]
    for s in (1.0, -1.0):
        out = {a: np.empty(n) for a in mod.INTO_OUTPUTS}
        with np.errstate(all="ignore"):
            mod.inverse_into(kinematics(m).params, *args, s, out, [np.empty(n) for _ in range(mod.WORK_BUFFERS)])
            ref = mod.inverse(kinematics(m).params, *args, s)
        assert 0 < np.isnan(ref["B"]).sum() < n          # unreachable directions among them
        for a in mod.INTO_OUTPUTS:
            assert np.array_equal(out[a], ref[a], equal_nan=True), a
