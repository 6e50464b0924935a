"""Streaming batch files: the chunked reader keeps read_csv_numbers' rules and line numbers
across block boundaries; the writer's doubles parse back exactly; Parquet in and out."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from drillrivet.io.batch import BatchReader, BatchWriter
from drillrivet.foundation.errors import InputFileError
from drillrivet.io.files import read_csv_numbers

HEADER = ("x", "y", "z")


def _read_all(path, block):
    data, lines = [], []
    for c in BatchReader(path, HEADER, block_bytes=block):
        assert c.data.shape[1] == 3 and len(c.lines) == len(c.data)
        data.append(c.data)
        lines.extend(c.lines.tolist())
    return np.vstack(data), lines


def _outcome(fn):
    try:
        return fn()
    except InputFileError as exc:
        return ("error", str(exc))


FIELDS = st.sampled_from(["1", "-2.5", "0.1", "1e-300", "+7", ".5", "5.", " 3 ", "1_0", "nan", "inf",
                          "", "x", '"4"', "1e400", "0x10", "-0", "123456789012345678901234567890"])
LINE = st.one_of(st.lists(FIELDS, min_size=3, max_size=3).map(",".join),
                 st.lists(FIELDS, min_size=2, max_size=4).map(",".join),
                 st.just(""), st.just("  "), st.just(",,"),
                 st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=3, max_size=3)
                 .map(lambda v: ",".join(map(repr, v))))


@settings(max_examples=150, deadline=None)
@given(lines=st.lists(LINE, min_size=0, max_size=12), eol=st.sampled_from(["\n", "\r\n"]),
       last_eol=st.booleans(), block=st.integers(8, 120))
def test_chunked_reader_equals_read_csv_numbers(tmp_path_factory, lines, eol, last_eol, block):
    """Same data, same line numbers, same error messages, whatever the block size."""
    path = tmp_path_factory.mktemp("r") / "in.csv"
    text = eol.join(["x,y,z"] + lines) + (eol if last_eol else "")
    path.write_bytes(text.encode())
    want = _outcome(lambda: read_csv_numbers(str(path), HEADER))
    got = _outcome(lambda: _read_all(str(path), block))
    if isinstance(want[0], str):
        assert got == want
    else:
        assert not isinstance(got[0], str), got
        assert got[1] == want[1]
        assert np.array_equal(got[0], want[0]) and np.array_equal(np.signbit(got[0]), np.signbit(want[0]))


def test_error_line_numbers_are_right_in_a_late_block(tmp_path):
    path = tmp_path / "in.csv"
    rows = ["1.5,2.5,3.5"] * 5000
    rows[4321] = "1.5,oops,3.5"
    rows.insert(100, "")                   # a blank line before it shifts the line numbers
    path.write_text("x,y,z\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputFileError) as e:
        _read_all(str(path), 1024)
    # line 1 the header, row k on line k + 2, one blank line before it
    assert e.value.line == 4321 + 2 + 1 and "field 'y' is not a number: 'oops'" in str(e.value)
    with pytest.raises(InputFileError) as ref:
        read_csv_numbers(str(path), HEADER)
    assert str(ref.value) == str(e.value)


def test_quoted_newline_is_read_like_the_csv_module(tmp_path):
    path = tmp_path / "in.csv"
    path.write_text('x,y,z\n1,2,3\n"4",5,6\n7,"8\n",9\n10,11,12\n')
    data, lines = _read_all(str(path), 8)
    want, want_lines = read_csv_numbers(str(path), HEADER)
    assert np.array_equal(data, want) and lines == want_lines == [2, 3, 5, 6]   # a record is numbered by its last line


def test_header_and_empty_files(tmp_path):
    for text, match in [("", "empty file"), ("a,b,c\n1,2,3\n", "header must be x,y,z, got a,b,c"),
                        ("x,y,z\n", "no data rows"), ("x,y,z\n\n\n", "no data rows")]:
        path = tmp_path / "in.csv"
        path.write_text(text)
        with pytest.raises(InputFileError, match=match):
            _read_all(str(path), 64)


def test_non_utf8_names_the_line(tmp_path):
    path = tmp_path / "in.csv"
    path.write_bytes(b"x,y,z\n1,2,3\n1,\xff,3\n")
    with pytest.raises(InputFileError) as e:
        _read_all(str(path), 64)
    assert e.value.line == 3 and "UTF-8" in str(e.value)


def test_written_doubles_parse_back_exactly(tmp_path, rng):
    """pyarrow's shortest round-trip form: every value parses back to the double written (as
    the repr() written before did), -0.0 and extremes included."""
    vals = np.concatenate([rng.normal(size=3000) * 10.0 ** rng.integers(-300, 300, size=3000),
                           [0.0, -0.0, 5e-324, 1.7976931348623157e308, 0.1, 1 / 3, 1e16, 1e21, 123.0]])
    path = tmp_path / "out.csv"
    with open(path, "wb") as fh:
        w = BatchWriter(fh, ("A", "B"), status=True)
        w.write([vals, -vals], ["ok"] * len(vals))
        w.close()
    lines = path.read_text().splitlines()
    assert lines[0] == "A,B,status"
    import csv
    rows = list(csv.reader(lines[1:]))
    got = np.array([[float(r[0]), float(r[1])] for r in rows])
    assert np.array_equal(got[:, 0], vals) and np.array_equal(got[:, 1], -vals)
    assert np.array_equal(np.signbit(got[:, 0]), np.signbit(vals))
    assert {r[2] for r in rows} == {"ok"}
    assert [float(repr(float(v))) for v in vals] == got[:, 0].tolist()


def test_parquet_round_trip_and_errors(tmp_path, rng):
    import pyarrow as pa
    import pyarrow.parquet as pq
    data = rng.normal(size=(70000, 3))
    path = tmp_path / "in.parquet"
    pq.write_table(pa.table({"z": data[:, 2], "x": data[:, 0], "y": data[:, 1], "extra": data[:, 0]}),
                   path, row_group_size=30000)
    r = BatchReader(str(path), HEADER)
    assert r.total == 70000
    chunks = list(r)
    assert np.array_equal(np.vstack([c.data for c in chunks]), data)
    assert chunks[1].lines[0] == chunks[0].lines[-1] + 1
    bad = data.copy()
    bad[45000, 1] = np.nan
    pq.write_table(pa.table({"x": bad[:, 0], "y": bad[:, 1], "z": bad[:, 2]}), path)
    with pytest.raises(InputFileError, match="row 45001: field 'y' is not finite"):
        list(BatchReader(str(path), HEADER))
    pq.write_table(pa.table({"x": bad[:, 0], "y": bad[:, 1]}), path)
    with pytest.raises(InputFileError, match="missing z"):
        BatchReader(str(path), HEADER)
    path.write_text("x,y,z\n1,2,3\n")
    with pytest.raises(InputFileError, match="not a Parquet file"):
        BatchReader(str(path), HEADER)
