"""Hostile files (issue 12): every bad input file or output path is a typed error naming the
file, the line, the byte, the key or the field; outputs keep modes; SIGTERM cleans up."""

import json
import os
import resource
import signal
import stat
import subprocess
import sys
import textwrap

import pytest

from drillrivet.cli.main import main
from drillrivet.foundation.errors import DescriptionError, InputFileError, OutputFileError
from drillrivet.io.files import read_csv_numbers, read_current, write_atomic
from drillrivet.models.machine import load_machine
from drillrivet.models.rig import load_rig
from drillrivet.io.strict import MAX_FIELD_CHARS

GOOD_ROW = "-3009.117,533.12,522.966,-0.0077771,-0.310949,0.950395"


def run(capsys, *args):
    rc = main(list(args))
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture
def batch_in(tmp_path):
    f = tmp_path / "in.csv"
    f.write_text(f"x,y,z,dx,dy,dz\n{GOOD_ROW}\n")
    return f


# --- write errors name the path ------------------------------------------------------------

@pytest.mark.parametrize("make_out, match", [
    (lambda d: (d / "sub").mkdir() or str(d / "sub"), "it is a directory"),
    (lambda d: str(d / "sub") + "/", "ends with a slash"),
    (lambda d: str(d / ("a" * 300 + ".csv")), "File name too long"),
    (lambda d: str(d / "missing" / "out.csv"), "No such file or directory"),
    (lambda d: "/dev/full", "not a regular file"),
])
def test_write_errors_name_the_path(capsys, tmp_path, batch_in, make_out, match):
    out = make_out(tmp_path)
    rc, _, err = run(capsys, "ik", "--batch", str(batch_in), "--out", out)
    assert rc == 1 and err.startswith(f"drillrivet ik: error: cannot write {out}: ") and match in err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_full_disk_is_a_typed_error_and_leaves_nothing(tmp_path):
    """A file-size limit (RLIMIT_FSIZE: the write fails like on a full disk) in a subprocess."""
    code = textwrap.dedent(f"""
        import resource, signal, sys
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
        from drillrivet.io.files import write_atomic
        from drillrivet.foundation.errors import OutputFileError
        try:
            write_atomic({str(tmp_path / 'out.csv')!r}, lambda fh: fh.write('x' * 100000))
        except OutputFileError as exc:
            print(exc)
            sys.exit(1)
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert r.stdout.startswith(f"cannot write {tmp_path / 'out.csv'}: File too large")
    assert list(tmp_path.iterdir()) == []


def test_out_equal_to_an_input_is_refused(capsys, tmp_path, batch_in):
    before = batch_in.read_text()
    rc, _, err = run(capsys, "ik", "--batch", str(batch_in), "--out", str(batch_in))
    assert rc == 1 and "it is the input" in err and batch_in.read_text() == before
    link = tmp_path / "link.csv"
    link.symlink_to(batch_in)
    rc, _, err = run(capsys, "ik", "--batch", str(batch_in), "--out", str(link))
    assert rc == 1 and "it is the input" in err and batch_in.read_text() == before
    cur = tmp_path / "cur.json"
    cur.write_text('{"X": 0}')
    rc, _, err = run(capsys, "ik", "--batch", str(batch_in), "--out", str(cur), "--current", str(cur))
    assert rc == 1 and "it is the input" in err and cur.read_text() == '{"X": 0}'


def test_calibrate_out_equal_to_an_input_is_refused(capsys, tmp_path):
    from drillrivet.calibration.measurements import write_measurements

    meas = write_measurements(tmp_path / "m.csv", [[0, 0, 1, 10]], [[40, 41, 42, 43]])
    before = meas.read_text()
    rc, _, err = run(capsys, "calibrate", str(meas), "--rig", str(meas), "--out", str(meas))
    assert rc == 1 and "it is the input" in err and meas.read_text() == before


def _umask(mask):
    old = os.umask(mask)
    return old


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_new_output_gets_the_mode_open_would_give(tmp_path, mask):
    old = os.umask(mask)
    try:
        write_atomic(str(tmp_path / "new.csv"), lambda fh: fh.write("x\n"))
        with open(tmp_path / "plain.csv", "w") as fh:
            fh.write("x\n")
    finally:
        os.umask(old)
    got = stat.S_IMODE(os.stat(tmp_path / "new.csv").st_mode)
    assert got == stat.S_IMODE(os.stat(tmp_path / "plain.csv").st_mode) == 0o666 & ~mask


@pytest.mark.parametrize("mode", [0o644, 0o640, 0o600, 0o664])
def test_existing_output_keeps_its_mode(tmp_path, mode):
    f = tmp_path / "out.csv"
    f.write_text("old\n")
    os.chmod(f, mode)
    write_atomic(str(f), lambda fh: fh.write("new\n"))
    assert f.read_text() == "new\n" and stat.S_IMODE(os.stat(f).st_mode) == mode


def test_symlinked_output_is_written_through(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    write_atomic(str(link), lambda fh: fh.write("new\n"))
    assert link.is_symlink() and real.read_text() == "new\n"


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, None)])
def test_signal_during_a_write_removes_the_temporary_file(tmp_path, sig, code):
    """A real signal to the writing process halfway through a large write."""
    out = tmp_path / "out.csv"
    prog = textwrap.dedent(f"""
        import os, signal, sys
        from drillrivet.cli.main import main
        from drillrivet.io import files as io
        # a shell's background job inherits SIGINT ignored, and Python then keeps it ignored
        signal.signal(signal.SIGINT, signal.default_int_handler)

        def write(fh):
            for i in range(2000):
                fh.write("1.0,2.0,3.0\\n" * 50)
                if i == 1000:
                    os.kill(os.getpid(), {int(sig)})
        try:
            io.write_atomic({str(out)!r}, write)
        except KeyboardInterrupt:
            sys.exit(130)
    """)
    r = subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True)
    assert r.returncode == (code or 130), r.stderr
    assert "Traceback" not in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_sigterm_during_cli_batch_write_leaves_no_file(tmp_path):
    """`drillrivet ik --batch` killed by SIGTERM while writing: exit 143, no file left."""
    fin = tmp_path / "in.csv"
    fin.write_text("x,y,z,dx,dy,dz\n" + f"{GOOD_ROW}\n" * 3000)
    out = tmp_path / "out.csv"
    prog = textwrap.dedent(f"""
        import os, sys
        import drillrivet.io.files as dio
        real = dio.write_atomic

        def write_atomic(path, write, inputs=()):
            def killing(fh):
                fh.write("partial\\n" * 1000)
                fh.flush()
                os.kill(os.getpid(), 15)
                write(fh)
            return real(path, killing, inputs)
        dio.write_atomic = write_atomic
        from drillrivet.cli.main import main
        sys.exit(main(["ik", "--batch", {str(fin)!r}, "--out", {str(out)!r}]))
    """)
    r = subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True)
    assert r.returncode == 143 and "Traceback" not in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv"]


# --- decode errors name file, line and byte ------------------------------------------------

def test_non_utf8_csv_names_line_and_byte(capsys, tmp_path):
    f = tmp_path / "in.csv"
    f.write_bytes(b"x,y,z,dx,dy,dz\n" + GOOD_ROW.encode() + b"\n1,2,\xe9,0,0,1\n")
    byte = f.read_bytes().index(b"\xe9")
    rc, _, err = run(capsys, "ik", "--batch", str(f), "--out", str(tmp_path / "o.csv"))
    assert rc == 1 and "in.csv, line 3" in err and "not UTF-8" in err and "0xe9" in err
    from drillrivet.foundation.errors import InputFileError
    with pytest.raises(InputFileError, match=rf"in.csv, line 3, byte {byte}: not UTF-8 text: byte 0xe9"):
        read_csv_numbers(str(f), ("x", "y", "z", "dx", "dy", "dz"))


@pytest.mark.parametrize("kind", ["current", "machine", "rig", "measurements"])
def test_non_utf8_in_every_reader(tmp_path, kind):
    from drillrivet.calibration.measurements import read_measurements

    f = tmp_path / "f"
    first = b"a,b,c,d,L1,L2,L3,L4\n" if kind == "measurements" else b"name: x\n"
    f.write_bytes(first + b"# caf\xe9\n")
    byte = len(first) + 5
    readers = {"current": read_current, "machine": load_machine, "rig": load_rig,
               "measurements": lambda p: read_measurements(p, 4)}
    with pytest.raises((InputFileError, DescriptionError), match=rf"line 2, byte {byte}.*not UTF-8"):
        readers[kind](f)


def test_utf8_bom_is_accepted(tmp_path):
    f = tmp_path / "in.csv"
    f.write_bytes(b"\xef\xbb\xbfx,y\n1,2\n")
    data, lines = read_csv_numbers(str(f), ("x", "y"))
    assert data.tolist() == [[1.0, 2.0]] and lines == [2]


# --- huge numbers, long fields -------------------------------------------------------------

@pytest.mark.parametrize("text, match", [
    ('{"X": 1' + "0" * 400 + "}", r"line 1: axis 'X': 1e\+400 is too large"),
    ('{"X": 0,\n "B": 1e200}', r"line 2: axis 'B': 1e\+200 is too large"),
    ('{"X": 1e400}', "axis 'X': expected a finite number, got inf"),
    ('{"X": NaN}', "NaN is not a number JSON allows"),
    ('{"X": 1' + "0" * 5000 + "}", "not valid JSON: Exceeds the limit"),
    ('{"X": "1"}', "axis 'X': expected a number, got '1'"),
    ('{"X": true}', "axis 'X': expected a number, got True"),
    ("[1, 2]", "expected a JSON object"),
    ("[" * 100000, "not valid JSON"),
])
def test_current_json_is_strict(tmp_path, text, match):
    f = tmp_path / "c.json"
    f.write_text(text)
    with pytest.raises(InputFileError, match=match):
        read_current(str(f))


@pytest.mark.parametrize("row, match", [
    ("1e200,2,3,0,0,1", "field 'x' is too large: 1e\\+200"),
    ("1" + "0" * 400 + ",2,3,0,0,1", "field 'x' is not finite"),
    ("1,2,3,0,0," + "1" * (MAX_FIELD_CHARS + 1), f"a field is longer than {MAX_FIELD_CHARS}"),
    ("1,2,3,0,0,1\x00", "NUL"),
])
def test_csv_huge_numbers_and_fields_name_the_line(tmp_path, row, match):
    f = tmp_path / "in.csv"
    f.write_text(f"x,y,z,dx,dy,dz\n{GOOD_ROW}\n{row}\n")
    with pytest.raises(InputFileError, match=r"line 3.*" + match):
        read_csv_numbers(str(f), ("x", "y", "z", "dx", "dy", "dz"))


def test_machine_limit_400_digit_integer_is_a_description_error(tmp_path):
    import yaml

    raw = dict(load_machine().raw)
    raw["joints"]["X"]["limits"] = [-3000, 10 ** 400]
    f = tmp_path / "m.yaml"
    f.write_text(yaml.safe_dump(raw))
    with pytest.raises(DescriptionError, match=r"joints.X.limits\[1\]': 1e\+400 is too large"):
        load_machine(f)


def test_rig_reading_sigma_huge_is_a_description_error(tmp_path):
    import re

    text = load_rig().to_yaml()
    assert re.search(r"^reading_sigma: .*$", text, flags=re.M)
    f = tmp_path / "r.yaml"
    f.write_text(re.sub(r"^reading_sigma: .*$", "reading_sigma: 1" + "0" * 400, text, flags=re.M))
    with pytest.raises(DescriptionError, match="reading_sigma.*too large"):
        load_rig(f)


# --- duplicate keys ------------------------------------------------------------------------

def test_duplicate_yaml_key_in_a_machine_names_key_and_line(tmp_path):
    from importlib import resources

    text = resources.files("drillrivet.models").joinpath("data", "seed000_gantry.yaml").read_text()
    lines = text.splitlines()
    k = next(i for i, l in enumerate(lines) if l.strip().startswith("Z5:"))
    indent = lines[k][:len(lines[k]) - len(lines[k].lstrip())]
    # repeat the Z5 entry of the same mapping right after it (the last would silently win)
    j = k + 1
    while j < len(lines) and (not lines[j].strip() or lines[j].startswith(indent + " ")):
        j += 1
    dup = lines[k:j]
    f = tmp_path / "m.yaml"
    f.write_text("\n".join(lines[:j] + dup + lines[j:]) + "\n")
    with pytest.raises(DescriptionError, match=rf"field 'line {j + 1}': duplicate key 'Z5' \(first given at line {k + 1}\)"):
        load_machine(f)


def test_duplicate_json_key_names_key_and_line(capsys, tmp_path):
    f = tmp_path / "c.json"
    f.write_text('{\n "X": 1,\n "A2": 3,\n "X": 2\n}')
    rc, _, err = run(capsys, "ik", "--current", str(f))
    assert rc == 1 and "c.json, line 4: duplicate key 'X' (first given at line 2)" in err


def test_duplicate_yaml_key_in_a_rig(tmp_path):
    f = tmp_path / "r.yaml"
    text = load_rig().to_yaml()
    f.write_text(text + "\nname: again\n")
    with pytest.raises(DescriptionError, match="duplicate key 'name'"):
        load_rig(f)


# --- --current during --batch, not blamed on the CSV ---------------------------------------

def test_unknown_axis_in_current_during_batch_names_the_json(capsys, tmp_path, batch_in):
    cur = tmp_path / "cur.json"
    cur.write_text('{"X": 0, "W": 1}')
    rc, _, err = run(capsys, "ik", "--batch", str(batch_in), "--out", str(tmp_path / "o.csv"),
                     "--current", str(cur))
    assert rc == 1 and f"{cur}: unknown axis 'W'" in err and "in.csv" not in err
    assert not (tmp_path / "o.csv").exists()


def test_stdout_on_a_full_disk_is_one_line_and_exit_1():
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "drillrivet", "ik", "--all-branches"],
                           stdout=full, stderr=subprocess.PIPE, text=True)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr == "drillrivet ik: error: cannot write standard output: No space left on device\n"


def test_huge_reading_in_a_measurement_file_names_field_and_line(capsys, tmp_path):
    """A 1e300 reading was reported as a `reading_sigma` field with no line: now the CSV's."""
    f = tmp_path / "m.csv"
    f.write_text("a,b,c,d,L1,L2,L3,L4\n0,0,1,10,40,41,42,43\n0,0,1,10,40,1e300,42,43\n")
    rc, _, err = run(capsys, "calibrate", str(f), "--out", str(tmp_path / "o.yaml"),
                     "--rig", str(tmp_path / "none.yaml"))
    assert rc == 1
    from drillrivet.calibration.measurements import read_measurements
    with pytest.raises(InputFileError, match=r"m.csv, line 3: field 'L2' is too large: 1e\+300"):
        read_measurements(f, 4)


@pytest.mark.parametrize("row, match", [
    ("1" * (MAX_FIELD_CHARS + 10) + ",2,3,0,0,1", str(MAX_FIELD_CHARS)),
    ("1e200,2,3,0,0,1", "1e+200"),
    ("1" + "0" * 400 + ",2,3,0,0,1", "'x'"),
])
def test_cli_batch_huge_fields_are_one_line_naming_the_line(capsys, tmp_path, row, match):
    """Through whatever reader `ik --batch` uses (the streaming one included): exit 1, one
    line naming the file and line 3, nothing written."""
    f, out = tmp_path / "in.csv", tmp_path / "out.csv"
    f.write_text(f"x,y,z,dx,dy,dz\n{GOOD_ROW}\n{row}\n")
    rc, _, err = run(capsys, "ik", "--batch", str(f), "--out", str(out))
    assert rc == 1 and err.startswith(f"drillrivet ik: error: {f}, line 3") and match in err, err[:300]
    assert len(err.splitlines()) == 1 and not out.exists()
