"""Streaming batch files: CSV and Parquet read and written chunk by chunk (pyarrow).

Memory stays flat in the number of rows: a file is read in blocks of about
:data:`BLOCK_BYTES`, each block is parsed, handed on and written before the next one is read.

Reading a CSV keeps the rules of :func:`drillrivet.io.files.read_csv_numbers` exactly (the same
accepted inputs, the same doubles, the same messages with the same line numbers): each block
is parsed by pyarrow's C++ CSV reader (correctly rounded, like Python's ``float``); a block
pyarrow refuses, or one whose rows are not one per line (blank lines), or with a value that
is not finite, is parsed again by Python's ``csv`` module with the rules and messages of
``read_csv_numbers``, so an error names the line of the file, whatever the block. Blocks are
cut after a newline outside quoted fields (an even count of quotes before it), so quoted
files (a quoted header, as ``pyarrow.csv.write_csv`` and spreadsheets write it) stay on the
pyarrow path; only a block with a newline inside a quoted field goes to the csv module. The
file is opened once and read forward (a named pipe works; a device is refused).

Parquet (chosen by the extension ``.parquet``) is read by row groups, columns by name; errors
name the 1-based data row.

Writing: CSV by pyarrow's writer (every double in its shortest round-trip form, so each value
parses back to the same double as the ``repr`` written before), Parquet by row groups.

Example
-------
>>> import os, tempfile
>>> d = tempfile.mkdtemp(); f = os.path.join(d, "in.csv")
>>> _ = open(f, "w").write("x,y\\n1,2\\n\\n3,4\\n")
>>> [(c.data.tolist(), c.lines.tolist()) for c in BatchReader(f, ("x", "y"))]
[([[1.0, 2.0], [3.0, 4.0]], [2, 4])]
"""

from __future__ import annotations

import csv
import io
import os
import stat
from dataclasses import dataclass
from typing import Iterator, Sequence

import numpy as np

from drillrivet.foundation.errors import InputFileError
from drillrivet.io.files import csv_records
from drillrivet.io.strict import MAX_ABS, MAX_FIELD_CHARS, csv_number, open_input

__all__ = ["BLOCK_BYTES", "Chunk", "BatchReader", "BatchWriter", "is_parquet"]

#: bytes per CSV block (about 50 000 rows of 6 numbers)
BLOCK_BYTES = 1 << 22
#: rows per Parquet row group written
PARQUET_ROWS = 1 << 16


def is_parquet(path: str) -> bool:
    """Files ending in ``.parquet`` are Parquet, every other one CSV.

    >>> is_parquet("a.parquet"), is_parquet("a.csv")
    (True, False)
    """
    return str(path).lower().endswith(".parquet")


@dataclass
class Chunk:
    """Rows of one block: ``data`` (m, ncol) float64, their 1-based file ``lines`` (CSV) or
    data ``rows`` (Parquet), ``start`` the 0-based index of the first row in the file, and
    ``nbytes`` / ``nrows`` consumed (for progress)."""

    data: np.ndarray
    lines: np.ndarray
    start: int
    progress: int

    def where(self, i: int) -> int:
        """The line (CSV) or row (Parquet) of row i of this chunk."""
        return int(self.lines[i])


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


