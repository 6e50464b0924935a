"""Issue 25, the batch files' edges (drillrivet/io/batch*.py): each test fails on a mutant that
the batch reader's and writer's other tests let live (``make mutation``;
tests/mutation/equivalents.txt lists the rest)."""

from __future__ import annotations

import io
import re

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from drillrivet.foundation.errors import InputFileError
from drillrivet.io.batch import BatchReader, BatchWriter, is_parquet
from drillrivet.io.batch_blocks import _clip, _count_lines, _cut, _shown
from drillrivet.io.files import read_csv_numbers

HEADER = ("x", "y", "z")


def _chunks(path, block=None):
    return list(BatchReader(str(path), HEADER, block_bytes=block))


def _write(tmp_path, text: str | bytes, name="in.csv"):
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


# --- CSV: progress, chunks, lines ------------------------------------------------------------

@pytest.mark.parametrize("block", [16, 40, 1 << 20])
def test_progress_adds_up_to_the_data_bytes(tmp_path, block):
    head = "x,y,z\n"
    rows = "".join(f"{k},{k + 0.5},{-k}\n" for k in range(60))
    p = _write(tmp_path, head + rows)
    r = BatchReader(str(p), HEADER, block_bytes=block)
    assert r.unit == "B" and r.total == len(rows)                   # the header's bytes are not data
    chunks = list(r)
    assert sum(c.progress for c in chunks) == len(rows)
    assert [c.start for c in chunks] == list(np.cumsum([0] + [len(c.data) for c in chunks[:-1]]))
    assert np.concatenate([c.lines for c in chunks]).tolist() == list(range(2, 62))
    assert chunks[-1].where(len(chunks[-1].data) - 1) == 61
    assert r.location(7) == ("", 7)
    assert np.array_equal(np.vstack([c.data for c in chunks]), read_csv_numbers(str(p), HEADER)[0])


def test_rows_longer_than_a_block_are_read_whole(tmp_path):
    rows = [f"0.{'1' * 30},0.{'2' * 30},0.{'3' * 30}", "4,5,6", f"0.{'7' * 40},8,9"]
    p = _write(tmp_path, "x,y,z\n" + "\n".join(rows) + "\n")
    want, want_lines = read_csv_numbers(str(p), HEADER)
    for block in (8, 16, 33):
        chunks = _chunks(p, block)
        assert np.array_equal(np.vstack([c.data for c in chunks]), want)
        assert np.concatenate([c.lines for c in chunks]).tolist() == want_lines == [2, 3, 4]


@pytest.mark.parametrize("value, match", [("1e13", "too large"), ("-1e13", "too large"), ("1e999", "not finite"),
                                          ("nan", "not finite"), ("-inf", "not finite")])
