"""Batch inverse kinematics: :func:`solve_batch`, fused, with ``errors="raise" | "mask"``.

The same rules as :func:`drillrivet.runtime.solve.solve` (validation, both branches, rotary
2 pi-equivalents, every joint and POGO column within its limits, selection), in fewer passes
over the data, chunk by chunk:

1. validation: ``|n|^2 = (dx^2 + dz^2) + dy^2`` (einsum's order) into work buffers, range checks
   as reductions, the normals normalised as :func:`drillrivet.runtime.solve.validate_targets`
   does; the squares also screen for directions near the free axis (those chunks take the
   general path, which solves them as singular);
2. the principal branch by the generated closed form's three-address form ``inverse_into``
   (written by codegen, :mod:`drillrivet.symbolic.fused`; bit for bit ``inverse``) straight
   into the chunk's columns of one output block (the checked axes, linear first, then the rotary ones in degrees): no copy;
3. 2 pi-equivalents once per distinct rotary array and limits (A1 is A2 in the closed form),
   decided for the whole chunk by its extremes (the shift ``lo + (v - lo)`` is monotone), which
   also prove the rotary rows inside their limits;
4. every limit of every remaining axis in four ufunc calls over the block (``lo <= q <= hi``
   as a (rows, m) comparison reduced over the axes), not four per axis;
5. the second branch only where the principal one is infeasible (without ``current``), by the
   general path of :mod:`drillrivet.runtime.branches`; with ``current`` every row takes the
   general path.

The values are those of :func:`drillrivet.runtime.branches.evaluate_branch` bit for bit (the same
operations in the same order on the same doubles), so files written before parse back to the
same doubles.

``errors="mask"``: instead of raising on the first failing target, the result has ``ok`` (bool
per target), NaN axes where not ok, ``branch`` 0 there, and ``failures``: for each failed
target the typed error :func:`solve` would raise (:class:`~drillrivet.foundation.errors.InvalidTargetError`,
:class:`~drillrivet.foundation.errors.SingularNormalError` or :class:`~drillrivet.foundation.errors.JointLimitError`
with ``axis``, ``value``, ``limits`` and every branch's ``violations``), ``index`` set.

DataFrames: ``solve_batch(df)`` with columns ``x, y, z, dx, dy, dz`` returns a DataFrame with
``df``'s index: ``df``'s other columns (passed through), the axes, ``branch``, ``singular``
(and a ``status`` column with ``errors="mask"``); pandas is imported only when a DataFrame is
passed.

Example
-------
>>> from drillrivet.models.machine import load_machine
>>> sol = solve_batch([[-3009.117, 533.120, 522.966]] * 2,
...                   [[-0.0077771, -0.310949, 0.950395], [0, 0, 2]], load_machine(), errors="mask")
>>> sol.ok.tolist(), round(float(sol.axes["X"][0]), 3), bool(np.isnan(sol.axes["X"][1]))
([True, False], -199.387, True)
>>> sol.status[1]
'normal has norm 2; expected a unit vector (within 1e-06; --normalize / normalize=True accept up to 0.001)'
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import DrillrivetError, InvalidTargetError, OptionError
from drillrivet.models.machine import Machine
from drillrivet.runtime import batch_fused as _fused
from drillrivet.runtime.batch_result import BatchSolution
from drillrivet.runtime.batch_runtime import _Runtime

__all__ = ["solve_batch", "BatchSolution", "CHUNK", "INPUT_COLUMNS"]

from drillrivet.runtime.targets import CHUNK  # noqa: E402 - rows per chunk (one home)
#: the columns of a DataFrame (or batch file) of targets
INPUT_COLUMNS = ("x", "y", "z", "dx", "dy", "dz")
ERRORS = ("raise", "mask")


def _is_frame(obj) -> bool:
    return hasattr(obj, "columns") and hasattr(obj, "dtypes") and not isinstance(obj, np.ndarray)


def solve_batch(points, normals=None, machine: Machine | None = None,
                current: Mapping[str, float] | None = None, *, errors: str = "raise",
                normalize: bool = False, out: BatchSolution | None = None):
    """Vectorised :func:`drillrivet.runtime.solve.solve` over N targets, same selection rules.

    ``points``, ``normals``: (N, 3) arrays (mm, bracket frame), or ``points`` a DataFrame with
    columns ``x, y, z, dx, dy, dz`` and ``normals`` omitted (the result is then a DataFrame of
    ``df``'s other columns, the axes, ``branch``, ``singular`` and, when ``errors="mask"``,
    ``status``). ``errors="raise"``: the first
    infeasible or invalid target (the lowest index) raises its typed error with ``index`` set;
    ``"mask"``: see
    :class:`BatchSolution`. ``normalize``: accept normals off unit length by up to 1e-3
    (normalised, one :class:`~drillrivet.foundation.errors.NormalizedWarning` naming the worst).
    ``out``: an earlier :class:`BatchSolution` of the same machine layout and N whose arrays are
    overwritten and returned (no fresh memory: repeated solves of the same size, e.g. Monte
    Carlo studies); its values are undefined if the call raises.

    >>> from drillrivet.models.machine import load_machine
    >>> P, O = [[-3009.117, 533.120, 522.966]], [[-0.0077771, -0.310949, 0.950395]]
    >>> first = solve_batch(P, O, load_machine())
    >>> again = solve_batch([[-3009.117, 533.120, 500.0]], O, load_machine(), out=first)
    >>> bool(np.shares_memory(again.axes["Z1"], first.axes["Z1"])), round(float(first.axes["Z1"][0]), 3)
    (True, -216.868)
    """
    _check_errors(errors)
    if normals is None and _is_frame(points):
        if out is not None:
            raise OptionError("out", "is for arrays of targets, not a DataFrame")
        return _solve_frame(points, machine, current, errors, normalize)
    from drillrivet.runtime.targets import as_targets as _as_targets

    if normals is None:
        raise InvalidTargetError("solve_batch(points, normals): normals missing (or pass a DataFrame "
                                 "with columns x, y, z, dx, dy, dz)")
    P, O = _as_targets(points, normals, copy=False)
    cols = [P[:, 0], P[:, 1], P[:, 2], O[:, 0], O[:, 1], O[:, 2]]
    return solve_columns(cols, machine, current, errors=errors, normalize=normalize, out=out)


def _check_errors(errors) -> None:
    if not isinstance(errors, str) or errors not in ERRORS:
        raise OptionError("errors", f"must be one of {', '.join(map(repr, ERRORS))}, got {errors!r}")


def _normalized(cols, offset: int):
    """normalize=True: the normal columns with every row off unit length by more than
    NORM_TOL and at most NORMALIZE_TOL divided by its norm (copies; the others untouched, so
    unit rows keep their doubles), and one NormalizedWarning naming the worst row, worded as
    :func:`drillrivet.runtime.solve.validate_targets` words it."""
    from drillrivet.runtime.targets import NORM_TOL, NORMALIZE_TOL

    with np.errstate(invalid="ignore", over="ignore"):
        norm = np.sqrt(cols[3] * cols[3] + cols[4] * cols[4] + cols[5] * cols[5])
        off = np.abs(norm - 1)
        fix = (off > NORM_TOL) & (off <= NORMALIZE_TOL)
    if not fix.any():
        return cols
    import warnings

    from drillrivet.foundation.errors import NormalizedWarning

    i = int(np.argmax(np.where(fix, off, -1)))
    warnings.warn(f"target {i + offset}: normal has norm {norm[i]:.9g}; normalised (normalize=True "
                  f"accepts up to {NORMALIZE_TOL:g}; {int(fix.sum())} normal(s) normalised)",
                  NormalizedWarning, stacklevel=_caller_level())
    out = list(cols[:3])
    for c in cols[3:]:
        c = np.array(c, dtype=float)
        c[fix] /= norm[fix]
        out.append(c)
    return out


def _caller_level() -> int:
    """:func:`drillrivet.runtime.targets.caller_level` seen from this module's caller."""
    from drillrivet.runtime.targets import caller_level

    return caller_level() - 1          # one frame more: this one


