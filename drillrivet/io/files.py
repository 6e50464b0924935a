"""File input/output shared by the CLI commands: strict CSV of numbers, JSON axis files,
atomic writes (no partial output file on error, the mode a plain ``open()`` would give).

Reading goes through :mod:`drillrivet.io.strict` (UTF-8 with the line and byte of a bad byte,
repeated keys refused, huge numbers refused); every defect is an
:class:`~drillrivet.foundation.errors.InputFileError` naming the file, line and field. Writing errors
(a directory, a name too long, a full disk, the same file as an input) are an
:class:`~drillrivet.foundation.errors.OutputFileError` naming the path.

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
import io
import os
import re
import signal
import stat
import sys
import tempfile
import threading
from typing import Callable, Iterable, Sequence

import numpy as np

from drillrivet.foundation.errors import InputFileError, OutputFileError
from drillrivet.io.strict import MAX_FIELD_CHARS, csv_number, decode, load_json, number_problem, read_text

__all__ = ["read_csv_header", "read_csv_numbers", "read_current", "read_json", "write_atomic",
           "check_distinct", "check_target", "csv_records", "PROGRESS_MIN_ROWS"]

PROGRESS_MIN_ROWS = 20000

csv.field_size_limit(MAX_FIELD_CHARS)


def read_csv_header(path: str) -> list[str]:
    """The stripped fields of a CSV file's first line."""
    path = str(path)
    try:
        with open(path, "rb") as fh:
            first = fh.readline(4 * MAX_FIELD_CHARS)
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror or exc}") from None
    if len(first) == 4 * MAX_FIELD_CHARS and not first.endswith(b"\n"):
        raise InputFileError(path, f"the header line is longer than {4 * MAX_FIELD_CHARS} bytes", 1)
    first = decode(first, path)
    if not first.strip():
        raise InputFileError(path, "empty file: expected a header line", 1)
    try:
        return [h.strip() for h in next(csv.reader([first]))]
    except csv.Error as exc:
        raise InputFileError(path, f"not valid CSV: {exc}", 1) from None


def csv_records(reader, path: str, first_line: int = 1):
    """(line number, fields) of a csv reader's records, ``first_line`` being the line of its
    first record; a csv.Error (e.g. a field over the size limit) is an InputFileError naming
    its line."""
    while True:
        try:
            fields = next(reader)
        except StopIteration:
            return
        except csv.Error as exc:
            msg = str(exc)
            if "field larger than field limit" in msg:
                msg = f"a field is longer than {MAX_FIELD_CHARS} characters"
            raise InputFileError(path, f"not valid CSV: {msg}", first_line - 1 + reader.line_num) from None
        yield first_line - 1 + reader.line_num, fields


def _csv_rows(path: str, text: str):
    """(line number, fields) of every CSV record of a file's text."""
    return csv_records(csv.reader(io.StringIO(text, newline="")), path)


def read_csv_numbers(path: str, header: Sequence[str] | None = None,
                     progress: bool = False) -> tuple[np.ndarray, list[int]]:
    """Rows of finite numbers under an exact header; returns (data (N, M), 1-based line numbers).

    Blank lines are skipped. A missing or extra field, a non-number, a non-finite value or one
    beyond +-1e12 is an :class:`InputFileError` naming the line and column.
    """
    path = str(path)
    text = read_text(path)
    rows_it = _csv_rows(path, text)
    try:
        _, got = next(rows_it)
    except StopIteration:
        raise InputFileError(path, "empty file: expected a header line", 1) from None
    got = [h.strip() for h in got]
    if header is not None and got != list(header):
        raise InputFileError(path, f"header must be {','.join(header)}, got {_clip(','.join(got))}", 1)
    ncol = len(got)
    rows, lines = [], []
    it = rows_it
    if progress and len(text) > PROGRESS_MIN_ROWS * 30:
        from tqdm import tqdm
        it = tqdm(rows_it, desc=f"reading {os.path.basename(path)}", unit="row", file=sys.stderr)
    for line, fields in it:
        if not fields or all(not f.strip() for f in fields):
            continue
        if len(fields) != ncol:
            raise InputFileError(path, f"expected {ncol} fields ({','.join(got)}), got {len(fields)}", line)
        rows.append([csv_number(f, name, path, line) for name, f in zip(got, fields)])
        lines.append(line)
    if not rows:
        raise InputFileError(path, "no data rows after the header")
    return np.array(rows, dtype=float), lines


def _clip(s: str, n: int = 80) -> str:
    return s if len(s) <= n else s[:n - 3] + "..."


def read_json(path: str):
    """A JSON file parsed strictly (:func:`drillrivet.io.strict.load_json`)."""
    path = str(path)
    return load_json(read_text(path), path)


