"""solve_batch's fused path: behaviours mutation testing found unchecked (issue 16).

Each test pins what a user of the batch sees (the typed error of a failing row, its index, the
values of a valid row next to an invalid one) against solve() row by row.
"""

import math

import numpy as np
import pytest

import drillrivet
import drillrivet.application.api
from drillrivet.foundation.errors import InvalidTargetError, JointLimitError
from drillrivet.runtime.batch import solve_columns

EXAMPLE_P = [-3009.117, 533.120, 522.966]
EXAMPLE_N = [-0.0077771, -0.310949, 0.950395]          # |n| = 1 + 2.1e-7: within tolerance, not 1


def _cols(P, N):
    P, N = np.asarray(P, float), np.asarray(N, float)
    return [P[:, 0], P[:, 1], P[:, 2], N[:, 0], N[:, 1], N[:, 2]]


def test_failure_indices_count_from_start(machine):
    """A chunk of a file: failures are keyed (and their ``index`` set) start + row."""
    P = [EXAMPLE_P] * 3
    N = [EXAMPLE_N, [0.0, 0.0, 2.0], EXAMPLE_N]
    sol = solve_columns(_cols(P, N), machine, errors="mask", start=100)
    assert sol.ok.tolist() == [True, False, True]
    assert list(sol.failures) == [101] and sol.failures[101].index == 101
    assert sol.status[1].startswith("normal has norm 2")


def test_invalid_normal_beside_valid_rows_is_an_invalid_target_error(machine):
    """No row near the free axis: an invalid normal is still reported as invalid (not as a
    joint-limit failure of its NaN values), and the valid rows equal solve()'s, whose normal is
    normalised the same way (|n| = 1 + 2.1e-7 and 1 + 8.1e-7)."""
    P = [EXAMPLE_P] * 3
    n = np.array(EXAMPLE_N) / np.linalg.norm(EXAMPLE_N)
    # row 3 is valid but outside the quick screen (|n| = 1 + 0.995e-6 < 1 + 1e-6): checked
    # alone, the invalid row after it must not be reported on it
    N = [EXAMPLE_N, [0.0, 0.0, 2.0], (n * (1 + 6e-7)).tolist(), (n * (1 + 0.995e-6)).tolist(),
         [0.0, 0.0, 0.5]]
    P = [EXAMPLE_P] * len(N)
    out = drillrivet.solve_batch(P, N, machine=machine, errors="mask")
    assert out.ok.tolist() == [True, False, True, True, False]
    for i, norm in ((1, "norm 2"), (4, "norm 0.5")):
        assert type(out.failures[i]) is InvalidTargetError and norm in str(out.failures[i])
        assert out.failures[i].index == i
    for i in (0, 2, 3):
        sol = drillrivet.solve(P[i], N[i], machine=machine)
        for a in sol.axes:
            assert out.axes[a][i] == pytest.approx(sol.axes[a], rel=1e-13, abs=1e-12), (i, a)


@pytest.mark.parametrize("j", [0, 1, 2])
def test_non_finite_point_is_an_invalid_target_error(machine, j):
    bad = list(EXAMPLE_P)
    bad[j] = math.nan if j != 1 else math.inf
    P = [EXAMPLE_P, bad, EXAMPLE_P]
    out = drillrivet.solve_batch(P, [EXAMPLE_N] * 3, machine=machine, errors="mask")
    assert out.ok.tolist() == [True, False, True]
    assert type(out.failures[1]) is InvalidTargetError and "finite" in str(out.failures[1])
    with pytest.raises(InvalidTargetError) as e:
        drillrivet.solve_batch(P, [EXAMPLE_N] * 3, machine=machine)
    assert e.value.index == 1


@pytest.mark.parametrize("side", ["upper", "lower"])
def test_every_axis_beyond_the_same_limit_is_rejected(machine, side):
    """Every checked axis just beyond its upper (or lower) limit: infeasible, single and batch
    (the fused path's quick accept of a whole chunk must not let it through)."""
    sol = drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine=machine)
    rot = {"A1", "A2", "B"}
    lim = {}
    for a, v in sol.q.items():
        v = math.degrees(v) if a in rot else v
        lim[a] = (v - 5.0, v - 1e-3) if side == "upper" else (v + 1e-3, v + 5.0)
    tight = machine.with_limits(**lim)
    with pytest.raises(JointLimitError):
        drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine=tight)
    with pytest.raises(JointLimitError) as e:
        drillrivet.solve_batch([EXAMPLE_P] * 2, [EXAMPLE_N] * 2, machine=tight)
    assert e.value.index == 0