def _solve_frame(df, machine, current, errors, normalize):
    missing = [c for c in INPUT_COLUMNS if c not in df.columns]
    if missing:
        raise InvalidTargetError(f"DataFrame needs columns {', '.join(INPUT_COLUMNS)}; missing "
                                 f"{', '.join(missing)}")
    cols = []
    for c in INPUT_COLUMNS:
        try:
            cols.append(np.asarray(df[c], dtype=float))
        except (TypeError, ValueError):
            raise InvalidTargetError(f"DataFrame column {c!r} is not numeric") from None
    sol = solve_columns(cols, machine, current, errors=errors, normalize=normalize)
    import pandas as pd

    # the input's other columns first (ids, labels: passed through), then the answer
    data = {c: np.asarray(df[c]) for c in df.columns if c not in INPUT_COLUMNS}
    out = {**sol.axes, "branch": np.asarray(sol.branch),
           "singular": (np.zeros(len(sol.branch), bool) if sol.singular is None
                        else np.asarray(sol.singular, bool))}
    if errors == "mask":
        out["status"] = sol.status
    clash = sorted(set(data) & set(out), key=str)
    if clash:
        raise InvalidTargetError(f"DataFrame column {clash[0]!r} is also an output column (the "
                                 f"axes, branch, singular, status): rename it")
    return pd.DataFrame({**data, **out}, index=getattr(df, "index", None))



