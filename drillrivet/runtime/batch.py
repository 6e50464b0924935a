"""Batch inverse kinematics: :func:`solve_batch`, fused, with ``errors="raise" | "mask"``.

The same rules as :func:`drillrivet.runtime.solve.solve` (validation, both branches, rotary
2 pi-equivalents, every joint and POGO column within its limits, selection), in fewer passes
over the data, chunk by chunk:

1. validation: ``|n|^2 = (dx^2 + dz^2) + dy^2`` (einsum's order) into work buffers, range checks
   as reductions, the normals normalised as :func:`drillrivet.runtime.solve.validate_targets`
   does; the squares also screen for directions near the free axis (those chunks take the
   general path, which solves them as singular);
2. the principal branch by the generated closed form (rewritten to write into buffers, bit for
   bit: :mod:`drillrivet.runtime.exact_into`) straight into the chunk's columns of one output
   block (the checked axes, linear first, then the rotary ones in degrees): no copy;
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
target the typed error :func:`solve` would raise (:class:`~drillrivet.errors.InvalidTargetError`,
:class:`~drillrivet.errors.SingularNormalError` or :class:`~drillrivet.errors.JointLimitError`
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

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from drillrivet.errors import DrillrivetError, InvalidTargetError, OptionError
from drillrivet.models.machine import Machine

__all__ = ["solve_batch", "BatchSolution", "CHUNK", "INPUT_COLUMNS"]

#: rows per chunk: keeps the temporaries of one chunk in cache
CHUNK = 8192
#: the columns of a DataFrame (or batch file) of targets
INPUT_COLUMNS = ("x", "y", "z", "dx", "dy", "dz")
ERRORS = ("raise", "mask")
#: |n|^2 surely within the unit tolerance of validate_targets (margins against rounding)
_SCREEN_LO, _SCREEN_HI = (1 - 0.99e-6) ** 2, (1 + 0.99e-6) ** 2


@dataclass(frozen=True)
class BatchSolution:
    """Chosen values for N targets: ``axes[name]`` (N,) arrays of the reported axes in output
    order (mm, deg); ``branch`` (N,) of +-1 (0 where not ok); ``q`` the internal joint vectors
    (mm, rad, virtual joints and columns included); ``singular`` (N,) bool: the direction was
    along the free axis, which kept its current value.

    With ``errors="mask"``: ``ok`` (N,) bool, NaN values where not ok, and ``failures``
    {index: the typed error of that target} (indices counted from ``start``).

    The arrays of ``axes`` and ``q`` are rows of one block allocated per call (one fresh
    allocation instead of one per axis); keeping any of them keeps the block. ``out=`` an
    earlier result of the same layout (machine axes, N) reuses its arrays: they are overwritten.
    """

    axes: dict[str, np.ndarray]
    branch: np.ndarray
    q: dict[str, np.ndarray]
    singular: np.ndarray | None = None
    ok: np.ndarray | None = None
    failures: dict[int, DrillrivetError] = field(default_factory=dict)
    start: int = 0                      # index of the first target (a chunk of a file)
    units: Mapping[str, str] = field(default_factory=dict)   # axis -> "mm" or "deg"
    block: np.ndarray | None = field(default=None, repr=False, compare=False)  # rows of axes, q
    layout: tuple = field(default=(), repr=False, compare=False)  # (block rows, N): reuse (out=)

    def as_array(self) -> np.ndarray:
        """(N, number of reported axes), columns in the machine's output order."""
        return np.column_stack([self.axes[a] for a in self.axes])

    def to_dict(self) -> dict:
        """The result as data (lists), units in the key names (``X_mm``, ``A2_deg``); with
        ``errors="mask"`` also ``ok`` and ``status`` per target.

        >>> from drillrivet.models.machine import load_machine
        >>> d = solve_batch([[-3009.117, 533.120, 522.966]], [[-0.0077771, -0.310949, 0.950395]],
        ...                 load_machine()).to_dict()
        >>> [round(v, 4) for v in d["axes"]["A2_deg"]], d["branch"]
        ([18.1164], [1])
        """
        d = {"axes": {_unit_key(a, self.units): np.asarray(v, float).tolist() for a, v in self.axes.items()},
             "branch": np.asarray(self.branch).tolist(),
             "singular": None if self.singular is None else np.asarray(self.singular).tolist()}
        if self.ok is not None and self.failures:
            d["ok"] = np.asarray(self.ok).tolist()
            d["status"] = self.status
        return d

    @property
    def status(self) -> list[str]:
        """Per target: ``"ok"``, or the message of its error."""
        out = ["ok"] * len(self.branch)
        for i, e in self.failures.items():
            out[i - self.start] = _status(e)
        return out


