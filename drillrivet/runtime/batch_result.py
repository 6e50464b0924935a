"""The result of :func:`drillrivet.runtime.batch.solve_batch`: :class:`BatchSolution`.

Axes in mm and degrees (``units``), ``q`` in mm and radians; with ``errors="mask"`` the
failures per target as data (``status``, ``to_dict``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import DrillrivetError

__all__ = ["BatchSolution"]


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
    #: (N,) bool: the direction is within NEAR_SINGULAR_TOL rad of the free axis (solved and
    #: checked, but ill-conditioned: see ``condition``)
    near_singular: np.ndarray | None = None
    #: (N,) the free axis's condition number 1 / |normal x free axis| (inf: singular; NaN
    #: where the target is invalid)
    condition: np.ndarray | None = None

    def as_array(self) -> np.ndarray:
        """(N, number of reported axes), columns in the machine's output order."""
        return np.column_stack([self.axes[a] for a in self.axes])

    def to_dict(self) -> dict:
        """The result as data (lists), units in the key names (``X_mm``, ``A2_deg``); with
        ``errors="mask"`` also ``ok`` and ``status`` per target.

        >>> from drillrivet.models.machine import load_machine
        >>> from drillrivet.runtime.batch import solve_batch
        >>> d = solve_batch([[-3009.117, 533.120, 522.966]], [[-0.0077771, -0.310949, 0.950395]],
        ...                 load_machine()).to_dict()
        >>> [round(v, 4) for v in d["axes"]["A2_deg"]], d["branch"]
        ([18.1164], [1])
        """
        d = {"axes": {_unit_key(a, self.units): np.asarray(v, float).tolist() for a, v in self.axes.items()},
             "branch": np.asarray(self.branch).tolist(),
             "singular": None if self.singular is None else np.asarray(self.singular).tolist()}
        if self.near_singular is not None:
            d["near_singular"] = np.asarray(self.near_singular).tolist()
            d["condition"] = [float(c) if np.isfinite(c) else None for c in self.condition]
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