@pytest.mark.parametrize("bad", [["a", "b"], [{}, {}]])
def test_non_numeric_dataframe_column_is_an_invalid_target_error(machine, bad):
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame({"x": [EXAMPLE_P[0]] * 2, "y": [EXAMPLE_P[1]] * 2, "z": bad,
                       "dx": [EXAMPLE_N[0]] * 2, "dy": [EXAMPLE_N[1]] * 2, "dz": [EXAMPLE_N[2]] * 2})
    with pytest.raises(InvalidTargetError, match="column 'z' is not numeric"):
        drillrivet.solve_batch(df, machine=machine)


def test_fallback_without_the_rewritten_closed_form_gives_the_same_values(machine, rng, monkeypatch):
    """A module without a three-address form (codegen could not write inverse_into): the
    generated inverse itself, the same values."""
    from drillrivet.runtime import batch_fused
    from drillrivet.application.workspace import sample_targets

    P, O, _ = sample_targets(machine, 40, rng)
    ref = drillrivet.solve_batch(P, O, machine=machine, errors="mask")
    monkeypatch.setattr(batch_fused, "_into", lambda module, names: (None, {}))
    got = drillrivet.solve_batch(P, O, machine=machine, errors="mask")
    assert got.ok.tolist() == ref.ok.tolist()
    for a in ref.axes:
        assert np.array_equal(got.axes[a], ref.axes[a], equal_nan=True), a


def test_second_branch_and_rotary_wrap_in_the_fused_path(wide_machine, rng):
    """Rotary limits narrower than a turn that exclude the principal A1/A2 (so the second branch
    is taken) or hold only a 2 pi-equivalent (lo above the principal value, hi beyond it by a
    turn): the fused path equals solve() row by row, failures included."""
    from drillrivet.application.workspace import sample_targets

    P, O, _ = sample_targets(wide_machine, 12, rng)
    P = np.vstack([P, [EXAMPLE_P]])
    O = np.vstack([O, [EXAMPLE_N]])
    a2 = math.degrees(drillrivet.solve(EXAMPLE_P, EXAMPLE_N, machine=wide_machine).q["A2"])
    for lim in ((40.0, 200.0), (a2 + 1.0, a2 + 360.5)):
        m = wide_machine.with_limits(A1=lim, A2=lim)
        out = drillrivet.solve_batch(P, O, machine=m, errors="mask")
        assert out.ok[-1]
        for i in range(len(P)):
            try:
                sol = drillrivet.solve(P[i], O[i], machine=m)
            except JointLimitError as exc:
                assert not out.ok[i] and type(out.failures[i]) is type(exc), i
                assert out.status[i] == str(exc), i          # the same values and violations
                assert out.failures[i].value == exc.value and out.failures[i].axis == exc.axis, i
                continue
            assert out.ok[i] and out.branch[i] == sol.branch, (lim, i)
            for a in sol.axes:
                assert out.axes[a][i] == pytest.approx(sol.axes[a], abs=1e-9), (lim, i, a)
    m = wide_machine.with_limits(A1=(40.0, 200.0), A2=(40.0, 200.0))
    assert drillrivet.solve_batch([EXAMPLE_P], [EXAMPLE_N], machine=m).branch.tolist() == [-1]


@pytest.mark.parametrize("scale", [2.0, 0.5, 1 - 1.2e-6, 1 + 1.2e-6])
def test_one_invalid_norm_in_a_chunk_is_reported(machine, scale):
    """A single normal off unit length by more than the 1e-6 tolerance (far, or just past it),
    the other rows valid: that row fails with InvalidTargetError, the others solve."""
    n = np.array(EXAMPLE_N) / np.linalg.norm(EXAMPLE_N)
    N = [n, n * scale, n]
    out = drillrivet.solve_batch([EXAMPLE_P] * 3, N, machine=machine, errors="mask")
    assert out.ok.tolist() == [True, False, True]
    assert type(out.failures[1]) is InvalidTargetError and "expected a unit vector" in str(out.failures[1])


