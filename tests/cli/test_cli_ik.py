"""`drillrivet ik`: default table, --json, custom targets, --current, batch files, bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

from drillrivet.cli.main import main
from drillrivet.models.machine import AXES


def run(capsys, *args):
    rc = main(list(args))
    out, err = capsys.readouterr()
    return rc, out, err


def test_default_prints_table1_comparison(capsys, example):
    rc, out, _ = run(capsys, "ik")
    assert rc == 0
    assert "10 of 10 Table 1 values equal the paper at every printed digit" in out
    for axis, (value, dec) in example.table1.items():
        line = next(l for l in out.splitlines() if l.startswith(f"{axis} "))
        assert f"{value:.{dec}f}" in line and line.endswith("yes")


def test_json_keys_are_exactly_the_axes(capsys):
    rc, out, _ = run(capsys, "ik", "--json")
    d = json.loads(out)
    assert rc == 0 and list(d) == list(AXES)
    assert d["A2"] == pytest.approx(18.1164, abs=5e-5)


def test_point_and_normal(capsys):
    rc, out, _ = run(capsys, "ik", "--point", "-3009.117", "533.120", "522.966",
                     "--normal", "0", "0", "1", "--json")
    d = json.loads(out)
    assert rc == 0 and d["A2"] == pytest.approx(0, abs=1e-12) and d["B"] == pytest.approx(0, abs=1e-12)


def test_all_branches_lists_the_rejected_one(capsys):
    rc, out, _ = run(capsys, "ik", "--all-branches")
    assert rc == 0 and "rejected: " in out and "A2 = 161.884 deg outside [-35, 35] deg" in out


def test_current_file_and_machine_file(capsys, tmp_path, wide_machine):
    import yaml
    mf = tmp_path / "wide.yaml"
    mf.write_text(yaml.safe_dump(wide_machine.to_dict()))
    rc, out, _ = run(capsys, "ik", "--machine", str(mf), "--all-branches", "--json")
    b2 = json.loads(out)[1]
    assert b2["feasible"]
    cf = tmp_path / "cur.json"
    cf.write_text(json.dumps(b2["axes"]))
    rc, out, _ = run(capsys, "ik", "--machine", str(mf), "--current", str(cf), "--json")
    assert rc == 0 and json.loads(out)["A2"] == pytest.approx(b2["axes"]["A2"])


@pytest.mark.parametrize("args, match", [
    (["--point", "0", "0", "0", "--normal", "0", "1", "0"], "parallel to the B axis"),
    (["--point", "0", "0", "0", "--normal", "0", "0", "0"], "zero vector"),
    (["--point", "0", "0", "0", "--normal", "0", "0", "2"], "norm 2"),
    (["--point", "0", "0", "0", "--normal", "nan", "0", "1"], "non-finite"),
    (["--point", "0", "0", "90000", "--normal", "0", "0", "1"], "no feasible branch: axis"),
    (["--machine", "/nonexistent.yaml"], "cannot read"),
    (["--batch", "x.csv"], "needs --out"),
])
def test_bad_input_gives_message_and_nonzero_exit(capsys, args, match):
    rc, out, err = run(capsys, "ik", *args)
    assert rc == 1 and match in err and "Traceback" not in err
    assert err.startswith("drillrivet ik: error: ")


def test_bad_current_file(capsys, tmp_path):
    f = tmp_path / "c.json"
    f.write_text('{"X": 1,\n "A2": }')
    rc, _, err = run(capsys, "ik", "--current", str(f))
    assert rc == 1 and "line 2" in err
    f.write_text('{"W": 1}')
    rc, _, err = run(capsys, "ik", "--current", str(f))
    assert rc == 1 and "unknown axis 'W'" in err


def _write_batch(path, rows):
    path.write_text("x,y,z,dx,dy,dz\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))


def test_batch_round_trip(capsys, tmp_path, example, rng):
    from drillrivet.application.workspace import sample_targets
    from drillrivet.models.machine import load_machine
    P, O, _ = sample_targets(load_machine(), 50, rng)
    rows = [list(example.point) + list(example.normal)] + [list(p) + list(o) for p, o in zip(P, O)]
    fin, fout = tmp_path / "in.csv", tmp_path / "out.csv"
    _write_batch(fin, rows)
    rc, _, err = run(capsys, "ik", "--batch", str(fin), "--out", str(fout))
    assert rc == 0
    lines = fout.read_text().splitlines()
    assert lines[0] == ",".join(AXES) and len(lines) == 52
    first = dict(zip(AXES, map(float, lines[1].split(","))))
    for axis, (value, dec) in example.table1.items():
        assert round(first[axis], dec) == value
    from drillrivet import solve_batch
    ref = solve_batch(P, O).as_array()
    got = np.array([[float(v) for v in l.split(",")] for l in lines[2:]])
    assert np.array_equal(got, ref)   # repr() round-trips doubles exactly


@pytest.mark.parametrize("bad, line, match", [
    ("1,2,3,0,0", 3, "expected 6 fields"),
    ("1,2,3,0,zero,1", 3, "'dy' is not a number"),
    ("1,2,3,0,0,inf", 3, "'dz' is not finite"),
    ("0,0,0,0,1,0", 3, "parallel to the B axis"),
    ("0,0,90000,0,0,1", 3, "no feasible branch"),
])
def test_batch_bad_row_names_line_and_leaves_no_file(capsys, tmp_path, example, bad, line, match):
    fin, fout = tmp_path / "in.csv", tmp_path / "out.csv"
    good = ",".join(map(str, list(example.point) + list(example.normal)))
    fin.write_text(f"x,y,z,dx,dy,dz\n{good}\n{bad}\n{good}\n")
    rc, _, err = run(capsys, "ik", "--batch", str(fin), "--out", str(fout))
    assert rc == 1 and f"line {line}" in err and match in err
    assert not fout.exists()
    assert list(tmp_path.iterdir()) == [fin]   # no temporary file left either


def test_batch_bad_header(capsys, tmp_path):
    fin, fout = tmp_path / "in.csv", tmp_path / "out.csv"
    fin.write_text("x,y,z,nx,ny,nz\n1,2,3,0,0,1\n")
    rc, _, err = run(capsys, "ik", "--batch", str(fin), "--out", str(fout))
    assert rc == 1 and "line 1" in err and "header must be x,y,z,dx,dy,dz" in err
    assert not fout.exists()


def test_console_script_exit_code():
    r = subprocess.run([sys.executable, "-m", "drillrivet", "ik", "--normal", "0", "0", "1"],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "--point and --normal go together" in r.stderr
    r = subprocess.run([sys.executable, "-m", "drillrivet", "ik", "--bogus"], capture_output=True, text=True)
    assert r.returncode == 2


def test_broken_pipe_is_quiet():
    """Output into a closed pipe (e.g. `| head`) ends quietly, without a traceback."""
    code = ("import os, sys\nr, w = os.pipe()\nos.close(r)\nos.dup2(w, 1)\n"
            "from drillrivet.cli.main import main\nsys.exit(main(['ik', '--all-branches']))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 141 and "Traceback" not in r.stderr and "Error" not in r.stderr
