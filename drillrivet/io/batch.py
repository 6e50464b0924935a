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
import os
import stat
from dataclasses import dataclass
from typing import Iterator, Sequence

import numpy as np

from drillrivet.foundation.errors import InputFileError
# the block parsers and the writer, one module each (this module is their one import path;
# the reader looks the parsers up here, so a test can replace one)
from drillrivet.io.batch_blocks import (_arrow_block, _clip, _count_lines, _cut, _decode, _pa,
                                        _python_block, _shown)
from drillrivet.io.batch_writer import BatchWriter
from drillrivet.io.strict import MAX_ABS, MAX_FIELD_CHARS, open_input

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