def test_mask_over_several_chunks_keeps_going_after_a_failure(machine):
    """errors="mask" never raises, also when an earlier chunk had a failure."""
    from drillrivet.runtime.batch import CHUNK

    n = CHUNK + 3
    P = np.tile(EXAMPLE_P, (n, 1))
    N = np.tile(EXAMPLE_N, (n, 1))
    N[0] = [0.0, 0.0, 2.0]
    N[CHUNK + 1] = [0.0, 0.0, 2.0]
    out = drillrivet.solve_batch(P, N, machine=machine, errors="mask")
    assert np.flatnonzero(~out.ok).tolist() == [0, CHUNK + 1]
    with pytest.raises(InvalidTargetError) as e:
        drillrivet.solve_batch(P, N, machine=machine)
    assert e.value.index == 0


def test_points_without_normals_is_a_typed_error(machine):
    with pytest.raises(InvalidTargetError, match="normals missing"):
        drillrivet.solve_batch([EXAMPLE_P] * 2, machine=machine)


def test_batch_solution_is_frozen(machine):
    import dataclasses

    out = drillrivet.solve_batch([EXAMPLE_P], [EXAMPLE_N], machine=machine)
    with pytest.raises(dataclasses.FrozenInstanceError):
        out.ok = None


def test_direction_within_the_singular_tolerance_is_singular_in_the_batch(wide_machine):
    """Half the singular tolerance off the free axis: singular (the free axis kept at 0), as
    solve() says, although the fused path's screen sees a non-zero offset."""
    from drillrivet.runtime.branches import SINGULAR_TOL

    k = np.array([0.0, 1.0, 0.0])                      # B's axis
    O = k + 0.5 * SINGULAR_TOL * np.array([0.0, 0.0, 1.0])
    sol = drillrivet.solve(EXAMPLE_P, O, machine=wide_machine)
    assert sol.singular
    out = drillrivet.solve_batch([EXAMPLE_P, EXAMPLE_P], [O, EXAMPLE_N], machine=wide_machine)
    assert out.singular.tolist() == [True, False]
    for a in sol.axes:
        assert out.axes[a][0] == pytest.approx(sol.axes[a], abs=1e-9), a


def test_row_checked_alone_is_not_blamed_for_the_next_rows_point(machine):
    """A valid row outside the quick screen (|n| = 1 + 0.995e-6) checked by itself, followed by a
    row whose point is not finite: only the second fails."""
    n = np.array(EXAMPLE_N) / np.linalg.norm(EXAMPLE_N)
    P = [EXAMPLE_P, EXAMPLE_P, [math.nan, 0.0, 0.0]]
    N = [n, n * (1 + 0.995e-6), n]
    out = drillrivet.solve_batch(P, N, machine=machine, errors="mask")
    assert out.ok.tolist() == [True, True, False] and list(out.failures) == [2]


def test_reported_degrees_are_numpys_degrees_of_q_bit_for_bit(machine, rng):
    """The fused path converts with one multiply by 180/pi: the values written to files are
    np.degrees of the internal radians, bit for bit (on this numpy; a numpy whose degrees
    rounds otherwise fails here)."""
    from drillrivet.application.workspace import sample_targets

    P, O, _ = sample_targets(machine, 3000, rng)
    sol = drillrivet.solve_batch(P, O, machine=machine)
    for a in ("A1", "A2", "B"):
        assert sol.axes[a].tobytes() == np.degrees(sol.q[a]).tobytes(), a


@pytest.mark.parametrize("margin", [0.0, 1e-3])
def test_rotary_above_its_limit_after_the_shift_is_caught_in_the_fused_path(machine, rng, margin):
    """Rotary limits [lo, hi] with every principal A2 at or above lo but some above hi (and
    one exactly at hi when margin = 0): the shift lo + (v - lo) keeps them, the fused path
    must still check them, row by row as solve() does."""
    from drillrivet.application.workspace import sample_targets

    P, O, _ = sample_targets(machine, 40, rng)
    a2 = np.degrees(drillrivet.solve_batch(P, O, machine=machine).q["A2"])
    lo, hi = float(a2.min()) - 1.0, float(np.median(a2)) + margin
    m = machine.with_limits(A1=(lo, hi), A2=(lo, hi))
    out = drillrivet.solve_batch(P, O, machine=m, errors="mask")
    assert 0 < out.ok.sum() < len(P)
    for i in range(len(P)):
        try:
            sol = drillrivet.solve(P[i], O[i], machine=m)
        except JointLimitError:
            assert not out.ok[i], i
            continue
        assert out.ok[i] and out.branch[i] == sol.branch, i
        assert out.axes["A2"][i] == sol.axes["A2"], i