class BatchReader:
    """Iterate over the rows of a batch file in :class:`Chunk` s; ``total`` and ``unit`` size
    the progress (bytes of a CSV, rows of a Parquet file).

    The header (CSV) or the column names (Parquet) are checked when the reader is made.
    """

    def __init__(self, path: str, header: Sequence[str], *, block_bytes: int | None = None):
        self.path = str(path)
        self.header = tuple(header)
        self.block_bytes = int(block_bytes or BLOCK_BYTES)
        self.parquet = is_parquet(self.path)
        if self.parquet:
            self._open_parquet()
        else:
            self._open_csv()

    # ---------------------------------------------------------------- CSV
    def _open_csv(self) -> None:
        # one open file object for the whole read (a named pipe can be read once only)
        self._fh = open_input(self.path, fifo=True)
        try:
            st = os.fstat(self._fh.fileno())
            self.total = st.st_size if stat.S_ISREG(st.st_mode) else 0
            limit = 4 * MAX_FIELD_CHARS
            first = self._fh.readline(limit)
        except OSError as exc:
            self._fh.close()
            raise InputFileError(self.path, f"cannot read: {exc.strerror}") from None
        except BaseException:
            self._fh.close()
            raise
        self.unit = "B"
        try:
            if len(first) == limit and not first.endswith(b"\n"):
                raise InputFileError(self.path, f"the header line is longer than {limit} bytes", 1)
            text = _decode(first, self.path, 1)
            if text.startswith("\ufeff"):             # a byte-order mark, as read_csv_numbers drops it
                text = text[1:]
            if not text.strip():
                raise InputFileError(self.path, "empty file: expected a header line", 1)
            # the header as read_csv_numbers reads it (csv module, fields stripped)
            try:
                got = [h.strip() for h in next(csv.reader([text]))]
            except csv.Error as exc:
                raise InputFileError(self.path, f"not valid CSV: {exc}", 1) from None
            if first.count(b'"') % 2:
                raise InputFileError(self.path, "the header line has an unclosed quote", 1)
            if got != list(self.header):
                raise InputFileError(self.path, f"header must be {','.join(self.header)}, got "
                                     f"{_shown(','.join(got))}", 1)
        except BaseException:
            self._fh.close()
            raise
        self._data_offset = len(first)
        self.total = max(0, self.total - len(first))      # progress: the data bytes

    def _iter_csv(self) -> Iterator[Chunk]:
        names = self.header
        line = 2           # line number of the first line of the block
        start = 0          # data rows before the block
        nl = 1             # \\n bytes before the block (the header's): a non-UTF-8 byte's line
        any_rows = False
        carry = b""
        fh = self._fh
        grow_limit = max(self.block_bytes, 8 * MAX_FIELD_CHARS * len(names))
        try:
            eof = False
            while True:
                buf = carry
                while not eof and len(buf) < self.block_bytes:
                    more = fh.read(self.block_bytes - len(buf))
                    if not more:
                        eof = True
                    buf += more
                if not buf:
                    break
                cut, quoted_newline = _cut(buf, eof)
                while not cut and not eof and len(buf) < grow_limit:
                    more = fh.read(self.block_bytes)
                    if not more:
                        eof = True
                    buf += more
                    cut, quoted_newline = _cut(buf, eof)
                if not cut:        # no row ends in the buffer: a quote left open; the csv module names it
                    cut, quoted_newline = len(buf), True
                block = memoryview(buf)[:cut]
                carry = buf[cut:]
                data = None if quoted_newline else _arrow_block(block, names)
                if data is not None:
                    with np.errstate(over="ignore", invalid="ignore"):
                        finite = np.isfinite(data.sum(axis=1)).all() or np.isfinite(data).all()
                        # strict.csv_number's rule: a value over MAX_ABS is refused (by the
                        # csv-module path below, which names its field and line)
                        finite = finite and bool(np.abs(data).max(initial=0.0) <= MAX_ABS)
                if data is None or not finite:
                    data, lines = _python_block(bytes(block), line, names, self.path, nl + 1)
                    nlines = _count_lines(block)
                else:
                    # every line is a row: pyarrow refuses blank lines here (one field, not six)
                    nlines = len(data)
                    lines = np.arange(line, line + nlines)
                if len(data):
                    any_rows = True
                    yield Chunk(data, lines, start, cut)
                start += len(data)
                line += nlines
                nl += bytes(block).count(b"\n")
        except OSError as exc:
            raise InputFileError(self.path, f"cannot read: {exc.strerror or exc}") from None
        finally:
            fh.close()
        if not any_rows:
            raise InputFileError(self.path, "no data rows after the header")

    # ---------------------------------------------------------------- Parquet
    def _open_parquet(self) -> None:
        _pa()
        import pyarrow.parquet as pq

        self.unit = "row"
        fh = open_input(self.path)         # a regular file (Parquet is read from its end)
        try:
            self._pf = pq.ParquetFile(fh)
        except OSError as exc:
            fh.close()
            raise InputFileError(self.path, f"cannot read: {getattr(exc, 'strerror', None) or exc}") from None
        except Exception as exc:  # noqa: BLE001 - pyarrow raises ArrowInvalid for non-Parquet bytes
            fh.close()
            raise InputFileError(self.path, f"not a Parquet file: {exc}") from None
        schema = self._pf.schema_arrow
        names = schema.names
        twice = sorted({c for c in names if names.count(c) > 1 and c in self.header})
        if twice:
            raise InputFileError(self.path, f"column {twice[0]!r} is given twice (each of "
                                 f"{','.join(self.header)} must be one column)", field=twice[0])
        missing = [c for c in self.header if c not in names]
        if missing:
            raise InputFileError(self.path, f"columns must include {','.join(self.header)}; "
                                 f"missing {','.join(missing)} (has {_clip(','.join(names))})")
        import pyarrow as pa

        for c in self.header:
            t = schema.field(c).type
            if not (pa.types.is_integer(t) or pa.types.is_floating(t)):
                raise InputFileError(self.path, f"column {c!r} has type {t}: expected numbers "
                                     "(integer or floating point)", field=c)
        self.total = self._pf.metadata.num_rows
        if self.total == 0:
            raise InputFileError(self.path, "no data rows")

    def _iter_parquet(self) -> Iterator[Chunk]:
        import pyarrow as pa

        start = 0
        batches = self._pf.iter_batches(batch_size=PARQUET_ROWS, columns=list(self.header))
        while True:
            try:
                rb = next(batches)
            except StopIteration:
                break
            except (OSError, pa.ArrowException) as exc:   # a damaged page or footer: the input's fault
                why = " ".join(str(exc).split())
                raise InputFileError(self.path, f"damaged Parquet data after row {start}: {_clip(why, 200)}") from None
            m = rb.num_rows
            data = np.empty((m, len(self.header)))
            for k, name in enumerate(self.header):
                col = rb.column(k)
                try:
                    col = col.cast(pa.float64())
                except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
                    raise InputFileError(self.path, f"column {name!r} is not numeric ({col.type})") from None
                if col.null_count:
                    i = int(np.flatnonzero(~np.asarray(col.is_valid()))[0])
                    raise InputFileError(self.path, f"row {start + i + 1}: field {name!r} is empty (null)")
                data[:, k] = col.to_numpy(zero_copy_only=False)
            bad = ~np.isfinite(data)
            if bad.any():
                i, k = np.argwhere(bad)[0]
                raise InputFileError(self.path, f"row {start + i + 1}: field {self.header[k]!r} is not "
                                     f"finite: {float(data[i, k])!r}")
            with np.errstate(invalid="ignore"):
                big = np.abs(data) > MAX_ABS
            if big.any():
                i, k = np.argwhere(big)[0]
                raise InputFileError(self.path, f"row {start + i + 1}: field {self.header[k]!r} is too "
                                     f"large: {data[i, k]:g} (|value| > {MAX_ABS:g})")
            yield Chunk(data, np.arange(start + 1, start + m + 1), start, m)
            start += m

    def __iter__(self) -> Iterator[Chunk]:
        return self._iter_parquet() if self.parquet else self._iter_csv()

    def location(self, where: int) -> tuple[str, int | None]:
        """(prefix for a message, line for :class:`InputFileError`) of a chunk's ``where``."""
        return ("", where) if not self.parquet else (f"row {where}: ", None)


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


