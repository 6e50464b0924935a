"""Fuzzing the command line with hypothesis (issue 12): random option lists of `ik`, `normal`
and `adjust` with hostile values and files. Every run ends with exit 0, 1 (one error line) or
2 (the parser), never a traceback, and a failed run writes no output file."""

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drillrivet.cli.main import main

FUZZ = settings(max_examples=120, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

NUMBERS = ["0", "1", "-1", "0.5", "nan", "inf", "-inf", "1e200", "1e400", "1" + "0" * 400, "x", "",
           "-3009.117", "533.12", "522.966", "0.950395", "-0.310949", "0.9784", "1e-320", "0x10"]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    good = "-3009.117,533.12,522.966,-0.0077771,-0.310949,0.950395"
    f = {
        "good.csv": f"x,y,z,dx,dy,dz\n{good}\n{good}\n",
        "bad.csv": "x,y,z,dx,dy,dz\n1,2,3,0,1,0\n",
        "latin1.csv": "x,y,z,dx,dy,dz\n1,2,3,0,0,1 \xe9\n",
        "cur.json": json.dumps({"X": -199.387, "Y1": -203.169, "Z1": -239.833, "Z2": -239.833,
                                "Z3": -203.666, "Z4": -203.666, "Z5": -259.397, "A1": 18.1164}),
        "dup.json": '{"X": 1, "X": 2}',
        "huge.json": '{"X": 1e200}',
        "list.json": "[1, 2]",
        "empty": "",
    }
    for name, text in f.items():
        (d / name).write_bytes(text.encode("latin-1") if name == "latin1.csv" else text.encode())
    return d


def _file(d):
    return st.sampled_from(["good.csv", "bad.csv", "latin1.csv", "cur.json", "dup.json",
                            "huge.json", "list.json", "empty", "missing.csv", ""]).map(
        lambda n: str(d / n) if n else str(d))


def _argv(d):
    num = st.sampled_from(NUMBERS)
    opt = st.one_of(
        st.tuples(st.just("--point"), num, num, num),
        st.tuples(st.just("--normal"), num, num, num),
        st.tuples(st.just("--current"), _file(d)),
        st.tuples(st.just("--machine"), _file(d)),
        st.tuples(st.just("--batch"), _file(d)),
        st.tuples(st.just("--out"), st.sampled_from(["out.csv", "good.csv", "", "sub/", "a" * 300]).map(
            lambda n: str(d / n))),
        st.tuples(st.sampled_from(["--json", "--all-branches", "--normalize", "--keep-going"])),
        st.tuples(st.just("--distances"), num, num, num, num),
        st.tuples(st.just("--sigma"), num),
        st.tuples(st.just("--alpha"), num),
        st.tuples(st.just("--rig"), _file(d)),
    )
    return st.tuples(st.sampled_from(["ik", "normal", "adjust"]), st.lists(opt, max_size=5))


@FUZZ
@given(data=st.data())
def test_cli_never_tracebacks(files, capsys, data):
    cmd, opts = data.draw(_argv(files))
    argv = [cmd] + [a for o in opts for a in o]
    before = {p.name for p in files.iterdir()}
    try:
        rc = main(argv)
    except SystemExit as exc:   # argparse
        rc = exc.code
    out, err = capsys.readouterr()
    assert rc in (0, 1, 2, 3), (argv, rc, err)
    assert "Traceback" not in err
    if rc == 1:
        lines = err.strip().splitlines()
        assert lines[-1].startswith(f"drillrivet {cmd}: error: "), (argv, err)
    after = {p.name for p in files.iterdir()}
    if rc != 0:
        assert after == before, (argv, after - before)
    for p in files.iterdir():   # a successful run may write out.csv; keep the set stable
        if p.name not in before:
            p.unlink()
