"""Issue 24/25, batch readers and writers (drillrivet/io/batch.py): each test failed before.

CSV: a UTF-8 BOM before the header accepted (as read_csv_numbers does), a quoted header on the
pyarrow path, quotes at the first byte of a block, the quoted path's chunk starts and line
numbers, a non-UTF-8 byte after a quote on its own line. Parquet: duplicate column names,
boolean/string columns refused by type (numeral strings are not numbers), a null blamed on its
row in a later row group, a damaged page blamed on the input, no traceback after a failed write.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest

from drillrivet.io import batch as batchio
from drillrivet.io.batch import BatchReader
from drillrivet.foundation.errors import InputFileError
from drillrivet.io.files import read_csv_numbers

pytestmark = pytest.mark.hostile
HEADER = ("x", "y", "z", "dx", "dy", "dz")
ROW = "100,-250,200,0,0,1"


def _all(path, block=None, header=HEADER):
    chunks = list(BatchReader(str(path), header, block_bytes=block))
    return (np.vstack([c.data for c in chunks]), np.concatenate([c.lines for c in chunks]).tolist(),
            [c.start for c in chunks])


# --- CSV -----------------------------------------------------------------------------------

def test_bom_before_the_header_is_accepted_like_read_csv_numbers(tmp_path):
    p = tmp_path / "in.csv"
    p.write_bytes(b"\xef\xbb\xbf" + f"{','.join(HEADER)}\n{ROW}\n".encode())
    data, lines = read_csv_numbers(str(p), HEADER)
    got, got_lines, _ = _all(p)
    assert np.array_equal(got, data) and got_lines == lines == [2]


def test_a_wrong_header_message_shows_invisible_characters(tmp_path):
    p = tmp_path / "in.csv"
    p.write_text("x\u200b,y,z,dx,dy,dz\n" + ROW + "\n")
    with pytest.raises(InputFileError) as e:
        BatchReader(str(p), HEADER)
    assert "\\u200b" in e.value.reason or "'x\\u200b'" in e.value.reason


def _arrow_csv(path, n, rng):
    vals = rng.uniform(-500, 500, (n, 6))
    tbl = pa.table({c: vals[:, k] for k, c in enumerate(HEADER)})
    pacsv.write_csv(tbl, str(path))          # quotes the header: "x","y",...
    return vals


def test_quoted_header_stays_on_the_pyarrow_path(tmp_path, monkeypatch):
    rng = np.random.default_rng(24)
    p = tmp_path / "in.csv"
    vals = _arrow_csv(p, 3000, rng)
    assert p.read_bytes().startswith(b'"x","y"')

    def no_python(*a, **k):
        raise AssertionError("the csv-module path was used")
    calls = []
    arrow = batchio._arrow_block

    def counted(*a, **k):
        calls.append(1)
        return arrow(*a, **k)
    for name in ("_python_block", "_python_rest"):
        monkeypatch.setattr(batchio, name, no_python, raising=False)
    monkeypatch.setattr(batchio, "_arrow_block", counted)
    got, lines, _ = _all(p, block=20000)
    assert np.array_equal(got, vals) and lines == list(range(2, 3002))
    assert len(calls) > 1


def test_quote_as_the_first_byte_of_a_block(tmp_path):
    p = tmp_path / "in.csv"
    rows = [ROW] * 3 + ['"1",2,3,0,0,1'] + [ROW] * 3
    text = ",".join(HEADER) + "\n" + "\n".join(rows) + "\n"
    p.write_text(text)
    block = len(",".join(HEADER) + "\n" + "\n".join([ROW] * 3) + "\n")   # cut right before the quote
    want, want_lines = read_csv_numbers(str(p), HEADER)
    for b in (len(ROW) + 1, block - len(HEADER) * 0, 7, 64):
        got, lines, _ = _all(p, block=b)
        assert np.array_equal(got, want) and lines == want_lines


def test_quoted_path_chunk_starts_and_lines(tmp_path):
    p = tmp_path / "in.csv"
    rows = ['"1","2","3","0","0","1"'] * 40
    p.write_text(",".join(HEADER) + "\n" + "\n".join(rows) + "\n\n" + ROW + "\n")
    chunks = list(BatchReader(str(p), HEADER, block_bytes=100))
    starts = [c.start for c in chunks]
    sizes = [len(c.data) for c in chunks]
    assert len(chunks) > 3
    assert starts == list(np.cumsum([0] + sizes[:-1]))
    assert np.concatenate([c.lines for c in chunks]).tolist() == list(range(2, 42)) + [43]


def test_quoted_newline_across_blocks(tmp_path):
    p = tmp_path / "in.csv"
    p.write_text(",".join(HEADER) + "\n" + ROW + '\n"1\n",2,3,0,0,1\n' + ROW + "\n1,2,3,0,0,x\n")
    with pytest.raises(InputFileError) as want:
        read_csv_numbers(str(p), HEADER)
    assert want.value.line == 6
    q = tmp_path / "ok.csv"
    q.write_text(p.read_text().replace("1,2,3,0,0,x\n", ""))
    data, lines = read_csv_numbers(str(q), HEADER)
    assert lines == [2, 4, 5]
    for b in (8, 20, 64, 1 << 20):
        with pytest.raises(InputFileError) as e:
            _all(p, block=b)
        assert str(e.value) == str(want.value)
        got, got_lines, _ = _all(q, block=b)
        assert np.array_equal(got, data) and got_lines == lines


@pytest.mark.parametrize("bad_line", [4, 3000])
def test_non_utf8_after_a_quote_names_its_line(tmp_path, bad_line):
    p = tmp_path / "in.csv"
    lines = [",".join(HEADER), '"1",2,3,0,0,1'] + [ROW] * (bad_line + 5)
    lines[bad_line - 1] = "1,2,3,0,0,\xe91"
    p.write_bytes("\n".join(lines).encode("latin-1"))
    with pytest.raises(InputFileError) as want:
        read_csv_numbers(str(p), HEADER)
    assert want.value.line == bad_line
    for b in (64, 1 << 22):
        with pytest.raises(InputFileError) as e:
            _all(p, block=b)
        assert e.value.line == bad_line and "not UTF-8" in str(e.value)


def test_batch_on_a_device_refused_before_reading(tmp_path):
    with pytest.raises(InputFileError) as e:
        BatchReader("/dev/zero", HEADER)
    assert "not a regular file" in str(e.value)


def test_header_line_is_bounded(tmp_path):
    p = tmp_path / "in.csv"
    p.write_bytes(b"x" * (1 << 20))
    with pytest.raises(InputFileError) as e:
        BatchReader(str(p), HEADER)
    assert e.value.line == 1 and "longer than" in str(e.value)


# --- Parquet -------------------------------------------------------------------------------

def _pq(path, arrays, names, **kw):
    pq.write_table(pa.Table.from_arrays(arrays, names=names), str(path), **kw)


def test_parquet_duplicate_column_names_refused(tmp_path):
    p = tmp_path / "in.parquet"
    cols = [pa.array([float(k)]) for k in range(7)]
    _pq(p, cols, ["x", "x", "y", "z", "dx", "dy", "dz"])
    with pytest.raises(InputFileError) as e:
        BatchReader(str(p), HEADER)
    assert "'x'" in str(e.value) and "twice" in str(e.value)


@pytest.mark.parametrize("array, kind", [
    (pa.array([True]), "bool"),
    (pa.array(["1.5"]), "string"),
    (pa.array([b"1"]), "binary"),
    (pa.array([1], pa.timestamp("s")), "timestamp"),
])
def test_parquet_non_numeric_columns_refused_by_type(tmp_path, array, kind):
    p = tmp_path / "in.parquet"
    cols = [pa.array([1.0])] * 6
    cols[1] = array
    _pq(p, cols, list(HEADER))
    with pytest.raises(InputFileError) as e:
        list(BatchReader(str(p), HEADER))
    assert "'y'" in str(e.value) and kind in str(e.value) and "numbers" in str(e.value)


def test_parquet_integer_columns_accepted(tmp_path):
    p = tmp_path / "in.parquet"
    _pq(p, [pa.array([1, 2], pa.int32())] * 6, list(HEADER))
    got, rows, _ = _all(p)
    assert got.tolist() == [[1.0] * 6, [2.0] * 6] and rows == [1, 2]


def test_parquet_null_blamed_on_its_row_in_a_later_row_group(tmp_path, monkeypatch):
    monkeypatch.setattr(batchio, "PARQUET_ROWS", 10)
    p = tmp_path / "in.parquet"
    z = [1.0] * 25
    z[17] = None
    cols = [pa.array([1.0] * 25)] * 6
    cols[2] = pa.array(z)
    _pq(p, cols, list(HEADER), row_group_size=10)
    with pytest.raises(InputFileError) as e:
        list(BatchReader(str(p), HEADER))
    assert "row 18: field 'z' is empty" in str(e.value)


def test_parquet_damaged_page_blamed_on_the_input(tmp_path, capsys):
    from drillrivet.cli.main import main

    p = tmp_path / "in.parquet"
    n = 5000
    _pq(p, [pa.array(np.linspace(0, 1, n) + k) for k in range(6)], list(HEADER), compression="snappy")
    raw = bytearray(p.read_bytes())
    mid = len(raw) // 2
    raw[mid:mid + 64] = b"\xff" * 64
    p.write_bytes(bytes(raw))
    out = tmp_path / "o.parquet"
    rc = main(["ik", "--batch", str(p), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 1 and not out.exists()
    assert f"error: {p}" in err and "cannot write" not in err and "Traceback" not in err


def test_no_traceback_after_a_failed_parquet_write(tmp_path):
    p = tmp_path / "in.csv"
    p.write_text(",".join(HEADER) + "\n" + ROW + "\n" + "1,2,3,0,0,x\n")
    r = subprocess.run([sys.executable, "-m", "drillrivet", "ik", "--batch", str(p), "--out",
                        str(tmp_path / "o.parquet")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "line 3" in r.stderr
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr
    assert r.stderr.strip().count("\n") == 0, r.stderr


# --- DataFrames (the API) --------------------------------------------------------------------

def _frame(**over):
    import pandas as pd

    d = {c: [100.0, -250.0, 200.0, 0.0, 0.0, 1.0][k:k + 1] for k, c in enumerate(HEADER)}
    d.update(over)
    return pd.DataFrame(d)


@pytest.mark.parametrize("over, kind", [
    ({"dz": [True]}, "bool"),
    ({"x": [100 + 0.5j]}, "complex"),
    ({"x": ["100"]}, "str"),
])
def test_dataframe_columns_refused_by_dtype(over, kind):
    import drillrivet
    from drillrivet.foundation.errors import InvalidTargetError

    with pytest.raises(InvalidTargetError) as e:
        drillrivet.solve_batch(_frame(**over))
    assert kind in str(e.value) and f"column {list(over)[0]!r} is not numeric" in str(e.value)


def test_dataframe_masked_entries_refused():
    import pandas as pd

    import drillrivet
    from drillrivet.foundation.errors import InvalidTargetError

    df = _frame()
    df["x"] = pd.array([pd.NA], dtype="Float64")
    with pytest.raises(InvalidTargetError) as e:
        drillrivet.solve_batch(df)
    assert "'x'" in str(e.value) and "missing" in str(e.value)


def test_dataframe_duplicate_columns_refused():
    import pandas as pd

    import drillrivet
    from drillrivet.foundation.errors import InvalidTargetError

    df = pd.concat([_frame(), _frame()[["x"]]], axis=1)
    with pytest.raises(InvalidTargetError) as e:
        drillrivet.solve_batch(df)
    assert "'x'" in str(e.value) and "twice" in str(e.value)


def test_masked_array_refused():
    import drillrivet
    from drillrivet.foundation.errors import ArgumentError

    pts = np.ma.masked_array([[100.0, -250.0, 200.0]], mask=[[True, False, False]])
    with pytest.raises(ArgumentError) as e:
        drillrivet.solve_batch(pts, np.array([[0.0, 0.0, 1.0]]))
    assert "masked" in str(e.value)


@pytest.mark.parametrize("value", ["no", 1, None, "True"])
def test_normalize_must_be_a_bool(value):
    import drillrivet
    from drillrivet.foundation.errors import OptionError

    for call in (lambda: drillrivet.solve([100, -250, 200], [0, 0, 1], normalize=value),
                 lambda: drillrivet.solve_batch(np.array([[100.0, -250, 200]]), np.array([[0, 0, 1.0]]),
                                                normalize=value)):
        with pytest.raises(OptionError) as e:
            call()
        assert "normalize" in str(e.value) and "True or False" in str(e.value)


# --- signals during the first block's read -----------------------------------------------------

_CHILD = r'''
import os, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)   # a background job inherits SIG_IGN
import pyarrow.csv as pacsv
real = pacsv.read_csv
def read_csv(*a, **k):               # tell the parent that pyarrow's read is starting
    os.write(2, b"READING\n")
    return real(*a, **k)
pacsv.read_csv = read_csv
from drillrivet.cli.main import main
sys.exit(main(["ik", "--batch", sys.argv[1], "--out", sys.argv[2]]))
'''


@pytest.fixture(scope="module")
def big_csv(tmp_path_factory):
    p = tmp_path_factory.mktemp("sig") / "big.csv"
    rng = np.random.default_rng(6)
    P = rng.uniform([150, -1200, 1000], [200, -1150, 1050], (150_000, 3))
    with open(p, "w") as fh:
        fh.write(",".join(HEADER) + "\n")
        fh.writelines(f"{x!r},{y!r},{z!r},0,0,1\n" for x, y, z in P)
    return p


@pytest.mark.parametrize("sig, code", [("SIGINT", 130), ("SIGTERM", 143)])
@pytest.mark.parametrize("delay", [0.0, 0.02])
def test_signal_during_the_first_read_ends_the_run(tmp_path, big_csv, sig, code, delay):
    import os
    import signal
    import time

    out = tmp_path / "o.csv"
    p = subprocess.Popen([sys.executable, "-c", _CHILD, str(big_csv), str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        buf = b""
        while b"READING" not in buf:
            ch = p.stderr.read(1)
            assert ch, "the child ended before reading"
            buf += ch
        time.sleep(delay)
        p.send_signal(getattr(signal, sig))
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == code, err.decode()[-500:]
    assert not out.exists() and not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]
    assert b"Traceback" not in err
