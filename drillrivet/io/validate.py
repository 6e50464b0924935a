"""Type and shape checks at the API's edges (foundation: imports only errors and strict).

Every public function of drillrivet passes its array-like and mapping arguments through these
helpers, so a string, a dict, a ragged list, a complex or object array, an empty array or a
huge value is a typed :class:`~drillrivet.foundation.errors.DrillrivetError` naming the argument, never a
numpy exception, a silent cast (complex numbers losing their imaginary part) or a NaN.

- :func:`as_array` — real float array of a required shape (``None`` = any length >= 1);
- :func:`as_points` / :func:`as_normals` — (N, 3) targets (:class:`InvalidTargetError`);
- :func:`as_axis_values` — a mapping {axis: number} with known axis names (``current``);
- :func:`as_current` — the same, checked against the axes' limits, a rotary value taken to
  its 2 pi-equivalent inside the limits (a controller may report -210 deg for 150 deg);
- :func:`as_joint_values` — a mapping {joint: number or (N,) array} with every joint (the
  ``q`` of ``forward``. (``machine=`` is checked by ``models.machine.resolve_machine``: a
  Machine, a path or a shipped machine's name, else an ArgumentError.)

Example
-------
>>> as_points([1, 2, 3]).tolist()
[[1.0, 2.0, 3.0]]
>>> try:
...     as_normals([[0, 0, 1j]])
... except Exception as exc:
...     print(type(exc).__name__, exc)
InvalidTargetError normal: complex values are not accepted (got complex128)
>>> as_axis_values({"X": 1, "B": 0.5}, ("X", "B"), "current")
{'X': 1.0, 'B': 0.5}
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import Any, Sequence

import numpy as np

from drillrivet.foundation.errors import ArgumentError, InvalidTargetError
from drillrivet.io.strict import MAX_ABS, number_problem

__all__ = ["as_array", "as_points", "as_normals", "as_axis_values", "as_current", "as_joint_values",
           "MAX_ABS"]


def _describe(value: Any) -> str:
    return type(value).__name__


def as_array(value: Any, name: str, shape: Sequence[int | None] | None, *,
             error: type = ArgumentError, allow_empty: bool = False,
             copy: bool = True) -> np.ndarray:
    """``value`` as a real float64 array of ``shape`` (an entry ``None``: any length; ``shape``
    ``None``: any shape), a fresh copy (``copy=False``: a float64 array is returned as it is,
    for callers that never write into it — the targets of a batch, where the copy of 10^6
    rows costs more than the closed form's validation).

    Refused, with ``error(name, ...)`` semantics: None, strings, bytes, mappings, sets, ragged
    or object arrays, booleans, complex numbers, a wrong shape, an empty array (unless
    ``allow_empty``). Non-finite values are left for the caller's domain check; finite
    values beyond :data:`~drillrivet.io.strict.MAX_ABS` are refused.
    """
    def fail(msg):
        if error is ArgumentError:
            raise ArgumentError(name, msg)
        raise error(f"{name}: {msg}")

    if value is None or isinstance(value, (str, bytes, bytearray, Mapping, set, frozenset)):
        fail(f"expected an array of numbers, got {_describe(value)}")
    try:
        a = value if (not copy and isinstance(value, np.ndarray) and value.dtype == np.float64) \
            else np.array(value, copy=True)
    except (ValueError, TypeError, OverflowError, RecursionError) as exc:
        fail(f"expected an array of numbers of shape {_shape_text(shape)} "
             f"(a ragged or mixed list?): {str(exc).splitlines()[0][:120]}")
    if a.dtype.kind == "c":
        fail(f"complex values are not accepted (got {a.dtype})")
    if a.dtype.kind == "b":
        fail("booleans are not numbers")
    if a.dtype.kind not in "iuf":
        if a.dtype.kind == "O":
            # e.g. Python ints beyond int64, Fractions, Decimals: accept numbers only
            flat = a.ravel().tolist()
            for v in flat:
                if isinstance(v, complex) or not isinstance(v, numbers.Real) or isinstance(v, bool):
                    fail(f"expected numbers, got an element of type {_describe(v)}")
            try:
                a = a.astype(float)
            except (OverflowError, ValueError, TypeError):
                fail(f"a value is too large (|value| > {MAX_ABS:g})")
        else:
            fail(f"expected numbers, got an array of dtype {a.dtype}")
    a = a.astype(np.float64, copy=False)
    if shape is not None and (a.ndim != len(shape) or any(
            want is not None and got != want for got, want in zip(a.shape, shape))):
        fail(f"expected shape {_shape_text(shape)}, got {a.shape}")
    if a.size == 0 and not allow_empty:
        fail(f"empty array (shape {a.shape})")
    if a.size and a.min() >= -MAX_ABS and a.max() <= MAX_ABS:
        return a                 # two reductions, no temporaries: nothing huge, no NaN
    with np.errstate(invalid="ignore"):
        big = np.abs(a) > MAX_ABS
    if big.any() and np.isfinite(a[big]).any():
        v = a[big & np.isfinite(a)][0]
        fail(f"value {v:g} is too large (|value| > {MAX_ABS:g})")
    return a


def _shape_text(shape) -> str:
    if shape is None:
        return "(...)"
    return "(" + ", ".join("N" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def _targets(value, name: str, what: str, copy: bool) -> np.ndarray:
    a = as_array(value, name, None, error=InvalidTargetError, copy=copy)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 3:
        got = a.shape[1:] if a.ndim == 2 and a.shape[0] == 1 else a.shape
        raise InvalidTargetError(f"{name} must have 3 components ({what}), got shape {got}")
    return a


def as_points(value: Any, name: str = "point", *, copy: bool = True) -> np.ndarray:
    """Rivet points as an (N, 3) float array (one point -> (1, 3)); mm. A fresh copy, unless
    ``copy=False`` (see :func:`as_array`)."""
    return _targets(value, name, "x, y, z", copy)


def as_normals(value: Any, name: str = "normal", *, copy: bool = True) -> np.ndarray:
    """Normals as an (N, 3) float array (one normal -> (1, 3)); unit length is checked later.
    A fresh copy, unless ``copy=False`` (see :func:`as_array`)."""
    return _targets(value, name, "dx, dy, dz", copy)


def as_axis_values(value: Any, axes: Sequence[str], name: str, *,
                   error: type = InvalidTargetError) -> dict[str, float]:
    """A mapping {axis: number} with every key in ``axes``, as floats (mm, degrees as given).

    A list, an array or a string is an :class:`ArgumentError`; an unknown axis, a
    non-number, a non-finite or a huge value is ``error`` naming the axis.
    """
    if not isinstance(value, Mapping):
        raise ArgumentError(name, f"expected a mapping {{axis: value}}, got {_describe(value)}")
    out = {}
    for k, v in value.items():
        if k not in axes:
            raise error(f"{name}: unknown axis {k!r} (axes: {', '.join(axes)})")
        if isinstance(v, np.ndarray) and v.ndim == 0:
            v = v.item()
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, complex):
            raise error(f"{name}: axis {k} is complex: {v!r}")
        why = number_problem(v)
        if why is not None:
            if isinstance(v, (int, float)) and not isinstance(v, bool) and "finite" in why:
                raise error(f"{name}: axis {k} is not finite: {v!r}")
            raise error(f"{name}: axis {k}: {why}")
        out[k] = float(v)
    return out


def as_joint_values(value: Any, joints: Sequence[str], name: str = "q", *,
                    optional: Sequence[str] = ()) -> tuple[dict[str, np.ndarray], int]:
    """({joint: (N,) float array}, N) from a mapping of numbers or equal-length 1-D arrays.

    Every name in ``joints`` is required, names in ``optional`` may be given; anything else,
    a missing joint, a non-number, a complex, a non-finite or a huge value, or arrays of
    different lengths is an :class:`ArgumentError` naming the joint.

    >>> q, n = as_joint_values({"X": 1.0, "B": [0.0, 0.1]}, ("X", "B"))
    >>> n, q["X"].tolist()
    (2, [1.0, 1.0])
    """
    if not isinstance(value, Mapping):
        raise ArgumentError(name, f"expected a mapping {{joint: value}}, got {_describe(value)}")
    missing = [j for j in joints if j not in value]
    if missing:
        raise ArgumentError(name, f"needs values for {', '.join(map(str, missing))} (joints: "
                                  f"{', '.join(joints)})")
    known = set(joints) | set(optional)
    arrays, n = {}, 1
    for k, v in value.items():
        if k not in known:
            raise ArgumentError(name, f"unknown joint {k!r} (joints: {', '.join(joints)})")
        a = as_array(v, f"{name}[{k!r}]", None)
        if a.ndim > 1:
            raise ArgumentError(f"{name}[{k!r}]", f"expected a number or a 1-D array, got shape {a.shape}")
        if not np.isfinite(a).all():
            raise ArgumentError(f"{name}[{k!r}]", "not finite")
        a = a.ravel()
        if a.size != 1:
            if n not in (1, a.size):
                raise ArgumentError(name, f"arrays of different lengths ({n} and {a.size} for {k!r})")
            n = a.size
        arrays[k] = a
    return {k: np.broadcast_to(a, (n,)) if a.size == 1 else a for k, a in arrays.items()}, n


#: a current value this far outside its limit (mm or degrees) is still accepted (read-out noise)
CURRENT_LIMIT_TOL = 1e-6


def as_current(value: Any, limits: Mapping[str, tuple[float, float]], rotary, name: str = "current",
               *, tol: float = CURRENT_LIMIT_TOL) -> dict[str, float] | None:
    """``current`` (mm, degrees) checked against the limits of its axes (user units).

    ``limits`` maps every axis the user may give to its (lo, hi) in mm or degrees; ``rotary``
    is the set of rotary axes. A rotary value outside its limits is replaced by its
    360-degree equivalent inside them (nearest the limits' middle when several fit); a value
    with no equivalent inside is an :class:`InvalidTargetError` naming the axis, its value and
    its limits. ``None`` passes through.

    >>> as_current({"A2": -210.0, "X": 5.0}, {"A2": (-200.0, 200.0), "X": (-10.0, 10.0)}, {"A2"})
    {'A2': 150.0, 'X': 5.0}
    >>> try:
    ...     as_current({"X": 11.0}, {"X": (-10.0, 10.0)}, ())
    ... except Exception as exc:
    ...     print(exc)
    current: X = 11 mm is outside its limits [-10, 10] mm
    """
    if value is None:
        return None
    vals = as_axis_values(value, tuple(limits), name)
    out = {}
    for k, v in vals.items():
        lo, hi = limits[k]
        unit = "deg" if k in rotary else "mm"
        if lo - tol <= v <= hi + tol:
            out[k] = v
            continue
        if k in rotary:
            mid = 0.5 * (lo + hi) if math.isfinite(lo + hi) else 0.0
            w = v + 360.0 * round((mid - v) / 360.0)
            cands = [w + 360.0 * j for j in (-1, 0, 1) if lo - tol <= w + 360.0 * j <= hi + tol]
            if cands:
                out[k] = min(cands, key=lambda c: abs(c - mid))
                continue
            raise InvalidTargetError(f"{name}: {k} = {v:.6g} {unit} is outside its limits "
                                     f"[{lo:g}, {hi:g}] {unit} (and no 360-degree equivalent is inside)")
        raise InvalidTargetError(f"{name}: {k} = {v:.6g} {unit} is outside its limits [{lo:g}, {hi:g}] {unit}")
    return out
