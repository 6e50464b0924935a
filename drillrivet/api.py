"""The public API (application layer): solve, solve_batch, forward and derive for any machine.

A machine is a :class:`~drillrivet.models.machine.Machine`, a description file's path, a
shipped machine's short name ('xyzac', ...) or None (seed 000's gantry). The first use of a
machine without a generated module derives it (sympy, :mod:`drillrivet.symbolic`) into the
cache; afterwards only numpy is used.

Example
-------
>>> sol = solve([-3009.117, 533.120, 522.966], [-0.0077771, -0.310949, 0.950395])
>>> round(sol.axes["X"], 3), sol.branch
(-199.387, 1)
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

from drillrivet import strict as _strict
from drillrivet.errors import CacheIntegrityError, NotDerivedError
from drillrivet.models.machine import Machine, resolve_machine
from drillrivet.runtime import fk as _fk
from drillrivet.runtime import modules as _modules
from drillrivet.runtime import batch as _batch
from drillrivet.runtime import solve as _solve
from drillrivet.runtime.solve import BatchSolution, Solution

__all__ = ["solve", "solve_batch", "solve_columns", "forward", "kinematics", "derive_machine", "Solution",
           "BatchSolution"]

MachineLike = Machine | Path | str | None


def derive_machine(machine: MachineLike, *, out: Path | None = None):
    """Derive, prove nothing, and write the machine's module into the cache (or ``out``);
    returns (path, derivation). Imports sympy."""
    from drillrivet.symbolic.codegen import generate

    return generate(resolve_machine(machine), out)


def kinematics(machine: MachineLike) -> _modules.Kinematics:
    """The machine bound to its generated module, derived first if there is none yet."""
    m = resolve_machine(machine)
    try:
        return _modules.kinematics(m)
    except CacheIntegrityError as exc:         # a damaged cached module: never imported, derived again once
        import sys
        print(f"drillrivet: {exc}; deriving it again", file=sys.stderr)
        derive_machine(m)
        _modules._LOADED.pop(_modules.cache_file(m), None)
        return _modules.kinematics(m)
    except NotDerivedError:
        import sys
        import time

        t0 = time.perf_counter()
        print(f"drillrivet: deriving {m.name} (first use) ...", file=sys.stderr, flush=True)
        derive_machine(m)
        print(f"drillrivet: derived {m.name} in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
        return _modules.kinematics(m)


def solve(point, normal, machine: MachineLike = None,
          current: Mapping[str, float] | None = None, *, normalize: bool = False) -> Solution:
    """Axis values (mm, degrees) for a target point and unit direction in the work frame (mm).

    ``current``: present axis values (mm, degrees; any subset) for choosing the nearest branch
    and 2 pi-equivalent, kept by the free axis at a singular direction. ``normalize``: accept
    a normal off unit length by up to 1e-3 (normalised, with a NormalizedWarning); by default
    it must be unit within 1e-6.
    """
    normalize = _strict.flag(normalize, "normalize")
    _strict.plain_array(point, "point")
    _strict.plain_array(normal, "normal")
    m = resolve_machine(machine)
    try:
        return _solve.solve(point, normal, m, current, normalize=normalize)
    except NotDerivedError:              # first use, or a damaged cached module: kinematics() derives
        kinematics(m)                    # (and says which), then solve
        return _solve.solve(point, normal, m, current, normalize=normalize)


def solve_batch(points, normals=None, machine: MachineLike = None,
                current: Mapping[str, float] | None = None, *, errors: str = "raise",
                normalize: bool = False, out: BatchSolution | None = None):
    """Vectorised :func:`solve` over N targets ((N, 3) arrays), the same rules, fused
    (:mod:`drillrivet.runtime.batch`). ``errors="mask"``: every target answered, ``ok`` and
    ``failures`` per target. ``points`` may be a DataFrame with columns x, y, z, dx, dy, dz
    (``normals`` omitted): the result is then a DataFrame (``df``'s index) of its other columns
    passed through, the axes, ``branch``, ``singular`` and, with ``errors="mask"``, ``status``.
    ``normalize``: as in :func:`solve`. ``out``: an earlier result of the same machine and N,
    whose arrays are overwritten (no fresh memory for repeated solves)."""
    normalize = _strict.flag(normalize, "normalize")
    if hasattr(points, "columns"):
        _strict.frame_columns(points, _batch.INPUT_COLUMNS)
    _strict.plain_array(points, "points")
    _strict.plain_array(normals, "normals")
    kin = kinematics(machine)
    return _batch.solve_batch(points, normals, kin.machine, current, errors=errors,
                              normalize=normalize, out=out)


def solve_columns(cols, machine: MachineLike = None, current: Mapping[str, float] | None = None, *,
                  errors: str = "raise", start: int = 0, normalize: bool = False) -> BatchSolution:
    """:func:`solve_batch` on six (N,) columns x, y, z, dx, dy, dz (a chunk of a batch file;
    ``start`` is added to the reported indices)."""
    normalize = _strict.flag(normalize, "normalize")
    kin = kinematics(machine)
    return _batch.solve_columns(cols, kin.machine, current, errors=errors, start=start, normalize=normalize)


def forward(machine: MachineLike, q) -> _fk.Pose:
    """Numeric PoE forward kinematics; ``q`` maps joint names to internal values (mm, rad)."""
    return _fk.forward(resolve_machine(machine), q)