def _unit_key(axis: str, units: Mapping[str, str]) -> str:
    u = units.get(axis)
    return f"{axis}_{u}" if u else axis


def _status(exc: DrillrivetError) -> str:
    s = str(exc)
    idx = getattr(exc, "index", None)
    return s.replace(f"target {idx}: ", "", 1) if idx is not None else s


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
    (normalised, one :class:`~drillrivet.errors.NormalizedWarning` naming the worst).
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
    from drillrivet.runtime.solve import _as_targets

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
    from drillrivet.runtime.solve import NORM_TOL, NORMALIZE_TOL

    with np.errstate(invalid="ignore", over="ignore"):
        norm = np.sqrt(cols[3] * cols[3] + cols[4] * cols[4] + cols[5] * cols[5])
        off = np.abs(norm - 1)
        fix = (off > NORM_TOL) & (off <= NORMALIZE_TOL)
    if not fix.any():
        return cols
    import warnings

    from drillrivet.errors import NormalizedWarning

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
    """The ``stacklevel`` of a warning issued by this module's caller that points at the first
    frame outside drillrivet (the user's line, whichever public entry point they called)."""
    import sys

    f, level = sys._getframe(2), 2
    while f is not None and f.f_globals.get("__name__", "").startswith("drillrivet."):
        f, level = f.f_back, level + 1
    return level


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


@dataclass
class _Runtime:
    """What the batch path needs of the IK runtime, in one place (the runtime's own functions)."""

    kin: object                        # drillrivet.runtime.modules.Kinematics
    machine: Machine
    params: dict
    names: tuple                       # the checked axes in block order: linear, then rotary
    checked: tuple                     # the checked axes in the runtime's order
    rotary: frozenset
    inverse: object                    # the generated closed form, inverse(p, px..dz, s) -> dict
    singular_tol: float
    free_index: int | None             # 0, 1, 2: the free axis is x, y or z; None: another axis
    norm2: tuple                       # |n|^2 within the unit tolerance (validate_targets')

    @classmethod
    def of(cls, machine: Machine | None) -> "_Runtime":
        from drillrivet.models.machine import default_machine
        from drillrivet.runtime.branches import SINGULAR_TOL
        from drillrivet.runtime.modules import kinematics

        kin = kinematics(machine or default_machine())
        checked = tuple(kin.checked)
        names = tuple(sorted(checked, key=lambda a: a in kin.rotary))
        from drillrivet.runtime.solve import _NORM2_HI, _NORM2_LO

        free = np.asarray(kin.free_vector, float)
        axis = int(np.flatnonzero(free)[0]) if np.count_nonzero(free) == 1 else None  # unit vector
        return cls(kin, kin.machine, kin.params, names, checked, kin.rotary, kin.module.inverse,
                   SINGULAR_TOL, axis, (_NORM2_LO, _NORM2_HI))

    def check_current(self, current):
        from drillrivet.runtime.solve import _check_current

        return _check_current(self.machine, current)

    def validate(self, P, O, offset):
        """validate_targets: the normalised normals, or its typed error for the first bad row."""
        from drillrivet.runtime.solve import validate_targets

        return validate_targets(P, O, offset=offset, batch=True)

    def evaluate(self, P, O, s, cur):
        from drillrivet.runtime.branches import evaluate_branch

        return evaluate_branch(self.kin, P, O, s, cur)

    def branch_values(self, values, violated, feasible, cost=None):
        from drillrivet.runtime.branches import BranchValues

        return BranchValues(values, violated, feasible, cost, np.zeros(len(feasible), dtype=bool))

    def infeasible(self, evs, i, O, index) -> DrillrivetError:
        from drillrivet.runtime.solve import _raise_infeasible

        try:
            _raise_infeasible(self.kin, evs, i, O, index=index)
        except DrillrivetError as exc:
            return exc
        raise AssertionError("unreachable")

    def prefer_second(self, ev1, ev2):
        from drillrivet.runtime.branches import select

        return select([ev1, ev2])[0].astype(bool)

    def equivalent(self, v, lo, hi):
        from drillrivet.runtime.branches import equivalent

        return equivalent(v, lo, hi, None)

    def off_free_axis2_min(self, sq, xz):
        """min |O x free|^2 from the squares (dx^2, dy^2, dz^2) of an axis-aligned free axis
        (``xz`` = dx^2 + dz^2, computed already), or None (another axis: the cross product is
        needed)."""
        k = self.free_index
        if k is None:
            return None
        if k == 1:
            return xz.min()
        a, b = [sq[j] for j in range(3) if j != k]
        return (a + b).min()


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
    block, branch, ok, singular = _outputs(out, layout)
    failures: dict[int, DrillrivetError] = {}
    m = min(CHUNK, n)
    into, same, n_work = _into(rt.inverse, rt.checked)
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
        clean = _chunk(rt, c, out, cur, lo, hi, rot, n_lin, into, same, work, vbuf, bad, bad2,
                       branch[i0:i1], ok[i0:i1], singular[i0:i1], i0 + start, failures)
        if not clean:
            _unreachable(rt, c, out[free_row], ok[i0:i1], branch[i0:i1], i0 + start, failures)
        for j, r in deg_rows:
            np.multiply(out[j], _DEG, out=deg[r][i0:i1])
    if raising and failures:
        raise failures[min(failures)]
    q = {a: rows[names.index(a)] for a in rt.checked}
    for (a, v), row in zip(machine.locked.items(), block[len(names) + len(deg_of):]):
        row[...] = float(v)
        q[a] = row
    axes = {a: (deg[deg_of[a]] if a in deg_of else q[a]) for a in machine.axes}
    units = {a: "deg" if a in rt.rotary else "mm" for a in machine.axes}
    return BatchSolution(axes, branch, q, singular, ok, failures, start, units, block, layout)