@pytest.mark.parametrize("block", [64, 1 << 20])
def test_a_value_too_large_or_not_finite_in_a_late_block_names_its_line(tmp_path, value, match, block):
    rows = ["1,2,3"] * 200
    rows[150] = f"1,{value},3"
    p = _write(tmp_path, "x,y,z\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputFileError) as want:
        read_csv_numbers(str(p), HEADER)
    with pytest.raises(InputFileError) as e:
        _chunks(p, block)
    assert e.value.line == want.value.line == 152 and match in str(e.value)
    assert str(e.value) == str(want.value)


def test_a_value_at_the_bound_is_accepted(tmp_path):
    p = _write(tmp_path, "x,y,z\n1e12,-1e12,0\n")
    (c,) = _chunks(p)
    assert c.data.tolist() == [[1e12, -1e12, 0.0]]


def test_a_row_with_a_wrong_field_count_names_its_line(tmp_path):
    p = _write(tmp_path, "x,y,z\n1,2,3\n\n1,2\n")
    with pytest.raises(InputFileError) as e:
        _chunks(p, 64)
    assert e.value.line == 4 and "expected 3 fields (x,y,z), got 2" in str(e.value)


def test_only_blank_lines_after_the_header_is_no_data(tmp_path):
    p = _write(tmp_path, "x,y,z\n\n,,\n  \n")
    with pytest.raises(InputFileError, match="no data rows after the header"):
        _chunks(p, 8)


def test_header_errors(tmp_path):
    for text, line, match in [(b"x,y\n1,2\n", 1, "header must be x,y,z, got x,y"),
                              (b'"x,y,z\n1,2,3\n', 1, "unclosed quote"),
                              (b"x,\xffy,z\n1,2,3\n", 1, "not UTF-8 text: byte 0xff at column 3"),
                              (b"  \n1,2,3\n", 1, "empty file"),
                              (b"\xef\xbb\xbf\n1,2,3\n", 1, "empty file")]:
        p = _write(tmp_path, text)
        with pytest.raises(InputFileError, match=match) as e:
            BatchReader(str(p), HEADER)
        assert e.value.line == line
    p = _write(tmp_path, " x , y ,z \n1,2,3\n")                # fields stripped, as read_csv_numbers
    assert _chunks(p)[0].data.tolist() == [[1.0, 2.0, 3.0]]


def test_an_invisible_character_in_the_header_is_shown_escaped(tmp_path):
    p = _write(tmp_path, "x,y\u200b,z\n1,2,3\n")
    with pytest.raises(InputFileError) as e:
        BatchReader(str(p), HEADER)
    assert "got x,y\\u200b,z" in str(e.value)


def test_a_non_utf8_byte_in_a_block_names_its_line_and_column(tmp_path):
    p = _write(tmp_path, b"x,y,z\n1,2,3\n4,5,6\n7,8\xfe,9\n")
    for block in (8, 64, 1 << 20):
        with pytest.raises(InputFileError) as e:
            _chunks(p, block)
        assert e.value.line == 4 and "byte 0xfe at column 4" in str(e.value)


# --- the block helpers -------------------------------------------------------------------------

def test_cut_after_the_last_newline_outside_quotes():
    assert _cut(b"1,2\n3,4\n5", False) == (8, False)
    assert _cut(b"1,2\n3,4\n5", True) == (9, False)
    assert _cut(b'1,"2\n3",4\n5', False) == (10, True)         # the first newline is quoted
    assert _cut(b'1,"2\n3', False) == (0, True)                 # no record ends
    assert _cut(b'1,"2\n3",4\n', True) == (10, True)
    assert _cut(b'"1",2\n', False) == (6, False)
    assert _cut(b"no newline", False) == (0, False)


def test_count_lines_like_the_csv_module():
    assert _count_lines(b"a\nb\n") == 2 and _count_lines(b"a\nb") == 2
    assert _count_lines(b"a\r\nb\r\n") == 2 and _count_lines(b"a\rb\r") == 2
    assert _count_lines(b"") == 1


def test_shown_and_clip():
    assert _clip("a" * 80) == "a" * 80
    assert _clip("a" * 81) == "a" * 77 + "..." and len(_clip("b" * 200)) == 80
    assert _clip("abcdef", 5) == "ab..."
    assert _shown("x,y,z") == "x,y,z" and _shown("x,\u00e9") == "x,\\xe9" and _shown("x\ty") == "x\\ty"


def test_is_parquet_by_the_extension_in_any_case():
    assert is_parquet("a.parquet") and is_parquet("A.PARQUET") and is_parquet("a.Parquet")
    assert not is_parquet("a.csv") and not is_parquet("parquet") and not is_parquet("a.parquet.csv")


# --- Parquet --------------------------------------------------------------------------------------

def _pq(tmp_path, cols: dict, **kw):
    p = tmp_path / "in.parquet"
    pq.write_table(pa.table(cols), str(p), **kw)
    return p


def test_parquet_progress_is_in_rows_and_rows_are_numbered_from_one(tmp_path, monkeypatch):
    from drillrivet.io import batch as batchio

    monkeypatch.setattr(batchio, "PARQUET_ROWS", 4)
    v = np.arange(10.0)
    p = _pq(tmp_path, {"x": v, "y": -v, "z": 2 * v}, row_group_size=4)
    r = BatchReader(str(p), HEADER)
    assert r.unit == "row" and r.total == 10
    chunks = list(r)
    assert [c.start for c in chunks] == [0, 4, 8] and [c.progress for c in chunks] == [4, 4, 2]
    assert np.concatenate([c.lines for c in chunks]).tolist() == list(range(1, 11))
    assert np.array_equal(np.vstack([c.data for c in chunks]), np.column_stack([v, -v, 2 * v]))
    assert r.location(7) == ("row 7: ", None)


@pytest.mark.parametrize("value, match", [(np.inf, "row 3: field 'y' is not finite: inf"),
                                          (-np.inf, "row 3: field 'y' is not finite: -inf"),
                                          (2e12, "row 3: field 'y' is too large: 2e+12"),
                                          (-2e12, "row 3: field 'y' is too large: -2e+12")])
def test_parquet_values_not_finite_or_too_large_name_their_row(tmp_path, value, match):
    y = np.array([1.0, 2.0, value, np.nan if np.isinf(value) else 5.0])   # the first bad row named
    p = _pq(tmp_path, {"x": np.ones(4), "y": y, "z": np.ones(4)})
    with pytest.raises(InputFileError, match=re.escape(match)):
        _chunks(p)


def test_parquet_bound_value_accepted_and_null_blamed_on_its_row(tmp_path):
    p = _pq(tmp_path, {"x": [1e12, 2.0], "y": [-1e12, 2.0], "z": [0.0, 1.0]})
    assert np.vstack([c.data for c in _chunks(p)]).tolist() == [[1e12, -1e12, 0.0], [2.0, 2.0, 1.0]]
    p = _pq(tmp_path, {"x": [1.0, 2.0, 3.0], "y": [1.0, 2.0, 3.0], "z": pa.array([1.0, 2.0, None])})
    with pytest.raises(InputFileError, match="row 3: field 'z' is empty"):
        _chunks(p)


def test_parquet_without_rows_or_with_missing_columns(tmp_path):
    p = _pq(tmp_path, {"x": pa.array([], pa.float64()), "y": pa.array([], pa.float64()),
                       "z": pa.array([], pa.float64())})
    with pytest.raises(InputFileError, match="no data rows"):
        BatchReader(str(p), HEADER)
    p = _pq(tmp_path, {"x": [1.0], "q": [1.0]})
    with pytest.raises(InputFileError, match="columns must include x,y,z; missing y,z \\(has x,q\\)"):
        BatchReader(str(p), HEADER)


def test_parquet_column_of_decimals_is_read_as_numbers_or_refused_by_type(tmp_path):
    import decimal

    p = _pq(tmp_path, {"x": [1.0], "y": pa.array([decimal.Decimal("1.5")]), "z": [1.0]})
    with pytest.raises(InputFileError) as e:
        _chunks(p)
    assert "'y'" in str(e.value) and "decimal" in str(e.value)


# --- the writer ------------------------------------------------------------------------------------

def test_writer_csv_and_parquet_columns_rows_and_status(tmp_path):
    fh = io.BytesIO()
    w = BatchWriter(fh, ("a", "b"))
    w.write([np.array([1.0, 2.5]), np.array([-0.0, 1e-300])])
    w.write([np.array([3.0]), np.array([4.0])])
    w.close()
    assert w.rows == 3
    assert fh.getvalue().decode().splitlines() == ["a,b", "1,-0", "2.5,1e-300", "3,4"]
    p = tmp_path / "o.parquet"
    with open(p, "wb") as f:
        w = BatchWriter(f, ("a", "b"), parquet=True, status=True)
        w.write([np.array([1.0, 2.0]), np.array([3.0, 4.0])], ["ok", "no"])
        w.close()
    t = pq.read_table(str(p))
    assert t.column_names == ["a", "b", "status"] and t.column("status").to_pylist() == ["ok", "no"]
    assert t.column("a").to_pylist() == [1.0, 2.0] and t.schema.field("a").type == pa.float64()
    assert w.rows == 2
    # dictionary pages for the status strings only (the doubles hardly repeat)
    meta = pq.ParquetFile(str(p)).metadata.row_group(0)
    assert "RLE_DICTIONARY" in meta.column(2).encodings and "RLE_DICTIONARY" not in meta.column(0).encodings
    with open(p, "wb") as f:
        w = BatchWriter(f, ("a",), parquet=True)
        w.write([np.array([1.0, 1.0, 1.0])])
        w.close()
    assert "RLE_DICTIONARY" not in pq.ParquetFile(str(p)).metadata.row_group(0).column(0).encodings


def test_writer_abort_releases_it_once_and_quietly():
    fh = io.BytesIO()
    w = BatchWriter(fh, ("a",), parquet=True)
    w.write([np.array([1.0])])
    inner = w._w
    w.abort()
    assert not inner.is_open                # the Parquet writer is closed by the first abort
    w.abort()                        # a second abort: nothing left to release
    assert w._w is None


# --- the input file: a named pipe, an interrupted first read ----------------------------------

def test_a_named_pipe_is_read_and_its_progress_total_is_unknown(tmp_path):
    import os
    import threading

    fifo = tmp_path / "in.csv"
    os.mkfifo(fifo)
    text = "x,y,z\n1,2,3\n4,5,6\n"
    t = threading.Thread(target=lambda: fifo.write_text(text))
    t.start()
    try:
        r = BatchReader(str(fifo), HEADER, block_bytes=8)
        assert r.total == 0                        # a pipe has no size: no byte total
        got = np.vstack([c.data for c in r])
    finally:
        t.join(10)
    assert got.tolist() == [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]


def test_a_header_only_file_has_no_data_bytes(tmp_path):
    r = BatchReader(str(_write(tmp_path, "x,y,z\n")), HEADER)
    assert r.total == 0
    with pytest.raises(InputFileError, match="no data rows"):
        list(r)


def test_the_file_is_closed_when_the_first_read_is_interrupted(tmp_path, monkeypatch):
    from drillrivet.io import batch as batchio

    p = _write(tmp_path, "x,y,z\n1,2,3\n")
    opened = []
    real = batchio.open_input

    class Interrupted:
        def __init__(self, fh):
            self.fh = fh
            opened.append(self)

        def fileno(self):
            return self.fh.fileno()

        def readline(self, n):
            raise KeyboardInterrupt

        def close(self):
            self.fh.close()

    monkeypatch.setattr(batchio, "open_input", lambda path, **kw: Interrupted(real(path, **kw)))
    with pytest.raises(KeyboardInterrupt):
        BatchReader(str(p), HEADER)
    assert opened and opened[0].fh.closed


def test_block_bytes_is_keyword_only(tmp_path):
    p = _write(tmp_path, "x,y,z\n1,2,3\n")
    with pytest.raises(TypeError):
        BatchReader(str(p), HEADER, 64)
    assert len(BatchReader(str(p), HEADER, block_bytes=64).header) == 3


def test_a_header_the_csv_module_refuses_is_line_1(tmp_path):
    p = _write(tmp_path, b"x,y\r,z\n1,2,3\n")          # a lone carriage return inside the header
    with pytest.raises(InputFileError) as e:
        BatchReader(str(p), HEADER)
    assert e.value.line == 1


def test_a_read_error_in_a_block_is_named_by_its_reason(tmp_path):
    import errno

    p = _write(tmp_path, "x,y,z\n1,2,3\n")
    r = BatchReader(str(p), HEADER)

    class Failing:
        def read(self, n):
            raise OSError(errno.EIO, "Input/output error")

        def close(self):
            r_fh.close()
    r_fh, r._fh = r._fh, Failing()
    with pytest.raises(InputFileError) as e:
        list(r)
    assert str(e.value).endswith("cannot read: Input/output error") and r_fh.closed


@pytest.mark.parametrize("text, column", [(b"x,y,z\n1,2,3\r4,5,6\n1,\xff,9\n", 3),   # a lone CR ends a row
                                          (b"x,y,z\n\n1,\xff,3\n", 3),                  # a blank line first
                                          (b"x,y,z\n\n12,3\xff,3\n", 5),
                                          (b"x,y,z\n1,2,3\n\n\n1,\xff,3\n", 3)])
def test_a_non_utf8_line_is_counted_like_read_csv_numbers(tmp_path, text, column):
    p = _write(tmp_path, text)
    with pytest.raises(InputFileError) as want:
        read_csv_numbers(str(p), HEADER)
    for block in (6, 12, 1 << 20):
        with pytest.raises(InputFileError) as e:
            _chunks(p, block)
        assert e.value.line == want.value.line and f"not UTF-8 text: byte 0xff at column {column}" in str(e.value)


def test_pyarrows_signal_handlers_are_turned_off_once(monkeypatch):
    from drillrivet.io import batch_blocks

    calls = []
    monkeypatch.setattr(batch_blocks, "_SIGNALS_OFF", False)
    monkeypatch.setattr(pa, "enable_signal_handlers", lambda on: calls.append(on))
    batch_blocks._pa()
    batch_blocks._pa()
    assert calls == [False]
    # a fresh import starts with the handlers not yet turned off
    import importlib

    calls.clear()
    importlib.reload(batch_blocks)
    batch_blocks._pa()
    assert calls == [False]


def test_writer_options_are_keyword_only_and_abort_is_quiet_after_a_failed_file():
    with pytest.raises(TypeError):
        BatchWriter(io.BytesIO(), ("a",), True)
    fh = io.BytesIO()
    w = BatchWriter(fh, ("a",), parquet=True)
    w.write([np.array([1.0])])
    fh.close()                               # the output failed: closing the writer raises
    w.abort()                                # ... which abort swallows (the run's error is reported)
    assert w._w is None


def test_a_damaged_parquet_page_is_an_input_error_naming_the_row(tmp_path):
    n = 5000
    p = _pq(tmp_path, {c: np.linspace(0, 1, n) + k for k, c in enumerate(HEADER)}, compression="snappy")
    raw = bytearray(p.read_bytes())
    footer = int.from_bytes(raw[-8:-4], "little") + 8          # the metadata stays readable
    raw[4:len(raw) - footer] = b"\xff" * (len(raw) - footer - 4)  # every page damaged
    p.write_bytes(bytes(raw))
    with pytest.raises(InputFileError, match="damaged Parquet data after row 0: "):
        _chunks(p)


def test_a_parquet_file_that_cannot_be_read_is_named_by_its_reason(tmp_path, monkeypatch):
    import errno

    p = _pq(tmp_path, {c: [1.0] for c in HEADER})

    def failing(fh):
        raise OSError(errno.EIO, "Input/output error")
    monkeypatch.setattr(pq, "ParquetFile", failing)
    with pytest.raises(InputFileError) as e:
        BatchReader(str(p), HEADER)
    assert str(e.value).endswith("cannot read: Input/output error")


def test_the_header_line_bound_is_four_fields(tmp_path):
    from drillrivet.io.strict import MAX_FIELD_CHARS

    limit = 4 * MAX_FIELD_CHARS                           # the bound the message states
    p = _write(tmp_path, b"x" * (limit + 10))
    with pytest.raises(InputFileError, match=f"the header line is longer than {limit} bytes"):
        BatchReader(str(p), HEADER)


def test_a_parquet_integer_a_double_cannot_hold_is_refused_by_its_column(tmp_path):
    # 2**53 + 1 has no double: pyarrow's safe cast refuses it, named as the column's fault
    p = _pq(tmp_path, {"x": pa.array([1, 2**53 + 1], pa.int64()), "y": [1.0, 2.0], "z": [1.0, 2.0]})
    with pytest.raises(InputFileError, match=r"column 'x' is not numeric \(int64\)"):
        _chunks(p)
