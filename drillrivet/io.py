"""File input/output shared by the CLI commands: strict CSV of numbers, JSON axis files,
atomic writes (no partial output file on error).

Example
-------
>>> import tempfile, os
>>> d = tempfile.mkdtemp(); f = os.path.join(d, "in.csv")
>>> _ = open(f, "w").write("x,y\\n1,2\\n3,4\\n")
>>> data, lines = read_csv_numbers(f, ("x", "y")); data.tolist(), lines
([[1.0, 2.0], [3.0, 4.0]], [2, 3])
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys
import tempfile
from typing import Callable, Sequence

import numpy as np

from drillrivet.errors import InputFileError

PROGRESS_MIN_ROWS = 20000


def _open(path: str):
    try:
        return open(path, newline="")
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror}") from None


def read_csv_header(path: str) -> list[str]:
    with _open(path) as fh:
        first = fh.readline()
    if not first.strip():
        raise InputFileError(path, "empty file: expected a header line", 1)
    return [h.strip() for h in next(csv.reader([first]))]


def read_csv_numbers(path: str, header: Sequence[str] | None = None,
                     progress: bool = False) -> tuple[np.ndarray, list[int]]:
    """Rows of finite numbers under an exact header; returns (data (N, M), 1-based line numbers).

    Blank lines are skipped. A missing or extra field, a non-number or a non-finite value is an
    :class:`InputFileError` naming the line and column.
    """
    with _open(path) as fh:
        reader = csv.reader(fh)
        try:
            got = [h.strip() for h in next(reader)]
        except StopIteration:
            raise InputFileError(path, "empty file: expected a header line", 1) from None
        if header is not None and got != list(header):
            raise InputFileError(path, f"header must be {','.join(header)}, got {','.join(got)}", 1)
        ncol = len(got)
        rows, lines = [], []
        it = reader
        if progress:
            size = os.path.getsize(path)
            if size > PROGRESS_MIN_ROWS * 30:
                from tqdm import tqdm
                it = tqdm(reader, desc=f"reading {os.path.basename(path)}", unit="row", file=sys.stderr)
        for fields in it:
            line = reader.line_num
            if not fields or all(not f.strip() for f in fields):
                continue
            if len(fields) != ncol:
                raise InputFileError(path, f"expected {ncol} fields ({','.join(got)}), got {len(fields)}", line)
            row = []
            for name, f in zip(got, fields):
                try:
                    v = float(f)
                except ValueError:
                    raise InputFileError(path, f"field {name!r} is not a number: {f.strip()!r}", line) from None
                if not math.isfinite(v):
                    raise InputFileError(path, f"field {name!r} is not finite: {f.strip()!r}", line)
                row.append(v)
            rows.append(row)
            lines.append(line)
    if not rows:
        raise InputFileError(path, "no data rows after the header")
    return np.array(rows, dtype=float), lines


def read_current(path: str) -> dict[str, float]:
    """A JSON object {axis: value} (mm, degrees); axis names are checked by the solver."""
    try:
        with open(path) as fh:
            data = json.load(fh)
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise InputFileError(path, f"not valid JSON: {exc.msg}", exc.lineno) from None
    if not isinstance(data, dict):
        raise InputFileError(path, "expected a JSON object {axis: value}")
    for k, v in data.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputFileError(path, f"axis {k!r}: expected a finite number, got {v!r}")
    return {str(k): float(v) for k, v in data.items()}


def write_atomic(path: str, write: Callable) -> None:
    """Call ``write(fh)`` on a temporary file beside ``path``, then rename it into place.

    On any error the temporary file is removed and ``path`` is left untouched.
    """
    directory = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix=".drillrivet-", suffix=".tmp", dir=directory)
    except OSError as exc:
        raise InputFileError(path, f"cannot write: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
