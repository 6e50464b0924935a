"""Calibration measurement files: one datum-plane pose per CSV row.

Two forms. With exact planes: a header ``a,b,c,d,L1,...,LN`` then one row per pose, ``a, b, c``
the unit normal and ``d`` the offset of the plane ``a x + b y + c z = d`` (mm, sensor-head
frame) and ``L1..LN`` the readings (mm) in the rig's beam order. With measured datum-plane
points: ``MEAS.csv`` with the header ``pose,L1,...,LN`` (``pose`` an integer label, one row
per pose) and ``POINTS.csv`` with the header ``pose,x,y,z`` (any number of rows per pose, mm,
sensor-head frame). Blank lines are skipped. Every defect raises
:class:`drillrivet.foundation.errors.InputFileError` naming the file and line (read with
:mod:`drillrivet.io.files`).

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
from drillrivet.foundation.errors import InputFileError
from drillrivet.io.files import read_csv_header, read_csv_numbers, write_atomic


def header_for(n_beams: int) -> list[str]:
    """``['a', 'b', 'c', 'd', 'L1', ..., 'LN']``."""
    return ["a", "b", "c", "d"] + [f"L{i + 1}" for i in range(n_beams)]


def read_measurements(path, n_beams: int, *, lines: bool = False):
    """Read a measurement CSV for a rig of ``n_beams`` beams: ``(planes (K, 4), readings (K, N))``
    (and the rows' 1-based line numbers with ``lines=True``)."""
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
    data, where = read_csv_numbers(path, want)
    norm = np.linalg.norm(data[:, :3], axis=1)
    for k in np.flatnonzero(np.abs(norm - 1.0) > PLANE_UNIT_TOL):
        raise InputFileError(path, f"plane normal (a, b, c) is not a unit vector: norm "
                             f"{norm[k]:.9g} (tolerance {PLANE_UNIT_TOL:g})", where[k])
    for k, i in np.argwhere(data[:, 4:] <= 0):
        raise InputFileError(path, f"field {want[4 + i]!r}: a reading must be positive (mm)",
                             where[k])
    return (data[:, :4], data[:, 4:], where) if lines else (data[:, :4], data[:, 4:])


def write_measurements(path, planes, distances) -> Path:
    """Write a measurement CSV atomically (full float precision)."""
    P, L = np.asarray(planes, float), np.asarray(distances, float)
    lines = [",".join(header_for(L.shape[1]))]
    lines += [",".join(repr(float(v)) for v in np.r_[pr, lr]) for pr, lr in zip(P, L)]
    write_atomic(str(path), lambda fh: fh.write("\n".join(lines) + "\n"))
    return Path(path)


def is_pose_form(path) -> bool:
    """Whether a measurement CSV has the ``pose,L1,...`` form (else ``a,b,c,d,L1,...``)."""
    head = read_csv_header(str(path))
    return bool(head) and head[0] == "pose"


def _labels(path, col, lines) -> list[int]:
    out = []
    for v, line in zip(col, lines):
        if v != int(v):
            raise InputFileError(path, f"field 'pose' must be an integer label, got {v!r}", line)
        out.append(int(v))
    return out


def read_pose_readings(path, n_beams: int) -> tuple[list[int], np.ndarray, list[int]]:
    """Read ``pose,L1,...,LN``: ``(pose labels, readings (K, N), line numbers)``."""
    path = str(path)
    want = ["pose"] + [f"L{i + 1}" for i in range(n_beams)]
    head = read_csv_header(path)
    if head[0] == "pose" and all(h.startswith("L") for h in head[1:]) and len(head) - 1 != n_beams:
        raise InputFileError(path, f"wrong beam count: the header has {len(head) - 1} reading "
                             f"column(s), the rig has {n_beams} beams (expected "
                             f"{','.join(want)})", 1)
    data, lines = read_csv_numbers(path, want)
    poses = _labels(path, data[:, 0], lines)
    seen: dict[int, int] = {}
    for p, line in zip(poses, lines):
        if p in seen:
            raise InputFileError(path, f"pose {p} appears twice (also line {seen[p]})", line)
        seen[p] = line
    for k, i in np.argwhere(data[:, 1:] <= 0):
        raise InputFileError(path, f"field {want[1 + i]!r}: a reading must be positive (mm)",
                             lines[k])
    return poses, data[:, 1:], lines


def read_points(path, poses) -> list[np.ndarray]:
    """Read ``pose,x,y,z`` and group the points by ``poses`` (in that order): K arrays (M_k, 3).
    A pose of ``poses`` without points, or points of a pose not in ``poses``, is an error."""
    path = str(path)
    data, lines = read_csv_numbers(path, ["pose", "x", "y", "z"])
    labels = np.array(_labels(path, data[:, 0], lines))
    known = set(poses)
    for lab, line in zip(labels, lines):
        if lab not in known:
            raise InputFileError(path, f"pose {lab} has no readings in the measurement file",
                                 line)
    out = []
    for p in poses:
        X = data[labels == p, 1:]
        if not len(X):
            raise InputFileError(path, f"pose {p} of the measurement file has no points")
        out.append(X)
    return out


def write_pose_measurements(meas_path, points_path, point_sets, distances, poses=None
                            ) -> tuple[Path, Path]:
    """Write ``pose,L1..LN`` and ``pose,x,y,z`` files atomically (full float precision)."""
    L = np.asarray(distances, float)
    poses = list(range(len(L))) if poses is None else list(poses)
    m = [",".join(["pose"] + [f"L{i + 1}" for i in range(L.shape[1])])]
    m += [",".join([str(p)] + [repr(float(v)) for v in row]) for p, row in zip(poses, L)]
    q = ["pose,x,y,z"]
    q += [",".join([str(p)] + [repr(float(v)) for v in x]) for p, X in zip(poses, point_sets)
          for x in np.asarray(X, float)]
    write_atomic(str(meas_path), lambda fh: fh.write("\n".join(m) + "\n"))
    write_atomic(str(points_path), lambda fh: fh.write("\n".join(q) + "\n"))
    return Path(meas_path), Path(points_path)
