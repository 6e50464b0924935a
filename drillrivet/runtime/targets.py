"""Targets and the present axis values, checked: one home for the unit-normal rules (numpy only).

:data:`NORM_TOL` (a unit normal within it is normalised), :data:`NORMALIZE_TOL`
(``normalize=True`` accepts up to it), :data:`CHUNK` (rows per chunk of the batch paths), the
target validation (:func:`as_targets`, :func:`validate_targets`) and the ``current`` check
(:func:`check_current`), used by :mod:`drillrivet.runtime.solve` and
:mod:`drillrivet.runtime.batch` alike (neither imports the other for them).

>>> validate_targets(np.array([[0.0, 0, 0]]), np.array([[0, 0, 2.0]]))
Traceback (most recent call last):
...
drillrivet.foundation.errors.InvalidTargetError: normal has norm 2; expected a unit vector (within 1e-06; --normalize / normalize=True accept up to 0.001)
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import InvalidTargetError
from drillrivet.models.machine import Machine
from drillrivet.foundation.units import to_user
from drillrivet.io.validate import as_current, as_normals, as_points

__all__ = ["NORM_TOL", "NORMALIZE_TOL", "CHUNK", "as_targets", "validate_targets", "check_current",
           "caller_level"]

#: a normal within this distance of unit length is normalised, else rejected
NORM_TOL = 1e-6
#: rows per chunk in solve_batch and kernel_batch: keeps the temporaries in cache
CHUNK = 8192


def as_targets(point, normal, copy: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) float arrays; strings, mappings, ragged, complex, empty or huge input is an
    InvalidTargetError naming the argument (:mod:`drillrivet.io.validate`). ``copy=False``
    (the batch path, which never writes into its targets and keeps no reference to them):
    float64 arrays are used as given."""
    P2, O2 = as_points(point, "point", copy=copy), as_normals(normal, "normal", copy=copy)
    if P2.shape[0] != O2.shape[0]:
        raise InvalidTargetError(f"{P2.shape[0]} points but {O2.shape[0]} normals")
    return P2, O2


#: ``normalize=True``: a normal within this distance of unit length is accepted (with a warning)
NORMALIZE_TOL = 1e-3
_NORM2_LO, _NORM2_HI = (1 - NORM_TOL) ** 2, (1 + NORM_TOL) ** 2




def caller_level() -> int:
    """The ``stacklevel`` of a warning issued by this module's caller that points at the first
    frame outside drillrivet (the user's line, whichever public entry point they called)."""
    import sys

    f, level = sys._getframe(2), 2
    while f is not None and f.f_globals.get("__name__", "").startswith("drillrivet."):
        f, level = f.f_back, level + 1
    return level


def validate_targets(P: np.ndarray, O: np.ndarray, offset: int = 0, batch: bool | None = None,
                     normalize: bool = False) -> np.ndarray:
    """Check points and normals (N, 3); return the normalised normals. Errors name the target.

    ``offset`` is added to the reported index (chunks of a batch). ``normalize``: accept a
    normal off unit length by up to :data:`NORMALIZE_TOL` (instead of :data:`NORM_TOL`),
    with a :class:`~drillrivet.foundation.errors.NormalizedWarning` naming the worst one.
    """
    n2 = np.einsum("ij,ij->i", O, O)
    if np.isfinite(P.sum() + n2.sum()) and _NORM2_LO <= n2.min() and n2.max() <= _NORM2_HI:
        return O / np.sqrt(n2)[:, None]
    batch = len(P) > 1 or offset > 0 if batch is None else batch
    tol = NORMALIZE_TOL if normalize else NORM_TOL

    def fail(cls, i, msg):
        j = i + offset
        raise cls(f"target {j}: {msg}" if batch else msg, j)

    bad = ~np.isfinite(P).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        fail(InvalidTargetError, i, f"point has a non-finite component: {P[i].tolist()}")
    bad = ~np.isfinite(O).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        fail(InvalidTargetError, i, f"normal has a non-finite component: {O[i].tolist()}")
    norm = np.linalg.norm(O, axis=1)
    bad = norm == 0
    if bad.any():
        fail(InvalidTargetError, int(np.argmax(bad)), "normal is the zero vector")
    off = np.abs(norm - 1)
    if normalize and (off <= tol).all():
        import warnings

        from drillrivet.foundation.errors import NormalizedWarning

        i = int(np.argmax(off))
        where = f"target {i + offset}: " if batch else ""
        warnings.warn(f"{where}normal has norm {norm[i]:.9g}; normalised (normalize=True accepts up "
                      f"to {NORMALIZE_TOL:g}; {int((off > NORM_TOL).sum())} normal(s) normalised)",
                      NormalizedWarning, stacklevel=caller_level())
        return O / norm[:, None]
    # the row to blame: beyond the tolerance by the fast path's own test (|n|^2 against
    # (1 +- tol)^2), not by |n| - 1, which rounds into the tolerance on its boundary (a row the
    # squared test refuses: blaming the first row by |n| - 1 named a unit normal before it)
    bad = off > tol if normalize else (n2 < _NORM2_LO) | (n2 > _NORM2_HI)
    i = int(np.argmax(bad))
    hint = "" if normalize else f"; --normalize / normalize=True accept up to {NORMALIZE_TOL:g}"
    fail(InvalidTargetError, i, f"normal has norm {norm[i]:.9g}; expected a unit vector (within {tol:g}{hint})")


def check_current(machine: Machine, current: Mapping[str, float] | None) -> dict[str, float] | None:
    """``current`` (mm, degrees) checked: a mapping of the machine's reported axes to finite
    numbers within the axes' limits; a rotary value outside its limits is taken to its
    360-degree equivalent inside them (2 pi-aware: a controller may report -210 deg for 150
    deg). Errors name the axis (:func:`drillrivet.io.validate.as_current`)."""
    if current is None:
        return None
    rotary = {a for a in machine.axes if machine.is_rotary(a)}
    limits = {}
    for a in machine.axes:
        lo, hi = machine.limits(a)
        limits[a] = (float(to_user(float(lo), rotary=a in rotary)), float(to_user(float(hi), rotary=a in rotary)))
    return as_current(current, limits, rotary, "current")