def _outputs(reuse, layout):
    """(block, branch, ok, singular) for ``layout`` = (checked axes, rotary axes reported in
    degrees, locked axes, N): fresh, or those of ``reuse`` (an earlier BatchSolution of this
    layout), reset. The block holds the checked axes (linear first), the degrees and the locked
    axes' values, one row each, padded so that the rows do not share cache sets; each chunk is
    solved straight into its columns."""
    names, deg, locked, n = layout
    if reuse is None:
        block = np.empty((len(names) + len(deg) + len(locked), n + _PAD))[:, :n]
        return block, np.ones(n, dtype=np.int8), np.ones(n, dtype=bool), np.zeros(n, dtype=bool)
    if not isinstance(reuse, BatchSolution) or reuse.block is None:
        raise OptionError("out", f"must be a BatchSolution returned by solve_batch, got {type(reuse).__name__}")
    if reuse.layout != layout:
        raise OptionError("out", f"holds {reuse.layout[-1]} targets of axes {', '.join(reuse.layout[0])}; "
                          f"this call needs {n} of {', '.join(names)}")
    reuse.branch[...] = 1
    reuse.ok[...] = True
    reuse.singular[...] = False
    return reuse.block, reuse.branch, reuse.ok, reuse.singular


def _chunk(rt, c, out, cur, lo, hi, rot, n_lin, into, same, work, vbuf, bad, bad2, branch, ok,
           singular, offset, failures) -> bool:
    """One chunk of targets (columns ``c``) solved into ``out`` (checked axes x rows); True when
    every row took the fused path and is within its limits (no NaN anywhere)."""
    names = rt.names
    mlen = len(c[0])
    w = [b[:mlen] for b in work]
    vb = [b[:mlen] for b in vbuf] + w[:2]          # the closed form's work buffers are free here
    On, valid, near_free = _validate(rt, c, offset, failures, vb)
    if cur is not None or valid is not None or near_free:
        _general(rt, c, On, valid, cur, out, branch, ok, singular, offset, failures)
        return False
    if into is not None:
        into(rt.params, c[0], c[1], c[2], On[0], On[1], On[2], 1.0,
             {a: out[j] for j, a in enumerate(names)}, w)
    else:
        raw = rt.inverse(rt.params, c[0], c[1], c[2], On[0], On[1], On[2], 1.0)
        for j, a in enumerate(names):
            out[j] = raw[a]
    done: dict = {}
    inside = True                        # every rotary row proven within its limits
    for j in rot:
        key = (same.get(names[j], names[j]), lo[j, 0], hi[j, 0])
        if key in done:
            np.copyto(out[j], out[done[key]])
        else:
            inside &= _equivalent_inplace(rt, out[j], float(lo[j, 0]), float(hi[j, 0]), w[0])
            done[key] = j
    # every limit at once: two reductions over the block (its linear rows when the rotary ones
    # are proven inside) decide a chunk inside its limits (a NaN fails them too)
    k = n_lin if inside else len(names)
    blk = out[:k]
    if (blk.min(axis=1, keepdims=True) >= lo[:k]).all() and (blk.max(axis=1, keepdims=True) <= hi[:k]).all():
        return True
    if not np.isfinite(c[0].sum() + c[1].sum() + c[2].sum()):
        # a non-finite point: the chunk again by the general path, validated row by row
        On, valid, _ = _validate(rt, c, offset, failures, vb, recheck=True)
        _general(rt, c, On, valid, cur, out, branch, ok, singular, offset, failures)
        return False
    b, b2 = bad[:, :mlen], bad2[:, :mlen]
    np.less(out, lo, out=b)
    np.greater(out, hi, out=b2)
    np.logical_or(b, b2, out=b)
    idx = np.flatnonzero(np.logical_or.reduce(b, axis=0))
    _second(rt, c, On, idx, out, b, branch, ok, offset, failures)
    return False