def test_out_reuses_the_arrays_and_gives_the_values_of_a_fresh_call(machine, rng):
    """out=an earlier result: the same doubles, ok, branch and failures as a fresh call (the
    earlier call's failures and branches do not leak into the next), in the same memory."""
    from drillrivet.foundation.errors import OptionError
    from drillrivet.application.workspace import sample_targets

    P, O, _ = sample_targets(machine, 300, rng)
    Pbad = P.copy()
    Pbad[::7, 1] += 5000.0                          # out of the Y limits: failures in call 1
    first = drillrivet.solve_batch(Pbad, O, machine=machine, errors="mask")
    assert not first.ok.all()
    again = drillrivet.solve_batch(P, O, machine=machine, errors="mask", out=first)
    fresh = drillrivet.solve_batch(P, O, machine=machine, errors="mask")
    assert again.ok.all() and not again.failures and first.ok.all()
    for a in fresh.axes:
        assert again.axes[a].tobytes() == fresh.axes[a].tobytes(), a
        assert np.shares_memory(again.axes[a], first.axes[a]), a
    assert again.branch.tolist() == fresh.branch.tolist()
    with pytest.raises(OptionError, match="out: holds 300 targets of axes X, Y") as e:
        drillrivet.solve_batch(P[:10], O[:10], machine=machine, out=first)
    assert "this call needs 10 of X, Y" in str(e.value)
    with pytest.raises(OptionError, match="out: must be a BatchSolution"):
        drillrivet.solve_batch(P, O, machine=machine, out=np.empty((15, 300)))


@pytest.mark.parametrize("lim_deg", [(-35.0, 35.0), (40.0, 200.0), (-5.0, 5.0), (-200.0, 150.0),
                                     (-180.0, 180.0), (10.0, 10.5)])
def test_fused_equivalent_is_the_runtimes_equivalent_bit_for_bit(rng, lim_deg):
    """The fused shift (decided by the chunk's extremes) against the runtime's equivalent():
    the same doubles on random angles around and inside the limits, lo itself, and whole
    chunks inside; True only when every value ends within [lo, hi]."""
    from drillrivet.runtime.batch_fused import _equivalent_inplace
    from drillrivet.runtime.batch_runtime import _Runtime
    from drillrivet.runtime.branches import equivalent

    rt = _Runtime.of(None)
    lo, hi = (math.radians(v) for v in lim_deg)
    t = np.empty(64)
    cases = [rng.uniform(-7.0, 7.0, 64), rng.uniform(lo, min(hi, lo + 6.28), 64),
             np.full(64, lo), rng.uniform(lo - 0.05, lo + 0.05, 64), rng.uniform(lo, lo + 7.0, 64),
             np.append(rng.uniform(lo, hi, 63), hi), np.full(64, lo + 2 * math.pi)]
    for v in cases:
        want = equivalent(v.copy(), lo, hi, None)
        got = v.copy()
        inside = _equivalent_inplace(rt, got, lo, hi, t)
        assert got.tobytes() == want.tobytes(), (lim_deg, v[:3])
        assert inside <= bool(((want >= lo) & (want <= hi)).all())
    assert _equivalent_inplace(rt, rng.uniform(lo, hi, 64), lo, hi, t) == (hi - lo < 2 * math.pi)


def test_repr_leaves_the_output_block_out(machine):
    sol = drillrivet.solve_batch([EXAMPLE_P], [EXAMPLE_N], machine=machine)
    assert "block=" not in repr(sol) and "layout=" not in repr(sol) and "axes=" in repr(sol)


