"""The block parsers of the batch reader (``drillrivet/io/batch.py``): where to cut a buffer
into whole records, pyarrow's parse of a block, and the csv module's parse with the rules and
messages of :func:`drillrivet.io.files.read_csv_numbers` (the line of the file in every error).

Example
-------
>>> _cut(b'1,2\\n"3\\n4",5\\n6', False)       # the second newline is inside a quoted field
(12, True)
>>> _count_lines(b"1,2\\r\\n3,4\\r5,6")
3
>>> _python_block(b"1,2\\n\\n3,4\\n", 2, ("x", "y"), "in.csv")[1].tolist()   # file lines
[2, 4]
"""

from __future__ import annotations

import csv
import io
from typing import Sequence

import numpy as np

from drillrivet.foundation.errors import InputFileError
from drillrivet.io.files import csv_records
from drillrivet.io.strict import csv_number


def _pa():
    try:
        import pyarrow  # noqa: F401
        import pyarrow.csv  # noqa: F401
    except ImportError as exc:  # pragma: no cover - pyarrow is a dependency
        raise InputFileError("pyarrow", f"batch files need pyarrow: {exc}") from None
    import pyarrow as pa

    global _SIGNALS_OFF
    if not _SIGNALS_OFF:
        # pyarrow's own SIGINT handler (installed during a read) may swallow a Ctrl-C when the
        # read does not poll it: Python's handlers stay in place, the signal ends the run
        pa.enable_signal_handlers(False)
        _SIGNALS_OFF = True
    return pa


_SIGNALS_OFF = False


def _decode(b: bytes, path: str, line: int) -> str:
    try:
        return b.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputFileError(path, f"not UTF-8 text: byte {b[exc.start]:#04x} at column {exc.start + 1}",
                             line) from None


def _arrow_block(block: bytes, names: Sequence[str]) -> np.ndarray | None:
    """pyarrow's parse of a block of rows, (m, ncol); None where pyarrow refuses it."""
    pa = _pa()
    import pyarrow.csv as pacsv

    try:
        tbl = pacsv.read_csv(
            pa.py_buffer(block),
            read_options=pacsv.ReadOptions(column_names=list(names), use_threads=False),
            parse_options=pacsv.ParseOptions(newlines_in_values=False, ignore_empty_lines=False),
            convert_options=pacsv.ConvertOptions(column_types={n: pa.float64() for n in names},
                                                 null_values=[], strings_can_be_null=False,
                                                 quoted_strings_can_be_null=False))
    except pa.ArrowCancelled:        # an interruption pyarrow saw: the run ends (exit 130)
        raise KeyboardInterrupt from None
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError, pa.ArrowTypeError):
        return None
    out = np.empty((tbl.num_rows, len(names)))
    for k in range(len(names)):
        col = tbl.column(k)
        if col.null_count:
            return None
        out[:, k] = col.to_numpy()
    return out


def _cut(buf: bytes, eof: bool) -> tuple[int, bool]:
    """(where to cut a buffer: after its last newline outside a quoted field, 0 if none;
    whether a newline inside a quoted field lies before the cut).

    Quotes pair up within a record (``""`` inside a quoted field is a pair too), so a newline
    ends a record when the count of quotes before it is even. At the end of the file the whole
    buffer is the block."""
    if buf.find(b'"') < 0:
        cut = len(buf) if eof else buf.rfind(b"\n") + 1
        return cut, False
    a = np.frombuffer(buf, dtype=np.uint8)
    newlines = np.flatnonzero(a == 10)
    odd = (np.cumsum(a == 34)[newlines] & 1).astype(bool) if len(newlines) else np.zeros(0, bool)
    if eof:
        return len(buf), bool(odd.any())
    even = np.flatnonzero(~odd)
    if not len(even):
        return 0, bool(odd.any())
    last = int(even[-1])
    return int(newlines[last]) + 1, bool(odd[:last].any())


def _shown(s: str) -> str:
    """A header as the message shows it: invisible or non-ASCII characters escaped (a
    zero-width space or a stray BOM looks like nothing)."""
    s = _clip(s)
    return s if s.isascii() and s.isprintable() else ascii(s)[1:-1]


def _clip(s: str, n: int = 80) -> str:
    return s if len(s) <= n else s[:n - 3] + "..."


def _count_lines(block) -> int:
    """Lines in a block as the csv module counts them (\\n, \\r\\n or a lone \\r end a line)."""
    b = bytes(block)
    n = b.count(b"\n") + b.count(b"\r") - b.count(b"\r\n")
    return n + (not b.endswith((b"\n", b"\r")))


def _python_row(fields: list[str], names: Sequence[str], path: str, line: int) -> list[float] | None:
    """One row by the rules of read_csv_numbers (None: a blank line, skipped)."""
    if not fields or all(not f.strip() for f in fields):
        return None
    if len(fields) != len(names):
        raise InputFileError(path, f"expected {len(names)} fields ({','.join(names)}), got {len(fields)}", line)
    return [csv_number(f, name, path, line) for name, f in zip(names, fields)]


def _python_block(block: bytes, line: int, names: Sequence[str], path: str,
                  nl: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A block of whole records by the csv module; its first line is ``line`` (``nl``: the
    line a non-UTF-8 byte at its start is on, counting only \\n as read_csv_numbers does)."""
    text = _decode_block(block, path, line if nl is None else nl)
    reader = csv.reader(io.StringIO(text, newline=""))
    rows, lines = [], []
    for ln, fields in csv_records(reader, path, line):
        r = _python_row(fields, names, path, ln)
        if r is not None:
            rows.append(r)
            lines.append(ln)
    return np.array(rows, dtype=float).reshape(-1, len(names)), np.array(lines, dtype=np.int64)


def _decode_block(block: bytes, path: str, line: int) -> str:
    try:
        return block.decode("utf-8")
    except UnicodeDecodeError as exc:
        ln = line + block.count(b"\n", 0, exc.start)
        col = exc.start - (block.rfind(b"\n", 0, exc.start) + 1) + 1
        raise InputFileError(path, f"not UTF-8 text: byte {block[exc.start]:#04x} at column {col}", ln) from None