def _unreachable(rt, c, free, ok, branch, offset, failures) -> None:
    """Rows whose free axis is NaN although no failure was recorded: a direction the rotary
    axes cannot reach (tilted axes); recorded as the runtime's typed error, never a NaN."""
    if not np.isnan(free.sum()):
        return
    from drillrivet.runtime.solve import unreachable_error

    for i in np.flatnonzero(np.isnan(free) & ok):
        O = np.array([c[3][i], c[4][i], c[5][i]])
        failures[offset + int(i)] = unreachable_error(rt.kin, O / np.linalg.norm(O), offset + int(i), True)
        ok[i] = False
        branch[i] = 0


_2PI = 2 * math.pi
#: radians to degrees: np.degrees(x) is x * (180 / pi), bit for bit (a test checks)
_DEG = 180.0 / math.pi
#: doubles of padding per output row
_PAD = 64
_INTO: dict = {}


def _into(inverse, names):
    """The closed form's inverse rewritten to write the checked axes into rows of the block
    (bit for bit, :mod:`drillrivet.runtime.exact_into`), compiled once; (None, {}, 0) if it cannot be."""
    from drillrivet.runtime.exact_into import Unsupported, compile_into

    key = (inverse, names)
    if key not in _INTO:
        try:
            fn, _, n_work = compile_into(inverse, keep=names)
            same = dict(getattr(fn, "aliases", {}))
            _INTO[key] = (fn, same, n_work)
        except (Unsupported, OSError, TypeError, SyntaxError):
            _INTO[key] = (None, {}, 0)
    return _INTO[key]


def _equivalent_inplace(rt, v: np.ndarray, lo: float, hi: float, t: np.ndarray) -> bool:
    """``v[...] = equivalent(v, lo, hi)`` (the runtime's, without current) with ``t`` a work
    buffer of v's length; True when every value is then proven within ``[lo, hi]``.

    The runtime's value is ``lo + mod(v - lo, 2 pi)``, where the mod is exact when
    ``0 <= v - lo < 2 pi``; ``x -> x - lo`` and ``x -> x + lo`` are monotone in floating point,
    so the extremes of ``v`` decide that (and ``<= hi``) for the whole chunk without a pass."""
    if hi - lo < _2PI:
        vmin, vmax = v.min(), v.max()
        if vmin - lo >= 0.0 and vmax - lo < _2PI:
            if (vmax - lo) + lo <= hi:      # and (vmin - lo) + lo >= lo: all inside
                np.subtract(v, lo, out=v)
                np.add(v, lo, out=v)
                return True
            np.subtract(v, lo, out=t)
            np.add(t, lo, out=t)
            np.copyto(v, t, where=t <= hi)
            return False
    v[...] = rt.equivalent(v, lo, hi)
    return False


