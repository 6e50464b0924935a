"""`drillrivet ik --batch`, streaming: today's doubles, --keep-going, Parquet, errors in late
chunks, atomic output."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from drillrivet.cli.main import main
from drillrivet.models.machine import AXES

DATA = Path(__file__).parents[1] / "data"


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


GOLDEN = [
    ("golden", []),
    ("golden_wide", ["--machine", str(DATA / "golden_wide_machine.yaml"),
                     "--current", str(DATA / "golden_wide_current.json")]),
]


def _batch_out(capsys, tmp_path, case, extra):
    out = tmp_path / "out.csv"
    rc, _, err = run(capsys, "ik", "--batch", str(DATA / f"{case}_in.csv"), "--out", str(out), *extra)
    assert rc == 0, err
    got = _rows(out)
    assert got[0] == list(_axes(extra)) and len(got) == 301
    return np.array(got[1:], dtype=float)


def _axes(extra):
    from drillrivet.runtime.modules import kinematics
    from drillrivet.models.machine import load_machine
    return kinematics(load_machine(extra[1]) if extra else load_machine()).machine.report


@pytest.mark.parametrize("case, extra", GOLDEN)
def test_streaming_batch_equals_in_memory_solve_bit_for_bit(capsys, tmp_path, case, extra):
    """On the machine that runs it: every double the streaming `ik --batch` writes parses back
    to the double of an in-memory `solve_batch` of the same rows (and sign of zero), so the
    file path adds nothing to the numbers (no golden doubles: they depend on the SIMD level)."""
    from drillrivet.application.api import solve_batch
    from drillrivet.cli.commands.ik import _read_current
    from drillrivet.models.machine import load_machine
    a = _batch_out(capsys, tmp_path, case, extra)
    rows = np.array(_rows(DATA / f"{case}_in.csv")[1:], dtype=float)
    machine = load_machine(extra[1]) if extra else None
    current = _read_current(extra[3], machine) if extra else None
    sol = solve_batch(rows[:, :3], rows[:, 3:], machine=machine, current=current)
    b = sol.as_array()
    assert a.shape == b.shape
    assert np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b))


@pytest.mark.parametrize("case, extra", GOLDEN)
def test_same_doubles_as_main_within_two_ulp(capsys, tmp_path, case, extra):
    """Against the committed files main's `ik --batch` wrote (tests/data/*_out_main.csv, on an
    AVX-512 host; golden_wide's current is read 2 pi-aware as issue 12 asks: A2 = -210 deg
    outside [-200, 200] is 150 deg): every value within 2 ulp of its column's largest magnitude
    (numpy's vectorised sin/cos/arctan2 differ by an ulp between SIMD levels; a real change of
    the closed form moves values by far more)."""
    a = _batch_out(capsys, tmp_path, case, extra)
    want = _rows(DATA / f"{case}_out_main.csv")
    assert want[0] == list(AXES)
    b = np.array([[float(v) for v in r] for r in want[1:]])
    tol = 2 * np.spacing(np.abs(b).max(axis=0))
    assert np.all(np.abs(a - b) <= tol), (np.abs(a - b) / np.spacing(np.abs(b).max(axis=0))).max(axis=0)
    big = np.abs(b) > tol
    assert np.array_equal(np.signbit(a)[big], np.signbit(b)[big])


def _tilted_file(path, example, n=20000, bad=12345, rng=None):
    from drillrivet.application.workspace import sample_targets
    from drillrivet.models.machine import load_machine
    P, O, _ = sample_targets(load_machine(), n, rng)
    t = math.radians(20)
    P[bad], O[bad] = example.point, [-math.sin(t), 0.0, math.cos(t)]     # B = 20 deg
    with open(path, "w") as fh:
        fh.write("x,y,z,dx,dy,dz\n")
        for p, o in zip(P, O):
            fh.write(",".join(repr(float(v)) for v in (*p, *o)) + "\n")
    return P, O


def test_keep_going_20000_rows_one_infeasible(capsys, tmp_path, example, rng):
    fin, fout = tmp_path / "in.csv", tmp_path / "out.csv"
    _tilted_file(fin, example, rng=rng)
    rc, _, err = run(capsys, "ik", "--batch", str(fin), "--out", str(fout), "--keep-going")
    assert rc == 3
    rows = _rows(fout)
    assert rows[0] == list(AXES) + ["status"] and len(rows) == 20001
    failed = [(i, r) for i, r in enumerate(rows[1:]) if r[-1] != "ok"]
    assert len(failed) == 1 and failed[0][0] == 12345
    status = failed[0][1][-1]
    assert status.startswith("no feasible branch: axis B = 20 deg is outside its limits [-5, 5] deg")
    assert all(v == "nan" for v in failed[0][1][:-1])
    assert "solved 19999 of 20000 targets" in err and "failed: 1" in err
    assert "100%" in err                                   # the progress bar reached its total
    # without --keep-going: exit 1 naming the line (header + 12345 rows before it), no file
    fout.unlink()
    rc, _, err = run(capsys, "ik", "--batch", str(fin), "--out", str(fout))
    assert rc == 1 and "line 12347: no feasible branch: axis B" in err and not fout.exists()


def test_keep_going_all_ok_exits_0_and_malformed_exits_1(capsys, tmp_path, example):
    fin, fout = tmp_path / "in.csv", tmp_path / "out.csv"
    good = ",".join(repr(float(v)) for v in [*example.point, *example.normal])
    fin.write_text(f"x,y,z,dx,dy,dz\n{good}\n{good}\n")
    rc, _, _ = run(capsys, "ik", "--batch", str(fin), "--out", str(fout), "--keep-going")
    assert rc == 0 and [r[-1] for r in _rows(fout)[1:]] == ["ok", "ok"]
    fout.unlink()
    fin.write_text(f"x,y,z,dx,dy,dz\n{good}\n1,2,three,0,0,1\n")
    rc, _, err = run(capsys, "ik", "--batch", str(fin), "--out", str(fout), "--keep-going")
    assert rc == 1 and "line 3: field 'z' is not a number" in err
    assert list(tmp_path.iterdir()) == [fin]       # nothing partial, no temporary file


def test_error_in_a_late_chunk_names_its_line(capsys, tmp_path, example, monkeypatch):
    import drillrivet.io.batch
    monkeypatch.setattr(drillrivet.io.batch, "BLOCK_BYTES", 4096)
    good = ",".join(repr(float(v)) for v in [*example.point, *example.normal])
    rows = [good] * 3000
    rows[2500] = "0,0,0,0,1,0"
    rows.insert(10, "")
    fin, fout = tmp_path / "in.csv", tmp_path / "out.csv"
    fin.write_text("x,y,z,dx,dy,dz\n" + "\n".join(rows) + "\n")
    rc, _, err = run(capsys, "ik", "--batch", str(fin), "--out", str(fout))
    assert rc == 1 and "line 2503: normal [0.0, 1.0, 0.0] is parallel to the B axis" in err
    assert not fout.exists()
    rc, _, err = run(capsys, "ik", "--batch", str(fin), "--out", str(fout), "--keep-going")
    assert rc == 3
    status = [r[-1] for r in _rows(fout)[1:]]
    assert len(status) == 3000 and status[2500].startswith("normal [0.0, 1.0, 0.0] is parallel")
    assert status.count("ok") == 2999


def test_parquet_in_and_out(capsys, tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq
    src = _rows(DATA / "golden_in.csv")
    data = np.array(src[1:], dtype=float)
    fin = tmp_path / "in.parquet"
    pq.write_table(pa.table({c: data[:, k] for k, c in enumerate(src[0])}), fin)
    out_pq, out_csv = tmp_path / "out.parquet", tmp_path / "out.csv"
    assert run(capsys, "ik", "--batch", str(fin), "--out", str(out_pq))[0] == 0
    assert run(capsys, "ik", "--batch", str(DATA / "golden_in.csv"), "--out", str(out_csv))[0] == 0
    t = pq.read_table(out_pq)
    assert t.column_names == list(AXES)
    want = np.array(_rows(out_csv)[1:], dtype=float)
    assert np.array_equal(np.column_stack([t.column(a).to_numpy() for a in AXES]), want)
    rc, _, _ = run(capsys, "ik", "--batch", str(fin), "--out", str(out_pq), "--keep-going")
    assert rc == 0 and pq.read_table(out_pq).column("status").to_pylist() == ["ok"] * 300