def _key_line(text: str, key: str) -> int | None:
    import json

    m = re.search(re.escape(json.dumps(key)) + r"\s*:", text)
    return text.count("\n", 0, m.start()) + 1 if m else None


def read_current(path: str) -> dict[str, float]:
    """A JSON object {axis: value} (mm, degrees); axis names are checked by the solver.

    Repeated axes, non-numbers, non-finite or huge values are refused naming axis and line.
    """
    path = str(path)
    text = read_text(path)
    data = load_json(text, path)
    if not isinstance(data, dict):
        raise InputFileError(path, "expected a JSON object {axis: value}")
    out = {}
    for k, v in data.items():
        why = number_problem(v)
        if why is not None:
            raise InputFileError(path, f"axis {_clip(k)!r}: {why}", _key_line(text, k), field=k)
        out[str(k)] = float(v)
    return out


def check_distinct(out: str, inputs: Iterable[str | None]) -> None:
    """Refuse an output path that is one of the inputs (it would be replaced)."""
    for inp in inputs:
        if inp is None:
            continue
        same = False
        try:
            same = os.path.samefile(out, inp)
        except OSError:
            same = os.path.realpath(out) == os.path.realpath(inp)
        if same:
            raise OutputFileError(out, f"it is the input {inp}; choose another output file")


def _umask() -> int:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    if threading.current_thread() is threading.main_thread():
        old = os.umask(0o022)
        os.umask(old)
        return old
    return 0o022


def _target(path: str) -> tuple[str, int]:
    """(the file to replace, its new mode); errors name ``path``."""
    if path.endswith(("/", os.sep)):
        raise OutputFileError(path, "the name ends with a slash (a directory, not a file)")
    real = os.path.realpath(path)   # write through a symlink, keep the link
    try:
        st = os.stat(real)
    except FileNotFoundError:
        return real, 0o666 & ~_umask()
    except OSError as exc:
        raise OutputFileError(path, exc.strerror or str(exc)) from None
    if stat.S_ISDIR(st.st_mode):
        raise OutputFileError(path, "it is a directory")
    if not stat.S_ISREG(st.st_mode):
        raise OutputFileError(path, "not a regular file (a device, a pipe or a socket)")
    return real, stat.S_IMODE(st.st_mode)


def check_target(path: str, inputs: Iterable[str | None] = ()) -> None:
    """The refusals of :func:`write_atomic` before any work: ``path`` is not an input, not a
    directory, a name ending in ``/`` or a device (OutputFileError naming ``path``)."""
    path = str(path)
    check_distinct(path, inputs)
    _target(path)


class _Terminated(BaseException):
    """SIGTERM during a write (becomes SystemExit after the temporary file is removed)."""


def _on_sigterm(signum, frame):
    raise _Terminated(signum)


def write_atomic(path: str, write: Callable, inputs: Iterable[str | None] = ()) -> None:
    """Call ``write(fh)`` on a temporary file beside ``path``, then rename it into place.

    A new file gets the mode ``open()`` would give it (0666 minus the umask), an existing one
    keeps its mode. On any error, Ctrl-C or SIGTERM the temporary file is removed and ``path``
    is left untouched; OS errors are :class:`OutputFileError` naming ``path``. ``inputs``: the
    run's input files, which ``path`` must not be.
    """
    path = str(path)
    check_distinct(path, inputs)
    real, mode = _target(path)
    directory = os.path.dirname(real) or "."
    name = os.path.basename(real)
    try:
        max_name = os.pathconf(directory, "PC_NAME_MAX")
    except (OSError, ValueError):
        max_name = 255
    if len(os.fsencode(name)) > max_name:
        raise OutputFileError(path, f"the file name is longer than {max_name} bytes")
    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.getsignal(signal.SIGTERM)
        if old is signal.SIG_DFL:
            signal.signal(signal.SIGTERM, _on_sigterm)
        else:
            old = None
    try:
        try:
            fd, tmp = tempfile.mkstemp(prefix=".drillrivet-", suffix=".tmp", dir=directory)
        except OSError as exc:
            raise OutputFileError(path, exc.strerror or str(exc)) from None
        try:
            try:
                with os.fdopen(fd, "w", newline="", encoding="utf-8") as fh:
                    write(fh)
                os.chmod(tmp, mode)
                os.replace(tmp, real)
            except OSError as exc:
                raise OutputFileError(path, exc.strerror or str(exc)) from None
        except _Terminated as exc:
            _unlink(tmp)
            raise SystemExit(128 + int(exc.args[0])) from None
        except BaseException:
            _unlink(tmp)
            raise
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


def _unlink(tmp: str) -> None:
    try:
        os.unlink(tmp)
    except OSError:
        pass
