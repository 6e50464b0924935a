"""Calibration measurement files: one datum-plane pose per CSV row.

Format: a header ``a,b,c,d,L1,...,LN`` then one row per pose, ``a, b, c`` the unit normal and
``d`` the offset of the plane ``a x + b y + c z = d`` (mm, sensor-head frame) and ``L1..LN``
the readings (mm) in the rig's beam order. Blank lines are skipped. Every defect raises
:class:`drillrivet.errors.InputFileError` naming the line (read with :mod:`drillrivet.io`).

Example
-------
>>> import tempfile, pathlib
>>> p = pathlib.Path(tempfile.mkdtemp()) / "m.csv"
>>> _ = p.write_text("a,b,c,d,L1,L2\\n0,0,1,10,40,41\\n")
>>> planes, L = read_measurements(p, n_beams=2)
>>> planes.tolist(), L.tolist()
([[0.0, 0.0, 1.0, 10.0]], [[40.0, 41.0]])
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillrivet.calibration.beams import PLANE_UNIT_TOL
from drillrivet.errors import InputFileError
from drillrivet.io import read_csv_header, read_csv_numbers, write_atomic


def header_for(n_beams: int) -> list[str]:
    """``['a', 'b', 'c', 'd', 'L1', ..., 'LN']``."""
    return ["a", "b", "c", "d"] + [f"L{i + 1}" for i in range(n_beams)]


def read_measurements(path, n_beams: int) -> tuple[np.ndarray, np.ndarray]:
    """Read a measurement CSV for a rig of ``n_beams`` beams: ``(planes (K, 4), readings (K, N))``."""
    path = str(path)
    want = header_for(n_beams)
    head = read_csv_header(path)
    missing = [c for c in ("a", "b", "c", "d") if c not in head]
    if missing:
        raise InputFileError(path, f"missing column(s) {', '.join(missing)}; expected the "
                             f"header {','.join(want)}", 1)
    lcols = head[4:]
    if head[:4] == want[:4] and all(h.startswith("L") for h in lcols) and len(lcols) != n_beams:
        raise InputFileError(path, f"wrong beam count: the header has {len(lcols)} reading "
                             f"column(s), the rig has {n_beams} beams (expected "
                             f"{','.join(want)})", 1)
    data, lines = read_csv_numbers(path, want)
    norm = np.linalg.norm(data[:, :3], axis=1)
    for k in np.flatnonzero(np.abs(norm - 1.0) > PLANE_UNIT_TOL):
        raise InputFileError(path, f"plane normal (a, b, c) is not a unit vector: norm "
                             f"{norm[k]:.9g} (tolerance {PLANE_UNIT_TOL:g})", lines[k])
    for k, i in np.argwhere(data[:, 4:] <= 0):
        raise InputFileError(path, f"field {want[4 + i]!r}: a reading must be positive (mm)",
                             lines[k])
    return data[:, :4], data[:, 4:]


def write_measurements(path, planes, distances) -> Path:
    """Write a measurement CSV atomically (full float precision)."""
    P, L = np.asarray(planes, float), np.asarray(distances, float)
    lines = [",".join(header_for(L.shape[1]))]
    lines += [",".join(repr(float(v)) for v in np.r_[pr, lr]) for pr, lr in zip(P, L)]
    write_atomic(str(path), lambda fh: fh.write("\n".join(lines) + "\n"))
    return Path(path)