def test_to_dict_has_ok_and_status_only_when_some_target_failed(machine):
    good = drillrivet.solve_batch([EXAMPLE_P] * 2, [EXAMPLE_N] * 2, machine=machine, errors="mask").to_dict()
    assert "ok" not in good and "status" not in good and good["singular"] == [False, False]
    bad = drillrivet.solve_batch([EXAMPLE_P] * 2, [EXAMPLE_N, [0, 0, 2]], machine=machine,
                                 errors="mask").to_dict()
    assert bad["ok"] == [True, False] and bad["status"][0] == "ok" and "norm 2" in bad["status"][1]
    assert bad["branch"] == [1, 0] and math.isnan(bad["axes"]["X_mm"][1])


def test_normals_are_strict_unless_normalize(machine, rng):
    """By default (solve_batch and solve_columns) a normal off unit length by 1e-4 is refused;
    normalize=True divides exactly the rows off by more than 1e-6 (and at most 1e-3) by their
    norm, warns once naming the worst row (counted from start), leaves unit rows' doubles alone,
    and still refuses a row off by more than 1e-3."""
    from drillrivet.foundation.errors import NormalizedWarning
    from drillrivet.application.workspace import sample_targets

    P, O, _ = sample_targets(machine, 6, rng)
    O_off = O.copy()
    O_off[1] *= 1 + 1e-4
    O_off[4] *= 1 - 3e-4                       # the worst
    with pytest.raises(InvalidTargetError, match="target 1: normal has norm"):
        drillrivet.solve_batch(P, O_off, machine=machine)
    with pytest.raises(InvalidTargetError, match="target 1: normal has norm"):
        solve_columns(_cols(P, O_off), machine)
    with pytest.warns(NormalizedWarning, match=r"target 104: normal has norm 0\.9997.*2 normal\(s\) normalised"):
        sol = solve_columns(_cols(P, O_off), machine, normalize=True, start=100)
    plain = drillrivet.solve_batch(P, O, machine=machine)
    for i in range(6):
        if i in (1, 4):
            want = drillrivet.solve(P[i], O_off[i] / np.sqrt(O_off[i] @ O_off[i]), machine=machine)
            for a in want.axes:
                assert sol.axes[a][i] == pytest.approx(want.axes[a], abs=1e-9), (i, a)
        else:
            assert all(sol.axes[a][i] == plain.axes[a][i] for a in plain.axes), i
    O_far = O.copy()
    O_far[2] *= 1 + 2e-3
    with pytest.raises(InvalidTargetError, match="target 2: normal has norm"):
        drillrivet.solve_batch(P, O_far, machine=machine, normalize=True)


def test_out_resets_the_singular_flags(wide_machine, rng):
    """A first call with a singular row (the normal along the free axis), then a call without:
    the reused result reports no singular row (nor the first call's branches)."""
    from drillrivet.runtime.modules import kinematics
    from drillrivet.application.workspace import sample_targets

    P, O, _ = sample_targets(wide_machine, 4, rng)
    O1 = O.copy()
    O1[2] = kinematics(wide_machine).free_vector
    first = drillrivet.solve_batch(P, O1, machine=wide_machine, errors="mask")
    assert first.singular.tolist() == [False, False, True, False]
    again = drillrivet.solve_batch(P, O, machine=wide_machine, errors="mask", out=first)
    fresh = drillrivet.solve_batch(P, O, machine=wide_machine, errors="mask")
    assert again.singular.tolist() == fresh.singular.tolist() == [False] * 4
    assert again.branch.tolist() == fresh.branch.tolist() and again.ok.all()


def test_normalize_warning_points_at_the_callers_line_and_strict_by_default(machine):
    """Whichever entry point (drillrivet.solve_batch, drillrivet.solve_columns, the runtime's
    solve_batch), the NormalizedWarning names this file; the runtime's own default is strict."""
    import warnings

    from drillrivet.runtime import batch

    P, O = [EXAMPLE_P], [[v * (1 + 1e-4) for v in EXAMPLE_N]]
    with pytest.raises(InvalidTargetError, match="normal has norm"):
        batch.solve_batch(P, O, machine)
    for call in (lambda: drillrivet.solve_batch(P, O, machine=machine, normalize=True),
                 lambda: drillrivet.application.api.solve_columns(_cols(P, O), machine, normalize=True),
                 lambda: batch.solve_batch(P, O, machine, normalize=True)):
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            call()
        assert len(w) == 1 and (w[0].filename, w[0].lineno) == (__file__, call.__code__.co_firstlineno), \
            [(x.filename, x.lineno) for x in w]