def solve_columns(cols, machine: Machine | None = None, current: Mapping[str, float] | None = None,
                  *, errors: str = "raise", start: int = 0, normalize: bool = False,
                  out: BatchSolution | None = None) -> BatchSolution:
    """:func:`solve_batch` on six (N,) columns px, py, pz, dx, dy, dz (any strides).

    ``start`` is added to the reported indices (chunks of a file); ``out`` as in
    :func:`solve_batch`.
    """
    _check_errors(errors)
    rt = _Runtime.of(machine)
    machine, params = rt.machine, rt.params
    cur = rt.check_current(current)
    cols = [np.asarray(c, dtype=float) for c in cols]
    n = len(cols[0])
    if n == 0:
        raise InvalidTargetError("no targets (empty arrays)")
    if normalize:
        cols = _normalized(cols, start)
    names = rt.names
    free_row = names.index(rt.kin.free_axis)
    lim = np.array([machine.limits(a) for a in names])
    lo, hi = lim[:, 0:1].copy(), lim[:, 1:2].copy()
    rot = [k for k, a in enumerate(names) if a in rt.rotary]
    deg_of = {a: k for k, a in enumerate(a for a in machine.axes if a in rt.rotary)}
    deg_rows = [(j, deg_of[a]) for j, a in enumerate(names) if a in deg_of]
    n_lin = len(names) - len(rot)        # block rows: the linear axes first
    layout = (names, tuple(deg_of), tuple(machine.locked), n)
    block, branch, ok, singular, near, cond = _outputs(out, layout)
    failures: dict[int, DrillrivetError] = {}
    m = min(CHUNK, n)
    into, same = _fused._into(rt.kin.module, rt.checked)
    rt.same = same
    n_work = 0 if into is None else into[1] + len(into[2])
    work = [np.empty(m) for _ in range(max(n_work, 2))]
    vbuf = [np.empty(m) for _ in range(3)]          # the validation's squares, then normals
    bad = np.empty((len(names), m), dtype=bool)
    bad2 = np.empty((len(names), m), dtype=bool)
    raising = errors == "raise"          # raise: the chunk's first failure, once masked
    rows = list(block[:len(names)])
    deg = list(block[len(names):])
    for i0 in range(0, n, CHUNK):
        if raising and failures:
            raise failures[min(failures)]
        i1 = min(i0 + CHUNK, n)
        out = block[:len(names), i0:i1]
        c = [v[i0:i1] for v in cols]
        clean = _fused._chunk(rt, c, out, cur, lo, hi, rot, n_lin, into, same, work, vbuf, bad, bad2,
                       branch[i0:i1], ok[i0:i1], singular[i0:i1], i0 + start, failures,
                       cond[i0:i1])
        np.greater(cond[i0:i1], 1.0 / rt.near_tol, out=near[i0:i1])
        if not clean:
            _fused._unreachable(rt, c, out[free_row], ok[i0:i1], branch[i0:i1], i0 + start, failures)
        for j, r in deg_rows:
            np.multiply(out[j], _fused._DEG, out=deg[r][i0:i1])
    if raising and failures:
        raise failures[min(failures)]
    q = {a: rows[names.index(a)] for a in rt.checked}
    for (a, v), row in zip(machine.locked.items(), block[len(names) + len(deg_of):]):
        row[...] = float(v)
        q[a] = row
    axes = {a: (deg[deg_of[a]] if a in deg_of else q[a]) for a in machine.axes}
    units = {a: "deg" if a in rt.rotary else "mm" for a in machine.axes}
    if failures:
        cond[~ok] = np.nan
        near[~ok] = False
    return BatchSolution(axes, branch, q, singular, ok, failures, start, units, block, layout, near, cond)


def _outputs(reuse, layout):
    """(block, branch, ok, singular, near_singular, condition) for ``layout`` = (checked axes,
    rotary axes reported in degrees, locked axes, N): fresh, or those of ``reuse`` (an earlier
    BatchSolution of this layout, every array writable), reset. The block holds the checked axes
    (linear first), the degrees and the locked axes' values, one row each, padded so that the
    rows do not share cache sets; each chunk is solved straight into its columns."""
    names, deg, locked, n = layout
    if reuse is None:
        block = np.empty((len(names) + len(deg) + len(locked), n + _fused._PAD))[:, :n]
        return (block, np.ones(n, dtype=np.int8), np.ones(n, dtype=bool), np.zeros(n, dtype=bool),
                np.zeros(n, dtype=bool), np.empty(n))
    if not isinstance(reuse, BatchSolution) or reuse.block is None:
        raise OptionError("out", f"must be a BatchSolution returned by solve_batch, got {type(reuse).__name__}")
    if reuse.layout != layout:
        raise OptionError("out", f"holds {reuse.layout[-1]} targets of axes {', '.join(reuse.layout[0])}; "
                          f"this call needs {n} of {', '.join(names)}")
    arrays = {"block": reuse.block, "branch": reuse.branch, "ok": reuse.ok, "singular": reuse.singular,
              "near_singular": reuse.near_singular, "condition": reuse.condition,
              **{f"axes[{a!r}]": v for a, v in reuse.axes.items()}, **{f"q[{a!r}]": v for a, v in reuse.q.items()}}
    frozen = [k for k, v in arrays.items() if v is None or not np.asarray(v).flags.writeable]
    if frozen:
        raise OptionError("out", f"holds read-only arrays ({', '.join(frozen[:3])}"
                          f"{', ...' if len(frozen) > 3 else ''}): solve_batch would overwrite them; "
                          "pass a writable result or none")
    reuse.branch[...] = 1
    reuse.ok[...] = True
    reuse.singular[...] = False
    reuse.near_singular[...] = False
    return reuse.block, reuse.branch, reuse.ok, reuse.singular, reuse.near_singular, reuse.condition