class BatchWriter:
    """Write float64 columns (and optionally a ``status`` string column) chunk by chunk into a
    binary file object: CSV by pyarrow's writer, or Parquet (``parquet=True``).

    The CSV header is written as before (``X,Y1,...``, unquoted); numbers are unquoted, in
    their shortest round-trip form; pyarrow quotes every string (``"ok"``).
    """

    def __init__(self, fh, columns: Sequence[str], *, parquet: bool = False, status: bool = False):
        pa = _pa()
        self.fh = fh
        self.columns = tuple(columns)
        self.status = status
        fields = [pa.field(c, pa.float64()) for c in self.columns]
        if status:
            fields.append(pa.field("status", pa.string()))
        self.schema = pa.schema(fields)
        self.parquet = parquet
        self.rows = 0
        if parquet:
            import pyarrow.parquet as pq

            # no dictionary pages for the doubles (they hardly repeat, and building one per
            # row group cost 3x the plain write: Parquet -> Parquet was 1.6-2.6x its floor);
            # the status strings keep theirs
            self._w = pq.ParquetWriter(fh, self.schema, use_dictionary=["status"] if status else False)
        else:
            import pyarrow.csv as pacsv

            fh.write((",".join(self.schema.names) + "\n").encode())
            self._w = pacsv.CSVWriter(fh, self.schema,
                                      write_options=pacsv.WriteOptions(include_header=False))

    def write(self, values: Sequence[np.ndarray], status: Sequence[str] | None = None) -> None:
        """One chunk: a float array per column (and the status strings)."""
        pa = _pa()
        arrays = [pa.array(np.asarray(v, dtype=float)) for v in values]
        if self.status:
            arrays.append(pa.array(status, type=pa.string()))
        self._w.write_batch(pa.record_batch(arrays, schema=self.schema))
        self.rows += len(arrays[0])

    def close(self) -> None:
        self._w.close()

    def abort(self) -> None:
        """Release the writer after a failure (nothing more is written; the atomic writer
        removes the temporary file): no error, and nothing left for ``__del__`` to report."""
        w, self._w = self._w, None
        if w is None:
            return
        try:
            w.close()
        except Exception:  # noqa: BLE001 - the run has already failed; its error is reported
            pass