def _validate(rt, c, offset, failures, buf, recheck=False):
    """(normalised normals (3 arrays), valid, near_free): ``valid`` None when every target is
    valid, else a mask with the failures recorded; ``near_free``: some direction may be along the
    free axis (the chunk then takes the general path, which solves it as singular). ``buf``: five
    work arrays of the chunk's length (the normals are returned in three of them)."""
    _NORM2_LO, _NORM2_HI = rt.norm2
    px, py, pz, dx, dy, dz = c
    s0, s1, s2, xz, n2 = buf
    np.multiply(dx, dx, out=s0)
    np.multiply(dy, dy, out=s1)
    np.multiply(dz, dz, out=s2)
    np.add(s0, s2, out=xz)
    np.add(xz, s1, out=n2)                      # (dx^2 + dz^2) + dy^2: einsum's order, bit for bit
    n2max = n2.max()
    # a margin of 100 on tol^2: rows this far from the free axis are not singular whatever the
    # rounding (off2 / n2 >= 100 tol^2 follows from min(off2) >= 100 tol^2 max(n2))
    off2_min = rt.off_free_axis2_min((s0, s1, s2), xz)
    tol2 = 100 * rt.singular_tol ** 2
    near_free = off2_min is None or not off2_min >= tol2 * n2max
    # The points are not checked here: a non-finite one makes a non-finite axis, which fails the
    # limit check of solve_columns, and that chunk is then validated row by row (``recheck``).
    if not recheck and _NORM2_LO <= n2.min() and n2max <= _NORM2_HI:
        np.sqrt(n2, out=n2)
        return _divide((dx, dy, dz), n2, (s0, s1, s2)), None, near_free
    P = np.column_stack(c[:3])
    O = np.column_stack(c[3:])
    valid = np.ones(len(px), dtype=bool)
    # a screen with margins: rows that pass it cannot fail validate_targets; the others are
    # checked one by one by validate_targets itself (its message and its class)
    with np.errstate(invalid="ignore", over="ignore"):
        sure = np.isfinite(P).all(axis=1) & (n2 >= _SCREEN_LO) & (n2 <= _SCREEN_HI)
    for i in np.flatnonzero(~sure):
        try:
            rt.validate(P[i:i + 1], O[i:i + 1], offset + int(i))
        except InvalidTargetError as exc:
            failures[offset + int(i)] = exc
            valid[i] = False
    with np.errstate(invalid="ignore", divide="ignore"):
        np.sqrt(n2, out=n2)
        On = _divide((dx, dy, dz), n2, (s0, s1, s2))
    return On, (None if valid.all() and not recheck else valid), near_free


def _divide(d, s, out):
    for x, o in zip(d, out):
        np.divide(x, s, out=o)
    return out


def _general(rt, c, On, valid, cur, out, branch, ok, singular, offset, failures):
    """A chunk by the runtime's evaluate_branch on both branches (``current`` given, invalid
    rows, or a direction near the free axis)."""
    idx = np.arange(len(c[0])) if valid is None else np.flatnonzero(valid)
    if valid is not None:
        bad = ~valid
        out[:, bad] = np.nan
        branch[bad] = 0
        ok[bad] = False
    if not len(idx):
        return
    P = np.column_stack([v[idx] for v in c[:3]])
    O = np.column_stack([v[idx] for v in On])
    with np.errstate(invalid="ignore", divide="ignore"):
        ev1 = rt.evaluate(P, O, 1, cur)
    for j, a in enumerate(rt.names):
        out[j, idx] = ev1.values[a]
    singular[idx] = ev1.singular
    need = np.ones(len(idx), dtype=bool) if cur else ~ev1.feasible
    if not need.any():
        return
    sub = np.flatnonzero(need)
    with np.errstate(invalid="ignore", divide="ignore"):
        ev2 = rt.evaluate(P[sub], O[sub], -1, cur)
    _settle(rt, ev1.take(sub), ev2, idx[sub], O[sub], out, branch, ok, singular, offset, failures)


def _second(rt, c, On, idx, out, violated, branch, ok, offset, failures):
    """Rows ``idx`` of a chunk whose principal branch (``out``, ``violated``) is infeasible:
    the second branch by the general path, then the choice."""
    row = {a: j for j, a in enumerate(rt.names)}
    ev1 = rt.branch_values({a: out[row[a], idx] for a in rt.checked},
                           {a: violated[row[a], idx] for a in rt.checked},
                           np.zeros(len(idx), dtype=bool))
    P = np.column_stack([v[idx] for v in c[:3]])
    O = np.column_stack([v[idx] for v in On])
    ev2 = rt.evaluate(P, O, -1, None)
    _settle(rt, ev1, ev2, idx, O, out, branch, ok, None, offset, failures)


def _settle(rt, ev1, ev2, idx, O, out, branch, ok, singular, offset, failures):
    """Choose between two evaluated branches for rows ``idx`` (normals ``O``); record the rows
    where neither is feasible."""
    none = ~(ev1.feasible | ev2.feasible)
    if none.any():
        rows = np.flatnonzero(none)
        for k in rows:
            failures[offset + int(idx[k])] = rt.infeasible([ev1, ev2], int(k), O, offset + int(idx[k]))
        out[:, idx[rows]] = np.nan
        branch[idx[rows]] = 0
        ok[idx[rows]] = False
    take = rt.prefer_second(ev1, ev2)
    rows = idx[take]
    for j, a in enumerate(rt.names):
        out[j, rows] = ev2.values[a][take]
    branch[rows] = -1
    if singular is not None and ev2.singular is not None:
        singular[rows] = ev2.singular[take]
